"""Riding with devices: the keyboard, game wheels, joysticks, pads and IMUs
through pygame's joystick layer, mapped by profiles to the engine's inputs.

One concern per module: ``profiles`` (files, matching, the mapping
pipeline), ``sources`` (a device with hot-plug, several devices at once),
``imu`` (tilt estimator, sensor readers), ``feedback`` (rumble),
``calibration`` (the walk-through), ``keyboard``. The names below are the
package's face for its users; the modules import each other directly.
"""

from bikesim.devices.calibration import Calibration
from bikesim.devices.feedback import ForceFeedback
from bikesim.devices.imu import (ControllerSensors, ImuSource, JoystickSensors,
                                 SyntheticSensors, TiltEstimator)
from bikesim.devices.keyboard import KeyboardSource
from bikesim.devices.profiles import (ACTIONS, TARGETS, AxisMap, Profile, ProfileError,
                                      choose_profile, load_profile, shipped_profiles,
                                      user_profile_dir, user_profiles, write_profile)
from bikesim.devices.sources import (CombinedSource, DeviceSource, LowPass, describe,
                                     open_device)

__all__ = [
    "ACTIONS", "TARGETS", "AxisMap", "Calibration", "CombinedSource",
    "ControllerSensors", "DeviceSource", "ForceFeedback", "ImuSource",
    "JoystickSensors", "KeyboardSource", "LowPass", "Profile", "ProfileError",
    "SyntheticSensors", "TiltEstimator", "choose_profile", "describe",
    "load_profile", "open_device", "shipped_profiles", "user_profile_dir",
    "user_profiles", "write_profile",
]
