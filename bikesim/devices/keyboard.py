"""The keyboard as an input source: held keys (names, not pygame codes, so
this knows nothing of pygame) set targets that the commands follow smoothly."""

from __future__ import annotations

import numpy as np

from bikesim.loop.engine import Follower
from bikesim.physics import core


ASSISTS = ("off", "balance", "heading")


class KeyboardSource:
    """Keyboard riding as an input source for the engine.

    Held keys (tracked from KEYDOWN/KEYUP events) set targets; the commands
    follow them at the physics rate. Steer torque ramps up while Left/Right
    is held and falls back fast when released, both scaled with speed
    (``speed`` is what the loop last saw: faster needs less), so a 0.3 s tap
    at 5 m/s leans the bicycle a few degrees, not over. In steer-angle mode
    the bar turns at a rate while a key is held and stops when it is
    released, through a fast follower (no late arrival). The upper-body lean
    and an imposed speed follow smoothly.

    ``assist`` (what the rider controller in the loop does, see
    bikesim.rider.rider.assist): "off" and "balance" steer by torque as
    above (balance adds it to the controller's); "heading" turns the keys
    into a commanded heading (``targets``) that the controller steers to."""

    REF_SPEED = 5.0             # m/s at which the torque figures below hold
    MAX_STEER_TORQUE = 2.5      # N m
    TORQUE_RAMP = 4.0           # N m/s while a key is held
    RELEASE_RAMP = 20.0         # N m/s back to zero when let go
    SPEED_SCALE = (0.5, 2.0)    # limits of REF_SPEED / speed
    MAX_UPPER_LEAN = 0.3        # rad
    STEER_ANGLE_RATE = 0.5      # rad/s of bar turn while a key is held (at REF_SPEED)
    MAX_STEER_ANGLE = 0.6
    FILTER_OMEGA = 10.0         # rad/s, the lean follower
    STEER_OMEGA = 40.0          # rad/s, the steer-angle follower (25 ms)
    TURN_RATE = 0.5             # rad/s of commanded heading (heading assist)
    # W at the pedals, Up in free-speed mode: a brisk commuter's effort (the
    # bicycle's drivetrain turns it into torque, limited at low speed); with
    # the resistances on, letting go coasts and slows down
    DRIVE_POWER = 250.0
    BRAKE_TORQUE = 35.0         # N m rear (and 2/3 of it front), Down
    SPEED_RAMP = 1.5            # m/s^2, Up/Down in imposed-speed mode

    def __init__(self, steer_mode="torque", speed_mode="free", speed=5.0, assist="off",
                 heading=0.0):
        if assist not in ASSISTS:
            raise ValueError(f"assist {assist!r}: expected one of {', '.join(ASSISTS)}")
        self.duration = None
        self.provides = {"steer_torque", "steer_angle", "speed", "lean_angle",
                         "drive_power", "brake_front", "brake_rear"}
        self.held = set()
        self.steer_mode = steer_mode
        self.speed_mode = speed_mode
        self.assist = assist
        self.reset(speed, heading=heading)

    def reset(self, speed=5.0, steer=0.0, heading=0.0):
        self.torque = 0.0
        self.lean = Follower(self.FILTER_OMEGA)
        self.lean_target = 0.0
        self.steer = Follower(self.STEER_OMEGA, steer)
        self.steer_target = steer
        self.speed = speed
        self.speed_rate = 0.0
        self.ground_speed = speed          # what the loop last saw (torque scaling)
        self.heading = heading             # commanded (heading assist)
        self._targets = None

    def observe(self, speed, heading=None):
        """What the loop saw of the bicycle: its speed scales the steering;
        with heading, a heading assist starts from where the bicycle points."""
        self.ground_speed = speed
        if heading is not None:
            self.heading = heading

    def catch_steer(self, state):
        """Switch to angle mode holding the steer where it is (no jump)."""
        self.steer_mode = "angle"
        self.steer = Follower(self.STEER_OMEGA, state.steer, state.steer_rate)
        self.steer_target = state.steer

    def catch_speed(self, state, rR):
        self.speed_mode = "imposed"
        self.speed = state.rear_wheel_rate * rR

    def scale(self) -> float:
        """REF_SPEED / speed within SPEED_SCALE: the steering's gain."""
        lo, hi = self.SPEED_SCALE
        return min(hi, max(lo, self.REF_SPEED / max(abs(self.ground_speed), 1e-3)))

    def targets(self, t0, dt, n):
        """The heading commanded for the steps of the last inputs() (heading
        assist), else None."""
        if self._targets is None or len(self._targets) != n:
            return None
        return self._targets

    def inputs(self, t0, dt, n, steer_mode=0.0, speed_mode=0.0):
        u = np.zeros((n, core.N_INPUT))
        left, right = "left" in self.held, "right" in self.held
        up, down = "up" in self.held, "down" in self.held
        self.lean_target = self.MAX_UPPER_LEAN * (("d" in self.held) - ("a" in self.held))
        gain = self.scale()
        heading = self.assist == "heading"
        targets = np.full((n, 4), np.nan) if heading else None
        for k in range(n):
            if heading:
                self.heading += self.TURN_RATE * dt * (right - left)
                targets[k, 0] = self.heading
                self.torque = 0.0
            elif self.steer_mode == "torque":
                goal = gain * self.MAX_STEER_TORQUE * (right - left)
                if goal * self.torque < 0:          # the other way: let go first
                    goal, rate = 0.0, self.RELEASE_RAMP
                elif abs(goal) > abs(self.torque):  # building up
                    rate = self.TORQUE_RAMP
                else:                               # letting go
                    rate = self.RELEASE_RAMP
                step = gain * rate * dt
                self.torque += max(-step, min(step, goal - self.torque))
            else:
                self.steer_target = max(-self.MAX_STEER_ANGLE, min(
                    self.MAX_STEER_ANGLE,
                    self.steer_target + gain * self.STEER_ANGLE_RATE * dt * (right - left)))
                self.steer.step(self.steer_target, dt)
            self.lean.step(self.lean_target, dt)
            row = u[k]
            row[core.IN_UPPER_LEAN:core.IN_UPPER_LEAN_ACCEL + 1] = self.lean.x
            if self.steer_mode == "torque" or heading:
                row[core.IN_STEER_TORQUE] = self.torque
            else:
                row[core.IN_STEER_MODE] = 1.0
                row[core.IN_STEER_ANGLE:core.IN_STEER_ACCEL + 1] = self.steer.x
            if self.speed_mode == "free":
                row[core.IN_DRIVE_POWER] = self.DRIVE_POWER * up
                row[core.IN_BRAKE_REAR] = self.BRAKE_TORQUE * down
                row[core.IN_BRAKE_FRONT] = 0.66 * self.BRAKE_TORQUE * down
            else:
                self.speed_rate = self.SPEED_RAMP * (up - down)
                if self.speed + self.speed_rate * dt < 0:
                    self.speed_rate = 0.0
                self.speed = max(0.0, self.speed + self.speed_rate * dt)
                row[core.IN_SPEED_MODE] = 1.0
                row[core.IN_SPEED] = self.speed
                row[core.IN_SPEED_RATE] = self.speed_rate
        self._targets = targets
        return u
