"""Device profiles: which axis drives which input and how.

Profiles (``config/devices/*.toml``; the user's own in
``~/.config/bikesim/devices`` come first) are matched by name or GUID. The
mapping pipeline (``AxisMap``): raw axis value (-1..1) -> centre offset ->
inversion (centred axes) -> pedal rest (an axis resting at -1 or +1 maps to
0..1, pressed = 1) -> dead zone (rescaled) -> response curve (linear, or
expo: (1-e) x + e x^3) -> scale to physical units (``range``: the value at
full deflection); the source then low-passes it (``cutoff`` Hz). Buttons
and hat directions trigger actions (pause, reset, steer_mode, camera,
recenter).
"""

from __future__ import annotations

import math
import pathlib
import sys
import tomllib
from dataclasses import dataclass, field

from bikesim import userdirs
from bikesim.errors import InputError
from bikesim.files import read_text
from bikesim.physics import core
from bikesim.resources import config_file

PROFILE_DIR = config_file("devices")

TARGETS = {
    "steer_angle": core.IN_STEER_ANGLE, "steer_torque": core.IN_STEER_TORQUE,
    "handlebar_torque": core.IN_HANDLEBAR_TORQUE, "lean_angle": core.IN_UPPER_LEAN,
    "speed": core.IN_SPEED, "drive_torque": core.IN_DRIVE_TORQUE,
    "brake_front": core.IN_BRAKE_FRONT, "brake_rear": core.IN_BRAKE_REAR,
}
ACTIONS = ("pause", "reset", "steer_mode", "camera", "recenter")
HAT_DIRECTIONS = {"up": (0, 1), "down": (0, -1), "left": (-1, 0), "right": (1, 0)}
# an IMU seen as a joystick with raw axes: which axis, and the physical value
# at full deflection (rad/s for the gyro's roll rate, m/s^2 for the
# accelerometer's lateral and vertical axes)
IMU_AXIS_KEYS = ("gyro", "acc_y", "acc_z", "gyro_range", "acc_range")
AXIS_KEYS = ("axis", "range", "invert", "centre", "deadzone", "curve", "expo",
             "cutoff", "rest")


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


def _number(path, key, v, lo=None, hi=None, integer=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or (integer and not isinstance(v, int)):
        raise ProfileError(f"{path}: {key} = {v!r}: expected {'an integer' if integer else 'a number'}")
    if not math.isfinite(v):
        raise ProfileError(f"{path}: {key} = {v!r}: expected a finite number")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ProfileError(f"{path}: {key} = {v!r}: expected {lo} to {hi}")
    return v


def _table(path, key, v):
    if not isinstance(v, dict):
        raise ProfileError(f"{path}: {key} = {v!r}: expected a table [{key}]")
    return v


MAX_RANGE = 1e4     # the value at full deflection, SI (rad, N m, m/s)
TABLES = ("axes", "buttons", "imu", "hats", "imu_axes")


def load_profile(path) -> Profile:
    path = pathlib.Path(path)
    text = read_text(path, "device profile", ProfileError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ProfileError(f"{path}: not valid TOML: {e}") from None
    for key in data:
        if key not in ("name", "match", "guid") + TABLES:
            raise ProfileError(f"{path}: unknown key {key!r}: expected name, match, guid, "
                               "[axes.TARGET], [buttons], [hats], [imu], [imu_axes]")
        if key in TABLES:
            _table(path, key, data[key])
    if not isinstance(data.get("name", ""), str):
        raise ProfileError(f"{path}: name = {data['name']!r}: expected a string")
    match = data.get("match", [])
    if not isinstance(match, list) or not all(isinstance(m, str) for m in match):
        raise ProfileError(f"{path}: match = {match!r}: expected a list of names")
    axes = {}
    for target, table in data.get("axes", {}).items():
        if target not in TARGETS:
            raise ProfileError(f"{path}: axes.{target}: unknown input: expected one "
                               f"of {', '.join(TARGETS)}")
        _table(path, f"axes.{target}", table)
        for k in table:
            if k not in AXIS_KEYS:
                raise ProfileError(f"{path}: axes.{target}.{k}: unknown key: expected "
                                   f"one of {', '.join(AXIS_KEYS)}")
        if "axis" not in table or "range" not in table:
            raise ProfileError(f"{path}: axes.{target}: needs axis and range")
        kw = dict(axis=_number(path, f"axes.{target}.axis", table["axis"], 0, 255, True),
                  range=float(_number(path, f"axes.{target}.range", table["range"],
                                      -MAX_RANGE, MAX_RANGE)))
        if kw["range"] == 0:
            raise ProfileError(f"{path}: axes.{target}.range = 0: expected the (nonzero) "
                               "value at full deflection")
        if "invert" in table:
            if not isinstance(table["invert"], bool):
                raise ProfileError(f"{path}: axes.{target}.invert: expected true or false")
            kw["invert"] = table["invert"]
        for k, lo, hi in (("centre", -1, 1), ("deadzone", 0, 0.5), ("expo", 0, 1),
                          ("cutoff", 0, 1000)):
            if k in table:
                kw[k] = float(_number(path, f"axes.{target}.{k}", table[k], lo, hi))
        if "curve" in table:
            if table["curve"] not in ("linear", "expo"):
                raise ProfileError(f"{path}: axes.{target}.curve = {table['curve']!r}: "
                                   "expected linear or expo")
            kw["curve"] = table["curve"]
        if "rest" in table:
            if table["rest"] not in (-1, 1):
                raise ProfileError(f"{path}: axes.{target}.rest = {table['rest']!r}: "
                                   "expected -1 or 1 (where the pedal rests)")
            kw["rest"] = float(table["rest"])
        axes[target] = AxisMap(**kw)
    buttons = {}
    for action, b in data.get("buttons", {}).items():
        if action not in ACTIONS:
            raise ProfileError(f"{path}: buttons.{action}: unknown action: expected "
                               f"one of {', '.join(ACTIONS)}")
        buttons[action] = _number(path, f"buttons.{action}", b, 0, 255, True)
    guid = data.get("guid", [])
    if not isinstance(guid, list) or not all(isinstance(g, str) for g in guid):
        raise ProfileError(f"{path}: guid = {guid!r}: expected a list of hex strings")
    imu = {}
    for k, v in data.get("imu", {}).items():
        if k not in ("bias", "zero", "sign"):
            raise ProfileError(f"{path}: imu.{k}: unknown key: expected bias, zero, sign")
        imu[k] = float(_number(path, f"imu.{k}", v, *((-1, 1) if k == "sign" else (-10, 10))))
        if k == "sign" and imu[k] not in (-1.0, 1.0):
            raise ProfileError(f"{path}: imu.sign = {v!r}: expected 1 or -1")
    hats = {}
    for action, spec in data.get("hats", {}).items():
        if action not in ACTIONS:
            raise ProfileError(f"{path}: hats.{action}: unknown action: expected one "
                               f"of {', '.join(ACTIONS)}")
        if (not isinstance(spec, list) or len(spec) != 2 or isinstance(spec[0], bool)
                or not isinstance(spec[0], int) or not 0 <= spec[0] <= 255
                or not isinstance(spec[1], str) or spec[1] not in HAT_DIRECTIONS):
            raise ProfileError(f"{path}: hats.{action} = {spec!r}: expected [hat, "
                               f"direction] with direction one of {', '.join(HAT_DIRECTIONS)}")
        hats[action] = (spec[0], spec[1])
    imu_axes = {}
    for k, v in data.get("imu_axes", {}).items():
        if k not in IMU_AXIS_KEYS:
            raise ProfileError(f"{path}: imu_axes.{k}: unknown key: expected "
                               f"{', '.join(IMU_AXIS_KEYS)}")
        integer = k in ("gyro", "acc_y", "acc_z")
        imu_axes[k] = _number(path, f"imu_axes.{k}", v, 0 if integer else 1e-3,
                              255 if integer else 1e3, integer)
    if imu_axes and not {"gyro", "acc_y", "acc_z"} <= set(imu_axes):
        raise ProfileError(f"{path}: imu_axes: needs gyro, acc_y and acc_z axes")
    if not axes and not imu_axes:
        raise ProfileError(f"{path}: no [axes.TARGET] table: a profile maps at least "
                           f"one axis (targets: {', '.join(TARGETS)})")
    return Profile(str(data.get("name", path.stem)), path, tuple(match), axes, buttons,
                   tuple(guid), imu, hats, imu_axes)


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
