"""Game controllers through pygame's joystick layer (SDL): device profiles,
the axis mapping pipeline, a device input source with hot-plug, and the
tilt estimator for inertial sensors.

Profiles (``config/devices/*.toml``) say which axis drives which input and
how: raw axis value (-1..1) -> centre offset -> inversion (centred axes) ->
pedal rest (an axis resting at -1 or +1 maps to 0..1, pressed = 1) -> dead zone (rescaled) ->
response curve (linear, or expo: (1-e) x + e x^3) -> scale to physical units
(``range``: the value at full deflection) -> first-order low-pass
(``cutoff`` Hz). Buttons trigger actions (pause, reset, steer_mode,
camera, recenter).
"""

from __future__ import annotations

import math
import pathlib
import tomllib
from dataclasses import dataclass, field

import numpy as np

from bikesim import _core as core
from bikesim.engine import Follower

ROOT = pathlib.Path(__file__).resolve().parents[1]
PROFILE_DIR = ROOT / "config" / "devices"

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


class ProfileError(ValueError):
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
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ProfileError(f"{path}: {key} = {v!r}: expected {lo} to {hi}")
    return v


def load_profile(path) -> Profile:
    path = pathlib.Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ProfileError(f"{path}: no such device profile") from None
    except tomllib.TOMLDecodeError as e:
        raise ProfileError(f"{path}: not valid TOML: {e}") from None
    for key in data:
        if key not in ("name", "match", "guid", "axes", "buttons", "imu", "hats",
                       "imu_axes"):
            raise ProfileError(f"{path}: unknown key {key!r}: expected name, match, "
                               "[axes.TARGET], [buttons]")
    match = data.get("match", [])
    if not isinstance(match, list) or not all(isinstance(m, str) for m in match):
        raise ProfileError(f"{path}: match = {match!r}: expected a list of names")
    axes = {}
    for target, table in data.get("axes", {}).items():
        if target not in TARGETS:
            raise ProfileError(f"{path}: axes.{target}: unknown input: expected one "
                               f"of {', '.join(TARGETS)}")
        for k in table:
            if k not in AXIS_KEYS:
                raise ProfileError(f"{path}: axes.{target}.{k}: unknown key: expected "
                                   f"one of {', '.join(AXIS_KEYS)}")
        if "axis" not in table or "range" not in table:
            raise ProfileError(f"{path}: axes.{target}: needs axis and range")
        kw = dict(axis=_number(path, f"axes.{target}.axis", table["axis"], 0, 255, True),
                  range=_number(path, f"axes.{target}.range", table["range"]))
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
        imu[k] = float(_number(path, f"imu.{k}", v))
    hats = {}
    for action, spec in data.get("hats", {}).items():
        if action not in ACTIONS:
            raise ProfileError(f"{path}: hats.{action}: unknown action: expected one "
                               f"of {', '.join(ACTIONS)}")
        if (not isinstance(spec, list) or len(spec) != 2 or not isinstance(spec[0], int)
                or spec[1] not in HAT_DIRECTIONS):
            raise ProfileError(f"{path}: hats.{action} = {spec!r}: expected [hat, "
                               f"direction] with direction one of {', '.join(HAT_DIRECTIONS)}")
        hats[action] = (spec[0], spec[1])
    imu_axes = {}
    for k, v in data.get("imu_axes", {}).items():
        if k not in IMU_AXIS_KEYS:
            raise ProfileError(f"{path}: imu_axes.{k}: unknown key: expected "
                               f"{', '.join(IMU_AXIS_KEYS)}")
        integer = k in ("gyro", "acc_y", "acc_z")
        imu_axes[k] = _number(path, f"imu_axes.{k}", v, 0 if integer else None,
                              255 if integer else None, integer)
    if imu_axes and not {"gyro", "acc_y", "acc_z"} <= set(imu_axes):
        raise ProfileError(f"{path}: imu_axes: needs gyro, acc_y and acc_z axes")
    return Profile(str(data.get("name", path.stem)), path, tuple(match), axes, buttons,
                   tuple(guid), imu, hats, imu_axes)


def shipped_profiles() -> list:
    return [load_profile(p) for p in sorted(PROFILE_DIR.glob("*.toml"))]


def user_profile_dir() -> pathlib.Path:
    import os
    base = os.environ.get("XDG_CONFIG_HOME") or str(pathlib.Path.home() / ".config")
    return pathlib.Path(base) / "bikesim" / "devices"


def user_profiles() -> list:
    d = user_profile_dir()
    return [load_profile(p) for p in sorted(d.glob("*.toml"))] if d.is_dir() else []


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


class LowPass:
    """First-order low-pass filter (cutoff in Hz; 0 passes through)."""

    def __init__(self, cutoff):
        self.cutoff = cutoff
        self.y = None

    def __call__(self, x, dt):
        if self.cutoff <= 0 or self.y is None or dt <= 0:
            self.y = x
            return x
        a = dt / (dt + 1.0 / (2 * math.pi * self.cutoff))
        self.y += a * (x - self.y)
        return self.y


class DeviceSource:
    """An input source for the engine from one joystick and its profile.

    poll(dt) reads the device (call it once per frame, after pumping
    pygame's events); the engine's steps until the next poll use those
    values. An imposed steer angle follows the wheel through a critically
    damped follower, so its rate and acceleration are continuous.
    handle_event() keeps track of unplugging and replugging: while the
    device is away the source is ``paused`` (with a message) and gives no
    inputs; it resumes when a device matching the profile returns."""

    FOLLOW_OMEGA = 40.0    # rad/s: the steer angle follows the wheel in ~50 ms

    def __init__(self, joystick, profile: Profile, actions=None):
        profile.check_device(joystick.get_numaxes(), joystick.get_numbuttons())
        for action, (hat, _) in profile.hats.items():
            if hat >= joystick.get_numhats():
                raise ProfileError(f"{profile.path}: hats.{action}: hat {hat}: the "
                                   f"device has {joystick.get_numhats()} hats")
        self.js = joystick
        self.profile = profile
        self.actions = actions or {}
        self.duration = None
        self.provides = set(profile.axes)
        self.filters = {t: LowPass(m.cutoff) for t, m in profile.axes.items()}
        self.values = {t: 0.0 for t in profile.axes}
        self.steer = Follower(self.FOLLOW_OMEGA)
        self.recentre = 0.0
        self._buttons = {}
        self.paused = False
        self.message = ""
        self.instance_id = joystick.get_instance_id()

    def poll(self, dt):
        if self.paused:
            return
        for target, m in self.profile.axes.items():
            raw = self.js.get_axis(m.axis)
            v = m.value(raw)
            if target == "steer_angle":
                v -= self.recentre
            self.values[target] = self.filters[target](v, dt)
        pressed = {a: bool(self.js.get_button(b)) for a, b in self.profile.buttons.items()}
        for action, (hat, direction) in self.profile.hats.items():
            pressed[action] = pressed.get(action, False) or \
                self.js.get_hat(hat) == HAT_DIRECTIONS[direction]
        for action, down in pressed.items():
            if down and not self._buttons.get(action, False):
                if action == "recenter" and "steer_angle" in self.values:
                    self.recentre += self.values["steer_angle"]
                elif action in self.actions:
                    self.actions[action]()
            self._buttons[action] = down

    def handle_event(self, ev, pygame):
        """Hot-plug: returns "removed", "returned" or None."""
        if ev.type == pygame.JOYDEVICEREMOVED and ev.instance_id == self.instance_id:
            self.paused = True
            self.message = (f"{self.profile.name}: device unplugged - paused, "
                            "keyboard takes over; plug it back in to go on")
            return "removed"
        if ev.type == pygame.JOYDEVICEADDED and self.paused:
            js = pygame.joystick.Joystick(ev.device_index)
            if self.profile.matches(js.get_name(), js.get_guid()) or not self.profile.match:
                self.js = js
                self.instance_id = js.get_instance_id()
                self.paused = False
                self.message = f"{self.profile.name}: back"
                return "returned"
        return None

    def inputs(self, t0, dt, n, steer_mode=0.0, speed_mode=0.0):
        u = np.zeros((n, core.N_INPUT))
        if self.paused:
            u[:, core.IN_STEER_MODE] = steer_mode
            u[:, core.IN_SPEED_MODE] = speed_mode
            return u
        for target, v in self.values.items():
            if target != "steer_angle":
                u[:, TARGETS[target]] = v
        u[:, core.IN_SPEED_MODE] = 1.0 if "speed" in self.values else speed_mode
        if "steer_angle" in self.values:
            u[:, core.IN_STEER_MODE] = 1.0
            target = self.values["steer_angle"]
            for k in range(n):
                u[k, core.IN_STEER_ANGLE:core.IN_STEER_ACCEL + 1] = self.steer.step(target, dt)
        else:
            u[:, core.IN_STEER_MODE] = steer_mode
        return u


class TiltEstimator:
    """Rider lean from an inertial sensor: a complementary filter of the
    gyro's roll rate (integrated; its bias removed by calibration) and the
    accelerometer's tilt (atan2 of lateral and vertical specific force;
    noisy but drift-free). Calibration at rest gives the gyro bias and the
    upright zero; ``sign`` (+1/-1) fixes the axis direction (from holding
    the sensor tilted to the rider's right)."""

    def __init__(self, time_constant=0.5, calibration=None):
        self.tau = time_constant
        c = calibration or {}
        self.bias = c.get("bias", 0.0)
        self.zero = c.get("zero", 0.0)
        self.sign = c.get("sign", 1.0)
        self.lean = None

    @property
    def calibration(self):
        return {"bias": self.bias, "zero": self.zero, "sign": self.sign}

    def calibrate_rest(self, gyro, acc_y, acc_z):
        """Samples taken upright and still."""
        self.bias = float(np.mean(gyro))
        self.zero = float(np.mean(np.arctan2(acc_y, acc_z)))
        self.lean = 0.0

    def calibrate_direction(self, acc_y, acc_z):
        """Samples with the sensor tilted to the rider's right."""
        tilt = float(np.mean(np.arctan2(acc_y, acc_z))) - self.zero
        self.sign = 1.0 if tilt > 0 else -1.0

    def update(self, gyro, acc_y, acc_z, dt):
        tilt = self.sign * (math.atan2(acc_y, acc_z) - self.zero)
        if self.lean is None:
            self.lean = tilt
            return self.lean
        a = self.tau / (self.tau + dt)
        self.lean = a * (self.lean + self.sign * (gyro - self.bias) * dt) + (1 - a) * tilt
        return self.lean


class CombinedSource:
    """Several devices at once (a wheel to steer, an IMU to lean): each
    channel comes from the first source that provides it."""

    def __init__(self, sources):
        self.sources = list(sources)
        self.duration = None
        self.provides = set().union(*(getattr(s, "provides", set()) for s in sources))

    @property
    def paused(self):
        return any(getattr(s, "paused", False) for s in self.sources)

    def poll(self, dt):
        for s in self.sources:
            if hasattr(s, "poll"):
                s.poll(dt)

    def handle_event(self, ev, pygame):
        results = [s.handle_event(ev, pygame) for s in self.sources
                   if hasattr(s, "handle_event")]
        return next((r for r in results if r), None)

    def inputs(self, t0, dt, n, steer_mode=0.0, speed_mode=0.0):
        u = np.zeros((n, core.N_INPUT))
        u[:, core.IN_STEER_MODE] = steer_mode
        u[:, core.IN_SPEED_MODE] = speed_mode
        taken = set()
        groups = {"steer_angle": (core.IN_STEER_MODE, core.IN_STEER_ANGLE,
                                  core.IN_STEER_RATE, core.IN_STEER_ACCEL),
                  "lean_angle": (core.IN_UPPER_LEAN, core.IN_UPPER_LEAN_RATE,
                                 core.IN_UPPER_LEAN_ACCEL),
                  "speed": (core.IN_SPEED_MODE, core.IN_SPEED, core.IN_SPEED_RATE)}
        for s in self.sources:
            if getattr(s, "paused", False):
                continue                 # unplugged: the next source takes over
            rows = s.inputs(t0, dt, n, steer_mode, speed_mode)
            for ch in getattr(s, "provides", set()):
                if ch in taken:
                    continue
                taken.add(ch)
                cols = groups.get(ch, (TARGETS[ch],))
                u[:, list(cols)] = rows[:, list(cols)]
        return u


class SyntheticSensors:
    """Sensor samples from arrays (tests, replays): (gyro roll rate rad/s,
    lateral and vertical specific force m/s^2) per read."""

    def __init__(self, gyro, acc_y, acc_z):
        self.samples = list(zip(gyro, acc_y, acc_z))
        self.k = 0

    def read(self):
        s = self.samples[min(self.k, len(self.samples) - 1)]
        self.k += 1
        return s


class ControllerSensors:
    """The gyro and accelerometer of a game controller (DualShock,
    DualSense, Switch pads) through SDL's sensor calls, via the SDL that
    pygame loaded. Axes as SDL reports them: gyro (pitch, yaw, roll) rad/s,
    accelerometer (x, y, z) m/s^2; roll and the x/y plane give the lean for
    a pad held level. Virtual pads carry no sensors, so this path needs a
    real pad; SyntheticSensors feeds the same estimator in tests."""

    SDL_SENSOR_ACCEL, SDL_SENSOR_GYRO = 1, 2

    def __init__(self, device_index):
        import ctypes
        path = next(line.split()[-1] for line in open("/proc/self/maps")
                    if "/libSDL2-2" in line)
        self.sdl = sdl = ctypes.CDLL(path)
        sdl.SDL_GameControllerOpen.restype = ctypes.c_void_p
        sdl.SDL_GameControllerHasSensor.argtypes = [ctypes.c_void_p, ctypes.c_int]
        sdl.SDL_GameControllerSetSensorEnabled.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
        sdl.SDL_GameControllerGetSensorData.argtypes = [
            ctypes.c_void_p, ctypes.c_int, ctypes.POINTER(ctypes.c_float), ctypes.c_int]
        if not sdl.SDL_IsGameController(device_index):
            raise RuntimeError(f"device {device_index} is not a game controller")
        self.pad = sdl.SDL_GameControllerOpen(device_index)
        for sensor in (self.SDL_SENSOR_ACCEL, self.SDL_SENSOR_GYRO):
            if not sdl.SDL_GameControllerHasSensor(self.pad, sensor):
                raise RuntimeError("this controller reports no gyro/accelerometer")
            sdl.SDL_GameControllerSetSensorEnabled(self.pad, sensor, 1)
        self._buf = (ctypes.c_float * 3)()

    def read(self):
        sdl, buf = self.sdl, self._buf
        sdl.SDL_GameControllerGetSensorData(self.pad, self.SDL_SENSOR_GYRO, buf, 3)
        roll_rate = float(buf[2])
        sdl.SDL_GameControllerGetSensorData(self.pad, self.SDL_SENSOR_ACCEL, buf, 3)
        return roll_rate, float(buf[0]), float(buf[1])


class JoystickSensors:
    """An IMU seen as a joystick with raw gyro and accelerometer axes (the
    profile's [imu_axes]): samples for the tilt estimator."""

    def __init__(self, joystick, profile: Profile):
        a = profile.imu_axes
        if not a:
            raise ValueError(f"{profile.path}: no [imu_axes]: this profile does not "
                             "describe an IMU")
        self.js, self.axes = joystick, a
        self.gyro_range = a.get("gyro_range", 8.0)
        self.acc_range = a.get("acc_range", 2 * 9.81)

    def read(self):
        js, a = self.js, self.axes
        return (js.get_axis(a["gyro"]) * self.gyro_range,
                js.get_axis(a["acc_y"]) * self.acc_range,
                js.get_axis(a["acc_z"]) * self.acc_range)


class ImuSource:
    """Upper-body lean from an inertial sensor: sensor samples -> tilt
    estimator -> a smooth lean_angle command (with rate and acceleration)."""

    FOLLOW_OMEGA = 20.0

    def __init__(self, sensors, estimator: TiltEstimator, gain=1.0, limit=0.5):
        self.sensors = sensors
        self.est = estimator
        self.gain = gain             # upper-body lean per rider lean
        self.limit = limit
        self.duration = None
        self.provides = {"lean_angle"}
        self.lean = Follower(self.FOLLOW_OMEGA)
        self.target = 0.0

    def poll(self, dt):
        g, ay, az = self.sensors.read()
        self.target = max(-self.limit, min(self.limit, self.gain * self.est.update(g, ay, az, dt)))

    def inputs(self, t0, dt, n, steer_mode=0.0, speed_mode=0.0):
        u = np.zeros((n, core.N_INPUT))
        u[:, core.IN_STEER_MODE] = steer_mode
        u[:, core.IN_SPEED_MODE] = speed_mode
        for k in range(n):
            u[k, core.IN_UPPER_LEAN:core.IN_UPPER_LEAN_ACCEL + 1] = self.lean.step(self.target, dt)
        return u


class ForceFeedback:
    """The steer torque the rider should feel (required in steer-angle
    mode) sent to the device as rumble intensity (0..1 over max_torque),
    where SDL can; off unless asked for. Returns the intensity sent."""

    def __init__(self, joystick, max_torque=5.0, period=0.1):
        self.js = joystick
        self.max_torque = max_torque
        self.period = period
        self.ok = True

    def send(self, steer_torque) -> float:
        level = min(1.0, abs(steer_torque) / self.max_torque)
        if self.ok:
            try:
                if not self.js.rumble(level, level, int(self.period * 1000) + 20):
                    self.ok = False          # the device has no rumble
            except Exception:
                self.ok = False
        return level


def describe(pygame):
    """Connected devices: (index, name, guid, axes, buttons, hats, profile)."""
    rows = []
    for i in range(pygame.joystick.get_count()):
        js = pygame.joystick.Joystick(i)
        p = choose_profile(js.get_name(), js.get_numaxes(), guid=js.get_guid())
        rows.append((i, js.get_name(), js.get_guid(), js.get_numaxes(),
                     js.get_numbuttons(), js.get_numhats(), p.name if p else "(none)"))
    return rows


def open_device(pygame, spec, profile_path=None):
    """(joystick, profile) for a device given by index or name; a clear
    ValueError listing what is connected when nothing matches."""
    n = pygame.joystick.get_count()
    chosen = None
    if spec is not None and str(spec).isdigit() and int(spec) < n:
        chosen = pygame.joystick.Joystick(int(spec))
    else:
        for i in range(n):
            js = pygame.joystick.Joystick(i)
            if spec is None or str(spec).lower() in js.get_name().lower():
                chosen = js
                break
    if chosen is None:
        listing = "; ".join(f"{r[0]}: {r[1]}" for r in describe(pygame)) or "none"
        raise ValueError(f"no device matching {spec!r} (connected: {listing})")
    profile = (load_profile(profile_path) if profile_path else
               choose_profile(chosen.get_name(), chosen.get_numaxes(), guid=chosen.get_guid()))
    if profile is None:
        raise ValueError(f"{chosen.get_name()}: no axes and no profile for it")
    return chosen, profile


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
        for key, target in (("throttle", "drive_torque"), ("brake", "brake_rear")):
            moved = np.abs(s[key] - centre)
            moved[steer_axis] = 0.0
            if key == "brake" and "drive_torque" in axes:
                moved[axes["drive_torque"].axis] = 0.0
            a = int(np.argmax(moved))
            if moved[a] > 0.5:
                rest = 1.0 if centre[a] > 0.5 else -1.0 if centre[a] < -0.5 else None
                if rest is None:
                    # a centred axis pressed one way: treat it as half a pedal
                    axes[target] = AxisMap(axis=a, range=30.0 if key == "throttle" else 60.0,
                                           invert=bool(s[key][a] < centre[a]), deadzone=0.05)
                else:
                    axes[target] = AxisMap(axis=a, range=30.0 if key == "throttle" else 60.0,
                                           rest=rest, deadzone=0.02)
        return Profile(self.name, pathlib.Path(""), (self.js.get_name(),), axes, {},
                       (self.js.get_guid(),),
                       self.estimator.calibration if self.estimator is not None else {})
