"""The calibration walk-through (centre, full left/right, pedals, and an IMU
upright then tilted), shared by ``bikesim calibrate`` and the app's K key.
"""

from __future__ import annotations

import pathlib

import numpy as np

from bikesim.devices.imu import TiltEstimator
from bikesim.devices.profiles import AxisMap, Profile

# W: a calibrated pedal or trigger fully pressed pedals this much (a fit
# rider's hard effort; the keyboard's Up key gives 250 W)
PEDAL_POWER = 400.0


class Calibration:
    """The calibration walk-through as steps, so that the terminal command
    and the app run the same thing: each step has a prompt; ``capture()``
    records the device's axes for the current step and moves on. At the end
    ``profile()`` is the calibrated profile: the steer axis (and its
    direction) from full left/right, the centre, pedals with their rest."""

    STEPS = (
        ("centre", "Let go of the wheel (or stick) so it is centred, then press Enter"),
        ("left", "Turn the wheel (or stick) fully LEFT and hold it, then press Enter"),
        ("right", "Now fully RIGHT and hold it, then press Enter"),
        ("throttle", "Release it; press the THROTTLE pedal (or trigger) fully and hold "
                     "it, then Enter (Enter alone if there is none)"),
        ("brake", "Release it; press the BRAKE pedal (or trigger) fully and hold it, "
                  "then Enter (Enter alone if there is none)"),
    )
    IMU_STEPS = (
        ("imu_upright", "Hold the IMU upright and still (as when you sit upright), "
                        "then press Enter"),
        ("imu_tilted", "Tilt it to your RIGHT (about 20 degrees) and hold it, then "
                       "press Enter"),
    )
    IMU_SAMPLES = 100

    def __init__(self, joystick, name=None, steer="angle", steer_range=0.6,
                 torque_range=4.0, sensors=None):
        """sensors: a ControllerSensors (or SyntheticSensors) to calibrate too."""
        self.sensors = sensors
        self.steps = self.STEPS + (self.IMU_STEPS if sensors is not None else ())
        self.estimator = TiltEstimator() if sensors is not None else None
        self.js = joystick
        self.name = name or f"{joystick.get_name()} (calibrated)"
        self.steer = steer
        self.steer_range = steer_range
        self.torque_range = torque_range
        self.samples = {}
        self.step = 0

    @property
    def done(self):
        return self.step >= len(self.steps)

    @property
    def prompt(self):
        return None if self.done else self.steps[self.step][1]

    def capture(self):
        key = self.steps[self.step][0]
        if key.startswith("imu_"):
            g, ay, az = (np.array(x) for x in zip(*[self.sensors.read()
                                                    for _ in range(self.IMU_SAMPLES)]))
            if key == "imu_upright":
                self.estimator.calibrate_rest(g, ay, az)
            else:
                self.estimator.calibrate_direction(ay, az)
        else:
            self.samples[key] = np.array([self.js.get_axis(i)
                                          for i in range(self.js.get_numaxes())])
        self.step += 1

    def profile(self) -> Profile:
        s = self.samples
        centre, left, right = s["centre"], s["left"], s["right"]
        swing = np.abs(right - left)
        steer_axis = int(np.argmax(swing))
        if swing[steer_axis] < 0.5:
            raise ValueError("the steer axis hardly moved between full left and "
                             "full right: calibrate again")
        invert = bool(right[steer_axis] < left[steer_axis])
        target = "steer_angle" if self.steer == "angle" else "steer_torque"
        rng = self.steer_range if self.steer == "angle" else self.torque_range
        axes = {target: AxisMap(axis=steer_axis, range=rng, invert=invert,
                                centre=float(np.clip(centre[steer_axis], -0.5, 0.5)),
                                deadzone=0.02)}
        for key, target in (("throttle", "drive_power"), ("brake", "brake_rear")):
            moved = np.abs(s[key] - centre)
            moved[steer_axis] = 0.0
            if key == "brake" and "drive_power" in axes:
                moved[axes["drive_power"].axis] = 0.0
            a = int(np.argmax(moved))
            if moved[a] > 0.5:
                rest = 1.0 if centre[a] > 0.5 else -1.0 if centre[a] < -0.5 else None
                if rest is None:
                    # a centred axis pressed one way: treat it as half a pedal
                    axes[target] = AxisMap(axis=a, range=PEDAL_POWER if key == "throttle" else 60.0,
                                           invert=bool(s[key][a] < centre[a]), deadzone=0.05)
                else:
                    axes[target] = AxisMap(axis=a, range=PEDAL_POWER if key == "throttle" else 60.0,
                                           rest=rest, deadzone=0.02)
        return Profile(self.name, pathlib.Path(""), (self.js.get_name(),), axes, {},
                       (self.js.get_guid(),),
                       self.estimator.calibration if self.estimator is not None else {})
