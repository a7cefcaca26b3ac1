"""The keyboard as an input source: held keys (names, not pygame codes, so
this knows nothing of pygame) set targets that the commands follow smoothly."""

from __future__ import annotations

import numpy as np

from bikesim.loop.engine import Follower
from bikesim.physics import core


class KeyboardSource:
    """Keyboard riding as an input source for the engine.

    Held keys (tracked from KEYDOWN/KEYUP events) set targets; the commands
    follow them smoothly at the physics rate: steer torque ramps, the
    upper-body lean and an imposed steer angle follow critically damped
    second-order filters (so their rates and accelerations are continuous),
    an imposed speed ramps."""

    MAX_STEER_TORQUE = 4.0      # N m
    TORQUE_RAMP = 12.0          # N m/s
    MAX_UPPER_LEAN = 0.3        # rad
    STEER_ANGLE_RATE = 0.6      # rad/s of target change while a key is held
    MAX_STEER_ANGLE = 0.6
    FILTER_OMEGA = 10.0         # rad/s, lean and steer-angle followers
    DRIVE_TORQUE = 25.0         # N m, Up in free-speed mode
    BRAKE_TORQUE = 35.0         # N m rear (and 2/3 of it front), Down
    SPEED_RAMP = 1.5            # m/s^2, Up/Down in imposed-speed mode

    def __init__(self, steer_mode="torque", speed_mode="free", speed=5.0):
        self.duration = None
        self.provides = {"steer_torque", "steer_angle", "speed", "lean_angle",
                         "drive_torque", "brake_front", "brake_rear"}
        self.held = set()
        self.steer_mode = steer_mode
        self.speed_mode = speed_mode
        self.reset(speed)

    def reset(self, speed=5.0, steer=0.0):
        self.torque = 0.0
        self.lean = Follower(self.FILTER_OMEGA)
        self.lean_target = 0.0
        self.steer = Follower(self.FILTER_OMEGA, steer)
        self.steer_target = steer
        self.speed = speed
        self.speed_rate = 0.0

    def catch_steer(self, state):
        """Switch to angle mode holding the steer where it is (no jump)."""
        self.steer_mode = "angle"
        self.steer = Follower(self.FILTER_OMEGA, state.steer, state.steer_rate)
        self.steer_target = state.steer + state.steer_rate / self.FILTER_OMEGA

    def catch_speed(self, state, rR):
        self.speed_mode = "imposed"
        self.speed = state.rear_wheel_rate * rR

    def inputs(self, t0, dt, n, steer_mode=0.0, speed_mode=0.0):
        u = np.zeros((n, core.N_INPUT))
        left, right = "left" in self.held, "right" in self.held
        up, down = "up" in self.held, "down" in self.held
        self.lean_target = self.MAX_UPPER_LEAN * (("d" in self.held) - ("a" in self.held))
        for k in range(n):
            if self.steer_mode == "torque":
                goal = self.MAX_STEER_TORQUE * (right - left)
                step = self.TORQUE_RAMP * dt
                self.torque += max(-step, min(step, goal - self.torque))
            else:
                self.steer_target = max(-self.MAX_STEER_ANGLE, min(
                    self.MAX_STEER_ANGLE,
                    self.steer_target + self.STEER_ANGLE_RATE * dt * (right - left)))
                self.steer.step(self.steer_target, dt)
            self.lean.step(self.lean_target, dt)
            row = u[k]
            row[core.IN_UPPER_LEAN:core.IN_UPPER_LEAN_ACCEL + 1] = self.lean.x
            if self.steer_mode == "torque":
                row[core.IN_STEER_TORQUE] = self.torque
            else:
                row[core.IN_STEER_MODE] = 1.0
                row[core.IN_STEER_ANGLE:core.IN_STEER_ACCEL + 1] = self.steer.x
            if self.speed_mode == "free":
                row[core.IN_DRIVE_TORQUE] = self.DRIVE_TORQUE * up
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
        return u
