"""What the rider and the world apply, as the generated equations take it:
the loads, assembled in one place (``assemble_loads``) with one meaning
(layout ``LOAD_*``), and the configuration the constraints act on."""

import numpy as np
from numba import njit

from bikesim.physics.layout import (HOT, IN_BRAKE_FRONT, IN_BRAKE_REAR, IN_DRIVE_POWER,
                                    IN_DRIVE_TORQUE, IN_HANDLEBAR_TORQUE,
                                    IN_WIND_DIRECTION, IN_WIND_SPEED,
                                    LOAD_FRONT_ROLLING, LOAD_REAR_ROLLING,
                                    LOAD_WIND_FORWARD, LOAD_WIND_RIGHT,
                                    P_DRIVETRAIN_EFFICIENCY, P_MAX_DRIVE_TORQUE,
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


@njit(inline="always", **HOT)
def power_torque(power, rate, par):
    """The rear wheel's torque (N m) from pedalling power (W) at the wheel's
    rate relative to its frame (rad/s): efficiency * power / rate, at most
    the drivetrain's torque limit in size (so at low speed and standing
    still the limit, as a trainer's or a cycling game's start)."""
    if power == 0.0:
        return 0.0
    delivered = par[P_DRIVETRAIN_EFFICIENCY] * power
    limit = par[P_MAX_DRIVE_TORQUE]
    return delivered / max(rate, abs(delivered) / limit)


@njit(**HOT)
def assemble_loads(y, u, par, loads, sin_yaw, cos_yaw):
    """loads (N_LOADS, layout LOAD_*) at state y under inputs u: the steer
    torque with the steer stop's, the handlebar and roll torques, the
    lateral push, the rear wheel's drive (torque and pedalling power) less
    its brake (a brake opposes the wheel's rate relative to its frame,
    regularised below BRAKE_SLIP_RATE), the front brake's magnitude, the
    wind in heading-frame comps (sin_yaw, cos_yaw: of the state's yaw) and
    zero rolling couples (the kernels couple those to the dynamic normal
    forces: physics/rolling.py). Imposed coordinates take the torque
    they need instead of the rider's (0 here)."""
    steer_imposed = u[IN_STEER_MODE] > 0.5
    speed_imposed = u[IN_SPEED_MODE] > 0.5
    loads[LOAD_STEER] = 0.0 if steer_imposed else (u[IN_STEER_TORQUE] + steer_stop_torque(
        y[STEER], y[STEER_RATE], par))
    loads[LOAD_HANDLEBAR] = u[IN_HANDLEBAR_TORQUE]
    loads[LOAD_ROLL] = u[IN_ROLL_TORQUE]
    loads[LOAD_LATERAL] = u[IN_LATERAL_FORCE]
    rate = y[REAR_WHEEL_RATE]
    loads[LOAD_REAR_WHEEL] = 0.0 if speed_imposed else (
        u[IN_DRIVE_TORQUE] + power_torque(u[IN_DRIVE_POWER], rate, par)
        - u[IN_BRAKE_REAR] * saturate(rate / BRAKE_SLIP_RATE))
    loads[LOAD_FRONT_BRAKE] = u[IN_BRAKE_FRONT]
    wind = u[IN_WIND_SPEED]
    if wind == 0.0:         # (the common case: no sine or cosine to take)
        loads[LOAD_WIND_FORWARD] = 0.0
        loads[LOAD_WIND_RIGHT] = 0.0
    else:
        # the wind's direction relative to the heading (both measured like yaw)
        wx = wind * np.cos(u[IN_WIND_DIRECTION])
        wy = wind * np.sin(u[IN_WIND_DIRECTION])
        loads[LOAD_WIND_FORWARD] = cos_yaw * wx + sin_yaw * wy
        loads[LOAD_WIND_RIGHT] = cos_yaw * wy - sin_yaw * wx
    # the rolling couples are not loads of the generated equations any
    # more: each kernel couples them to the dynamic normal forces
    # (physics/rolling.py, arms par[P_ROLLING_REAR], par[P_ROLLING_FRONT])
    loads[LOAD_REAR_ROLLING] = 0.0
    loads[LOAD_FRONT_ROLLING] = 0.0


@njit(**HOT)
def eom_loads(loads, front_wheel_rate, torques):
    """torques: loads as the generated eom() and vertical_row() take them,
    the front brake's magnitude turned into its torque on the front wheel
    at front_wheel_rate (rad/s, relative to the front frame)."""
    for i in range(N_LOADS):
        torques[i] = loads[i]
    torques[LOAD_FRONT_BRAKE] = -loads[LOAD_FRONT_BRAKE] * saturate(
        front_wheel_rate / BRAKE_SLIP_RATE)
