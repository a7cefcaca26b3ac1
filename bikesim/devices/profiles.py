"""Device profiles: which axis drives which input and how.

Profiles (``config/devices/*.toml``; the user's own in
``~/.config/bikesim/devices`` come first) are matched by name or GUID. The
mapping pipeline (``AxisMap``): raw axis value (-1..1) -> centre offset ->
inversion (centred axes) -> pedal rest (an axis resting at -1 or +1 maps to
0..1, pressed = 1) -> dead zone (rescaled) -> response curve (linear, or
expo: (1-e) x + e x^3) -> scale to physical units (``range``: the value at
full deflection); the source then low-passes it (``cutoff`` Hz). Buttons
and hat directions trigger actions (pause, reset, steer_mode, camera,
recenter). ``[force_feedback]`` (a wheel with a motor) scales the model's
handlebar torque to the device's force (``FeedbackSettings``).
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import sys
from dataclasses import dataclass, field

from bikesim import schema, userdirs
from bikesim.devices.feedback import FeedbackSettings
from bikesim.errors import InputError
from bikesim.physics import core
from bikesim.resources import config_file

PROFILE_DIR = config_file("devices")

TARGETS = {
    "steer_angle": core.IN_STEER_ANGLE, "steer_torque": core.IN_STEER_TORQUE,
    "handlebar_torque": core.IN_HANDLEBAR_TORQUE, "lean_angle": core.IN_UPPER_LEAN,
    "speed": core.IN_SPEED, "drive_torque": core.IN_DRIVE_TORQUE,
    # a pedal or trigger as pedalling power: its range is the most power (W)
    "drive_power": core.IN_DRIVE_POWER,
    "brake_front": core.IN_BRAKE_FRONT, "brake_rear": core.IN_BRAKE_REAR,
}
ACTIONS = ("pause", "reset", "steer_mode", "camera", "recenter")
HAT_DIRECTIONS = {"up": (0, 1), "down": (0, -1), "left": (-1, 0), "right": (1, 0)}


class ProfileError(InputError):
    """A malformed profile, or one naming what the device lacks: the message
    names the file and the key."""


@dataclass(frozen=True)
class AxisMap:
    axis: int
    range: float
    invert: bool = False
    centre: float = 0.0
    deadzone: float = 0.0
    curve: str = "linear"
    expo: float = 0.0
    cutoff: float = 0.0      # Hz; 0: no filter
    rest: float | None = None   # -1 or +1: a pedal resting there

    def shape(self, raw: float) -> float:
        """Raw axis -> normalised value (-1..1, or 0..1 for a pedal)."""
        x = raw - self.centre
        if self.invert and self.rest is None:   # a pedal's direction is its rest
            x = -x
        if self.rest is not None:
            x = (x - self.rest) / (-2.0 * self.rest)   # rest -> 0, far end -> 1
            x = min(max(x, 0.0), 1.0)
        x = min(max(x, -1.0), 1.0)
        if abs(x) <= self.deadzone:
            return 0.0
        x = math.copysign((abs(x) - self.deadzone) / (1.0 - self.deadzone), x)
        if self.curve == "expo":
            x = (1.0 - self.expo) * x + self.expo * x ** 3
        return x

    def value(self, raw: float) -> float:
        return self.range * self.shape(raw)


@dataclass(frozen=True)
class Profile:
    name: str
    path: pathlib.Path
    match: tuple
    axes: dict = field(default_factory=dict)       # target -> AxisMap
    buttons: dict = field(default_factory=dict)    # action -> button index
    guid: tuple = ()                               # substrings of SDL GUIDs
    imu: dict = field(default_factory=dict)        # bias, zero, sign (calibrated)
    hats: dict = field(default_factory=dict)       # action -> (hat, direction)
    imu_axes: dict = field(default_factory=dict)   # raw IMU on joystick axes
    force_feedback: FeedbackSettings | None = None  # None: no [force_feedback]

    def matches(self, device_name: str, guid: str = "") -> bool:
        n, g = device_name.lower(), guid.lower()
        return (any(m.lower() in n for m in self.match)
                or (bool(g) and any(x.lower() in g for x in self.guid)))

    def check_device(self, n_axes: int, n_buttons: int) -> None:
        for target, m in self.axes.items():
            if m.axis >= n_axes:
                raise ProfileError(f"{self.path}: axes.{target}.axis = {m.axis}: "
                                   f"the device has {n_axes} axes (0..{n_axes - 1})")
        for action, b in self.buttons.items():
            if b >= n_buttons:
                raise ProfileError(f"{self.path}: buttons.{action} = {b}: the "
                                   f"device has {n_buttons} buttons")
        for k in ("gyro", "acc_y", "acc_z"):
            if k in self.imu_axes and self.imu_axes[k] >= n_axes:
                raise ProfileError(f"{self.path}: imu_axes.{k} = {self.imu_axes[k]}: "
                                   f"the device has {n_axes} axes")

    @property
    def steer_mode(self) -> str:
        return "angle" if "steer_angle" in self.axes else "torque"


MAX_RANGE = 1e4     # the value at full deflection, SI (rad, N m, m/s)


def _unit_sign(v):
    ok = not isinstance(v, bool) and isinstance(v, (int, float)) and v in (-1, 1)
    return None if ok else "1 or -1"


def _hat(v):
    ok = (isinstance(v, list) and len(v) == 2 and not isinstance(v[0], bool)
          and isinstance(v[0], int) and 0 <= v[0] <= 255 and isinstance(v[1], str)
          and v[1] in HAT_DIRECTIONS)
    return None if ok else f"[hat, direction] with direction one of {', '.join(HAT_DIRECTIONS)}"


def _pedal_rest(v):
    ok = not isinstance(v, bool) and isinstance(v, (int, float)) and v in (-1, 1)
    return None if ok else "-1 or 1 (where the pedal rests)"


_AXIS = {
    "axis": schema.integer("the device's axis", 0, 255, schema.REQUIRED),
    "range": schema.number("the value at full deflection (rad, N m, m/s)", "SI",
                           -MAX_RANGE, MAX_RANGE, schema.REQUIRED,
                           check=lambda v: "the (nonzero) value at full deflection"
                           if v == 0 else None),
    "invert": schema.flag("reverse a centred axis", default_doc="false"),
    "centre": schema.number("the raw value at rest", "", -1.0, 1.0, default_doc="0"),
    "deadzone": schema.number("ignored around the centre (rescaled)", "", 0.0, 0.5,
                              default_doc="0"),
    "curve": schema.choice("the response curve", ("linear", "expo"), default_doc='"linear"'),
    "expo": schema.number("with curve = \"expo\": (1-e) x + e x^3", "", 0.0, 1.0,
                          default_doc="0"),
    "cutoff": schema.number("low-pass filter (0: none)", "Hz", 0.0, 1000.0, default_doc="0"),
    "rest": schema.value("a pedal resting at -1 or +1 maps to 0..1", _pedal_rest,
                         "-1 or 1", default_doc="none (a centred axis)"),
}
MAX_FEEDBACK_TORQUE = 30.0   # N m: above the strongest direct-drive wheel bases
FORCE_FEEDBACK = {
    "gain": schema.number("times the model's handlebar torque", "", 0.0, 10.0, 1.0),
    "max_torque": schema.number("the device's torque at full force (level 1)", "N m", 0.0,
                                MAX_FEEDBACK_TORQUE, 2.0, low_open=True),
    "rate": schema.number("most updates a second (G920s overflow their command queue "
                          "above 100)", "Hz", 1.0, 1000.0, 100.0),
    "spring": schema.number("the spring holding the wheel at the bicycle's steer stop",
                            "", 0.0, 1.0, 0.0),
    "damper": schema.number("the damper at the steer stop", "", 0.0, 1.0, 0.0),
    "friction": schema.number("a little friction everywhere", "", 0.0, 1.0, 0.0),
    "invert": schema.flag("reverse the force (a device that turns the other way)", False),
}
SCHEMA = {
    "name": schema.text("the profile's name", default_doc="the file's stem"),
    "match": schema.texts("parts of device names it is for (none: any device)", []),
    "guid": schema.texts("parts of SDL GUIDs it is for", [], "a list of hex strings"),
    "axes": schema.entries("an axis driving an input (" + ", ".join(TARGETS) + ")",
                           schema.table("", _AXIS, needs="needs axis and range"),
                           TARGETS, "input"),
    "buttons": schema.entries("the button for an action (" + ", ".join(ACTIONS) + ")",
                              schema.integer("the button", 0, 255), ACTIONS, "action"),
    "hats": schema.entries("the hat direction for an action: [hat, direction]",
                           schema.value("[hat, direction]", _hat, "[hat, \"up\"|\"down\"|"
                                        "\"left\"|\"right\"]"), ACTIONS, "action"),
    "imu": schema.table("the IMU's calibration (bikesim calibrate --imu writes it)", {
        "bias": schema.number("gyro bias", "rad/s", -10.0, 10.0),
        "zero": schema.number("the accelerometer's upright zero", "rad", -10.0, 10.0),
        "sign": schema.value("the lean's direction", _unit_sign, "1 or -1")}),
    "imu_axes": schema.table("an IMU seen as a joystick with raw sensor axes", {
        "gyro": schema.integer("the roll-rate gyro's axis", 0, 255),
        "acc_y": schema.integer("the lateral accelerometer's axis", 0, 255),
        "acc_z": schema.integer("the vertical accelerometer's axis", 0, 255),
        "gyro_range": schema.number("the gyro at full deflection", "rad/s", 1e-3, 1e3),
        "acc_range": schema.number("the accelerometers at full deflection", "m/s^2",
                                   1e-3, 1e3)}),
    "force_feedback": schema.table("a wheel's motor: the model's handlebar torque as its "
                                   "force (absent: none)", FORCE_FEEDBACK, schema.OPTIONAL),
}


def load_profile(path) -> Profile:
    """A device profile read and checked (``SCHEMA``).

    Raises
    ------
    ProfileError
        Naming the file, the key and its line.
    """
    path = pathlib.Path(path)
    data, text = schema.read(path, SCHEMA, "device profile", ProfileError)
    axes = {}
    for target, table in data["axes"].items():
        if "rest" in table:
            table = dict(table, rest=float(table["rest"]))
        axes[target] = AxisMap(**table)
    imu = {k: float(v) for k, v in data["imu"].items()}
    imu_axes = data["imu_axes"]
    if imu_axes and not {"gyro", "acc_y", "acc_z"} <= set(imu_axes):
        schema.refuse(ProfileError, path, text, ("imu_axes",),
                      "imu_axes: needs gyro, acc_y and acc_z axes")
    if not axes and not imu_axes:
        raise ProfileError(f"{path}: no [axes.TARGET] table: a profile maps at least "
                           f"one axis (targets: {', '.join(TARGETS)})")
    feedback = data.get("force_feedback")
    return Profile(data.get("name", path.stem), path, tuple(data["match"]), axes,
                   data["buttons"], tuple(data["guid"]), imu,
                   {a: tuple(h) for a, h in data["hats"].items()}, imu_axes,
                   None if feedback is None else FeedbackSettings(**feedback))


_REPORTED = set()


def _load_all(paths) -> list:
    """The profiles that load; a broken one is skipped with a message on
    stderr (once), so that it cannot keep every other device from working.
    Asked for by name (--profile), a broken profile is an error instead."""
    out = []
    for p in paths:
        try:
            out.append(load_profile(p))
        except ProfileError as e:
            if str(p) not in _REPORTED:
                _REPORTED.add(str(p))
                print(f"bikesim: skipped a device profile: {e}", file=sys.stderr)
    return out


def shipped_profiles() -> list:
    return _load_all(sorted(PROFILE_DIR.glob("*.toml")))


def user_profile_dir() -> pathlib.Path:
    """The user's device profiles, in the user's config folder (bikesim.userdirs)."""
    return userdirs.config_dir() / "devices"


def user_profiles() -> list:
    d = user_profile_dir()
    return _load_all(sorted(d.glob("*.toml"))) if d.is_dir() else []


def write_profile(path, profile: Profile) -> None:
    """A profile as TOML (what bikesim calibrate writes)."""
    lines = [f'name = "{profile.name}"',
             "match = [" + ", ".join(f'"{m}"' for m in profile.match) + "]", ""]
    for target, m in profile.axes.items():
        lines.append(f"[axes.{target}]")
        lines.append(f"axis = {m.axis}")
        lines.append(f"range = {m.range!r}")
        if m.invert:
            lines.append("invert = true")
        for k in ("centre", "deadzone", "expo", "cutoff"):
            if getattr(m, k):
                lines.append(f"{k} = {getattr(m, k)!r}")
        if m.curve != "linear":
            lines.append(f'curve = "{m.curve}"')
        if m.rest is not None:
            lines.append(f"rest = {int(m.rest)}")
        lines.append("")
    if profile.buttons:
        lines.append("[buttons]")
        lines += [f"{a} = {b}" for a, b in profile.buttons.items()]
        lines.append("")
    if profile.imu:
        lines.append("[imu]")
        lines += [f"{k} = {v!r}" for k, v in profile.imu.items()]
    if profile.force_feedback is not None:      # calibrating keeps the wheel's force
        lines += ([""] if lines[-1] else []) + ["[force_feedback]"]
        for k, v in dataclasses.asdict(profile.force_feedback).items():
            lines.append(f"{k} = {str(v).lower() if isinstance(v, bool) else repr(v)}")
    pathlib.Path(path).parent.mkdir(parents=True, exist_ok=True)
    pathlib.Path(path).write_text("\n".join(lines) + "\n")


def choose_profile(device_name: str, n_axes: int, profiles=None,
                   guid: str = "") -> Profile | None:
    """The first profile matching the name or GUID (user profiles in
    ~/.config/bikesim/devices come first); the generic one for any device
    with an axis; None for a device without axes."""
    profiles = profiles if profiles is not None else user_profiles() + shipped_profiles()
    for p in profiles:
        if (p.match or p.guid) and p.matches(device_name, guid):
            return p
    if n_axes >= 1:
        return next((p for p in profiles if not p.match), None)
    return None
