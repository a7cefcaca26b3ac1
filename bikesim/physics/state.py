"""The model's data at one instant (``State``), what acts on it during a
step (``Inputs``), and the names and units of the kernel's flat arrays.

Units SI; conventions in ``bikesim/physics/derive.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from bikesim.physics import core

STATE_NAMES = (
    "x", "y", "yaw", "lean", "pitch", "rear_wheel", "steer", "front_wheel",
    "xi", "lean_rate", "steer_rate", "rear_wheel_rate", "upper_lean",
    "upper_lean_rate")
STATE_UNITS = ("m", "m", "rad", "rad", "rad", "rad", "rad", "rad", "rad",
               "rad/s", "rad/s", "rad/s", "rad", "rad/s")
OUTPUT_NAMES = (
    "steer_torque", "drive_torque", "hip_torque",
    "rear_longitudinal_force", "rear_lateral_force", "rear_normal_force",
    "front_longitudinal_force", "front_lateral_force", "front_normal_force",
    "kinetic_energy", "potential_energy", "energy",
    "residual_height", "residual_lowest", "newton_iterations",
    "speed", "lateral_speed", "yaw_rate", "pitch_rate", "front_wheel_rate",
    "xi_rate", "lean_accel", "steer_accel", "rear_wheel_accel", "status")
OUTPUT_UNITS = (
    "N m", "N m", "N m", "N", "N", "N", "N", "N", "N", "J", "J", "J", "m",
    "m", "", "m/s", "m/s", "rad/s", "rad/s", "rad/s", "rad/s", "rad/s^2",
    "rad/s^2", "rad/s^2", "")
assert len(STATE_NAMES) == core.N_STATE and len(OUTPUT_NAMES) == core.N_OUT

STEER_MODES = {"torque": 0.0, "angle": 1.0}
SPEED_MODES = {"free": 0.0, "imposed": 1.0}

@dataclass(frozen=True)
class Inputs:
    """Everything the rider and the world apply during one step (SI units).

    Parameters
    ----------
    steer_torque : float
        N m, about the steer axis, front frame against rear (torque mode).
    handlebar_torque : float
        N m, the hands on the bar about the rear frame's forward axis.
    roll_torque : float
        N m, external, on the rear frame about the heading's forward axis.
    lateral_force : float
        N, external, horizontal, to the right, at the push point.
    drive_torque : float
        N m, pedalling: rear wheel against rear frame (speed free).
    brake_front, brake_rear : float
        N m, magnitudes (>= 0) that oppose the wheel's rotation relative to
        its frame (regularised below 0.5 rad/s so a braked wheel stops
        cleanly).
    steer_angle, steer_rate, steer_accel : float
        rad, rad/s, rad/s^2: the imposed steer (steer_mode "angle").
    speed, speed_rate : float
        m/s, m/s^2: the imposed speed (speed_mode "imposed").
    upper_lean, upper_lean_rate, upper_lean_accel : float
        rad, rad/s, rad/s^2: the rider's upper-body lean, always imposed.
    steer_mode : {"torque", "angle"}
    speed_mode : {"free", "imposed"}
    drive_power : float
        W at the pedals (speed free): the drivetrain's efficiency and torque
        limit (resistance.Resistance) turn it into rear-wheel torque, added
        to drive_torque.
    wind_speed, wind_direction : float
        m/s and rad: the wind's speed and the direction it blows toward in
        the ground frame, measured like yaw (0 along x, pi/2 along y).

    Raises
    ------
    ValueError
        An unknown mode, a value that is not finite, a negative brake.
    """
    steer_torque: float = 0.0       # about the steer axis, front vs rear frame
    handlebar_torque: float = 0.0   # hands on the bar about the rear frame's forward axis
    roll_torque: float = 0.0        # external, on the rear frame about the heading's forward axis
    lateral_force: float = 0.0      # external, horizontal, to the right, at the push point
    drive_torque: float = 0.0       # pedalling, rear wheel vs rear frame
    brake_front: float = 0.0
    brake_rear: float = 0.0
    steer_angle: float = 0.0
    steer_rate: float = 0.0
    steer_accel: float = 0.0
    speed: float = 0.0
    speed_rate: float = 0.0
    upper_lean: float = 0.0
    upper_lean_rate: float = 0.0
    upper_lean_accel: float = 0.0
    steer_mode: str = "torque"
    speed_mode: str = "free"
    drive_power: float = 0.0
    wind_speed: float = 0.0
    wind_direction: float = 0.0

    def __post_init__(self):
        if self.steer_mode not in STEER_MODES:
            raise ValueError(f"steer_mode = {self.steer_mode!r}: expected one "
                             f"of {', '.join(STEER_MODES)}")
        if self.speed_mode not in SPEED_MODES:
            raise ValueError(f"speed_mode = {self.speed_mode!r}: expected one "
                             f"of {', '.join(SPEED_MODES)}")
        for f in fields(self):
            if f.name.endswith("_mode"):
                continue
            v = getattr(self, f.name)
            if not math.isfinite(v):
                raise ValueError(f"{f.name} = {v!r}: expected a finite number")
        if self.brake_front < 0 or self.brake_rear < 0:
            raise ValueError("brake torques are magnitudes: expected >= 0")

    def as_array(self) -> np.ndarray:
        """The inputs as the kernel takes them: N_INPUT floats (core.IN_*),
        the modes as 0.0 / 1.0."""
        u = np.zeros(core.N_INPUT)
        for f in fields(self):
            if f.name == "steer_mode":
                u[core.IN_STEER_MODE] = STEER_MODES[self.steer_mode]
            elif f.name == "speed_mode":
                u[core.IN_SPEED_MODE] = SPEED_MODES[self.speed_mode]
            else:
                u[getattr(core, "IN_" + f.name.upper())] = getattr(self, f.name)
        return u

    def holding(self, state: "State", model: "Model", steer_mode=None,
                speed_mode=None) -> "Inputs":
        """These inputs switched to the given modes, with every imposed
        coordinate commanded at the state's current value and rate (so that
        the switch causes no jump).

        Parameters
        ----------
        state : State
            Where the switch happens.
        model : Model
            For the rear wheel's radius (m).
        steer_mode, speed_mode : str, optional
            The new modes; None keeps the present one.

        Returns
        -------
        Inputs
        """
        changes = {}
        if steer_mode is not None:
            changes["steer_mode"] = steer_mode
        if speed_mode is not None:
            changes["speed_mode"] = speed_mode
        new = replace(self, **changes)
        if new.steer_mode == "angle":
            new = replace(new, steer_angle=state.steer,
                          steer_rate=state.steer_rate, steer_accel=0.0)
        if new.speed_mode == "imposed":
            new = replace(new, speed=state.rear_wheel_rate * model.rR,
                          speed_rate=0.0)
        return new


class State:
    """The bicycle's state at one instant: a flat array with named views.

    Parameters
    ----------
    vector : ndarray
        N_STATE floats in the order of STATE_NAMES, units STATE_UNITS (m,
        rad, rad/s): x, y (the rear contact on the ground), yaw, lean,
        pitch, rear_wheel, steer, front_wheel, xi (angles), lean_rate,
        steer_rate, rear_wheel_rate, upper_lean, upper_lean_rate. Copied
        to a contiguous float64 array. ``Model.state()`` makes a consistent
        one (pitch and xi solved from the contact constraints).
    t : float
        Its time (s).

    Attributes
    ----------
    vector, t
        As given; each name of STATE_NAMES reads and writes its entry
        (``state.lean``, rad). A state changed outside a step starts a
        run afresh: reset that run's ``RunData``.
    """

    __slots__ = ("vector", "t")

    def __init__(self, vector: np.ndarray, t: float = 0.0):
        self.vector = np.ascontiguousarray(vector, dtype=np.float64)
        self.t = t

    def copy(self) -> "State":
        """An independent copy (vector and t)."""
        return State(self.vector.copy(), self.t)

    def as_dict(self) -> dict:
        """{name: value} in STATE_NAMES' order (STATE_UNITS)."""
        return dict(zip(STATE_NAMES, self.vector.tolist()))

    def __repr__(self):
        return "State(t={:.6g}, {})".format(self.t, ", ".join(
            f"{n}={v:.6g}" for n, v in self.as_dict().items()))


def _named(i):
    return property(lambda self: float(self.vector[i]),
                    lambda self, v: self.vector.__setitem__(i, v))


for _i, _n in enumerate(STATE_NAMES):
    setattr(State, _n, _named(_i))


def outputs_dict(out: np.ndarray) -> dict:
    """{name: value} of an output row (OUTPUT_NAMES, OUTPUT_UNITS)."""
    return dict(zip(OUTPUT_NAMES, out.tolist()))
