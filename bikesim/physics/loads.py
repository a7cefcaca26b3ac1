"""What the rider and the world apply, as the generated equations take it:
the loads, assembled in one place (``assemble_loads``) with one meaning
(layout ``LOAD_*``), and the configuration the constraints act on."""

import numpy as np
from numba import njit

from bikesim.physics.layout import (HOT, IN_BRAKE_FRONT, IN_BRAKE_REAR,
                                    IN_DRIVE_TORQUE, IN_HANDLEBAR_TORQUE,
                                    IN_LATERAL_FORCE, IN_ROLL_TORQUE,
                                    IN_SPEED_MODE, IN_STEER_MODE,
                                    IN_STEER_TORQUE, LEAN, LOAD_FRONT_BRAKE,
                                    LOAD_HANDLEBAR, LOAD_LATERAL, LOAD_REAR_WHEEL,
                                    LOAD_ROLL, LOAD_STEER, N_LOADS, P_STEER_STOP,
                                    PITCH, REAR_WHEEL_RATE, STEER, STEER_RATE,
                                    UPPER_LEAN, XI)
from bikesim._data.generated_eom.whipple import BRAKE_SLIP_RATE


@njit(**HOT)
def configuration(y, q):
    """q (5): the coordinates the generated geometry takes (lean, pitch,
    steer, xi, upper lean, rad) from a state vector y."""
    q[0] = y[LEAN]
    q[1] = y[PITCH]
    q[2] = y[STEER]
    q[3] = y[XI]
    q[4] = y[UPPER_LEAN]


@njit(inline="always", **HOT)
def steer_stop_torque(steer, steer_rate, par):
    """The steer stop's torque on the steer axis (parameters.SteerStop):
    past +-angle a spring-damper that only pushes back (N m)."""
    over = abs(steer) - par[P_STEER_STOP]
    if over <= 0.0:
        return 0.0
    side = 1.0 if steer > 0.0 else -1.0
    push = par[P_STEER_STOP + 1] * over + par[P_STEER_STOP + 2] * steer_rate * side
    return -side * push if push > 0.0 else 0.0


@njit(**HOT)
def saturate(x):
    """x clipped to [-1, 1]."""
    if x > 1.0:
        return 1.0
    if x < -1.0:
        return -1.0
    return x


@njit(**HOT)
def assemble_loads(y, u, par, loads):
    """loads (N_LOADS, layout LOAD_*) at state y under inputs u: the steer
    torque with the steer stop's, the handlebar and roll torques, the
    lateral push, the rear wheel's drive less its brake (a brake opposes
    the wheel's rate relative to its frame, regularised below
    BRAKE_SLIP_RATE) and the front brake's magnitude. Imposed coordinates
    take the torque they need instead of the rider's (0 here)."""
    steer_imposed = u[IN_STEER_MODE] > 0.5
    speed_imposed = u[IN_SPEED_MODE] > 0.5
    loads[LOAD_STEER] = 0.0 if steer_imposed else (u[IN_STEER_TORQUE] + steer_stop_torque(
        y[STEER], y[STEER_RATE], par))
    loads[LOAD_HANDLEBAR] = u[IN_HANDLEBAR_TORQUE]
    loads[LOAD_ROLL] = u[IN_ROLL_TORQUE]
    loads[LOAD_LATERAL] = u[IN_LATERAL_FORCE]
    loads[LOAD_REAR_WHEEL] = 0.0 if speed_imposed else (
        u[IN_DRIVE_TORQUE] - u[IN_BRAKE_REAR] * saturate(y[REAR_WHEEL_RATE] / BRAKE_SLIP_RATE))
    loads[LOAD_FRONT_BRAKE] = u[IN_BRAKE_FRONT]


@njit(**HOT)
def eom_loads(loads, front_wheel_rate, torques):
    """torques: loads as the generated eom() and vertical_row() take them,
    the front brake's magnitude turned into its torque on the front wheel
    at front_wheel_rate (rad/s, relative to the front frame)."""
    for i in range(N_LOADS):
        torques[i] = loads[i]
    torques[LOAD_FRONT_BRAKE] = -loads[LOAD_FRONT_BRAKE] * saturate(
        front_wheel_rate / BRAKE_SLIP_RATE)
