"""Scripted input traces: CSV files that drive a headless ride.

Format: a header line, then one row per time. A ``time`` column (s,
increasing) and one column per input channel (README: "Input traces"):

    time,steer_torque,lateral_force:hold,steer_mode
    0.0, 0.0, 0.0, torque
    ...

* Channels and units: CHANNELS below. Absent channels are zero, or not
  imposed (steer angle, speed).
* Interpolation per channel, by a suffix on its name: ``:linear`` (default),
  ``:hold`` (zero-order hold) or ``:cubic`` (Catmull-Rom, with continuous
  rates: use it for imposed angles and speeds, whose rates and accelerations
  come from the interpolant). Before the first and after the last row the end
  values hold.
* ``steer_mode`` (torque/angle) and ``speed_mode`` (free/imposed) columns
  switch modes during the trace (held until the next row). Without them, a
  ``steer_angle`` column means steer-angle mode and a ``speed`` column means
  imposed speed throughout; otherwise the configuration's modes apply.
* Lines starting with ``#`` and blank lines are ignored, except
  ``# cones: x,y x,y ...``: course markers (m, ground frame) for the scene;
  ``# set: section.key=value``: a configuration key the trace was recorded
  with (``bikesim run`` applies these before its own ``--set``); and
  ``# reset: t``: the ride was reset (R) at t s, and a replay is too.
* ``steer_angle_rate``/``_accel``, ``lean_angle_rate``/``_accel`` and
  ``speed_rate`` give an imposed channel's rates outright (a recorded ride
  holds every value per step); otherwise they come from the interpolant.
* Numbers are plain decimals (``1e-3``, not ``1_000``, ``nan`` or ``inf``);
  times run from 0 to MAX_TIME; each channel has a range (CHANNELS) beyond
  which a value is a mistake, not a ride. UTF-8 text (a BOM is skipped),
  LF or CRLF line ends.
"""

from __future__ import annotations

import csv
import pathlib
from array import array

import numpy as np

from bikesim.errors import InputError
from bikesim.files import number, shown, text_lines
from bikesim.loop.config import SetText
from bikesim.physics import core

# channel -> (input index, unit, description, (lowest, highest) accepted)
CHANNELS = {
    "steer_torque": (core.IN_STEER_TORQUE, "N m", "rider's torque about the steer axis",
                     (-1000.0, 1000.0)),
    "steer_angle": (core.IN_STEER_ANGLE, "rad", "imposed steer angle (angle mode)",
                    (-1.5, 1.5)),
    "handlebar_torque": (core.IN_HANDLEBAR_TORQUE, "N m",
                         "hands on the bar about the rear frame's forward axis",
                         (-1000.0, 1000.0)),
    "lean_angle": (core.IN_UPPER_LEAN, "rad", "upper-body lean relative to the rear frame",
                   (-1.5, 1.5)),
    "speed": (core.IN_SPEED, "m/s", "imposed speed", (-50.0, 50.0)),
    "drive_torque": (core.IN_DRIVE_TORQUE, "N m", "pedalling torque on the rear wheel",
                     (-10000.0, 10000.0)),
    "drive_power": (core.IN_DRIVE_POWER, "W",
                    "pedalling power at the pedals (the drivetrain makes it rear-wheel torque)",
                    (-5000.0, 5000.0)),
    # the wind blows TOWARD wind_direction in the ground frame, measured like
    # yaw (0: along x, pi/2: along y), so a head wind at yaw 0 has direction pi
    "wind_speed": (core.IN_WIND_SPEED, "m/s", "the wind's speed over the ground",
                   (0.0, 60.0)),
    "wind_direction": (core.IN_WIND_DIRECTION, "rad",
                       "the direction the wind blows toward, measured like yaw",
                       (-100.0, 100.0)),
    "brake_front": (core.IN_BRAKE_FRONT, "N m", "front brake torque (>= 0)", (0.0, 10000.0)),
    "brake_rear": (core.IN_BRAKE_REAR, "N m", "rear brake torque (>= 0)", (0.0, 10000.0)),
    "roll_torque": (core.IN_ROLL_TORQUE, "N m", "external roll torque on the rear frame",
                    (-10000.0, 10000.0)),
    "lateral_force": (core.IN_LATERAL_FORCE, "N", "external push to the right",
                      (-100000.0, 100000.0)),
    # the rates of the imposed channels, given outright (a recorded ride):
    # they replace the ones taken from the interpolant
    "steer_angle_rate": (core.IN_STEER_RATE, "rad/s", "imposed steer rate", (-100.0, 100.0)),
    "steer_angle_accel": (core.IN_STEER_ACCEL, "rad/s^2", "imposed steer acceleration",
                          (-1e5, 1e5)),
    "lean_angle_rate": (core.IN_UPPER_LEAN_RATE, "rad/s", "upper-body lean rate",
                        (-100.0, 100.0)),
    "lean_angle_accel": (core.IN_UPPER_LEAN_ACCEL, "rad/s^2", "upper-body lean acceleration",
                         (-1e5, 1e5)),
    "speed_rate": (core.IN_SPEED_RATE, "m/s^2", "imposed speed's rate", (-1000.0, 1000.0)),
}
# the explicit rate channels, applied after (over) the interpolants' rates
RATE_CHANNELS = ("steer_angle_rate", "steer_angle_accel", "lean_angle_rate",
                 "lean_angle_accel", "speed_rate")
# what a rider (bikesim.rider) is asked for: name -> (column of the targets
# array, unit, description, range); not inputs of the model
TARGETS = {
    "target_heading": (0, "rad", "heading for the rider to turn to", (-100.0, 100.0)),
    "target_lean": (1, "rad", "lean for the rider to hold", (-1.5, 1.5)),
    "target_speed": (2, "m/s", "speed for the rider to hold", (-50.0, 50.0)),
    "target_yaw_rate": (3, "rad/s", "yaw rate for the rider to turn at", (-5.0, 5.0)),
}
MAX_TIME = 1e6        # s (11.6 days): a trace's times are 0 to this
# imposed channels: their rate and acceleration come from the interpolant
DERIVATIVES = {
    "steer_angle": (core.IN_STEER_RATE, core.IN_STEER_ACCEL),
    "lean_angle": (core.IN_UPPER_LEAN_RATE, core.IN_UPPER_LEAN_ACCEL),
    "speed": (core.IN_SPEED_RATE, None),
}
MODE_COLUMNS = {
    "steer_mode": (core.IN_STEER_MODE, {"torque": 0.0, "angle": 1.0}),
    "speed_mode": (core.IN_SPEED_MODE, {"free": 0.0, "imposed": 1.0}),
}
INTERPOLATIONS = ("linear", "hold", "cubic")


class TraceError(InputError):
    """A trace file that cannot be used: the message names file, line and
    column."""


class Trace:
    """A loaded trace: knot times and, per channel, values and interpolation."""

    def __init__(self, path, times, channels, modes, markers=(), settings=(), resets=()):
        self.path = path
        self.markers = list(markers)        # course cones (x, y), m
        self.settings = list(settings)      # "section.key=value" of "# set:" lines
        self.resets = np.array(sorted(resets), dtype=float)   # "# reset:" times, s
        self.times = times                  # (k,)
        self.channels = channels            # name -> (values (k,), interpolation)
        self.modes = modes                  # name -> values (k,) as floats

    @property
    def provides(self) -> set:
        """The channels this trace commands (targets for a rider included)."""
        return set(self.channels)

    def targets(self, t0: float, dt: float, n: int):
        """What the trace asks of a rider for the steps starting at t0 + k dt
        (n x 4 in TARGETS' columns, NaN where not given); None if nothing."""
        given = [name for name in self.channels if name in TARGETS]
        if not given:
            return None
        t = t0 + dt * np.arange(n)
        out = np.full((n, len(TARGETS)), np.nan)
        for name in given:
            vals, how = self.channels[name]
            out[:, TARGETS[name][0]] = _interpolate(self.times, vals, how, t)[0]
        return out

    @property
    def duration(self) -> float:
        return float(max(self.times[-1], self.resets[-1] if len(self.resets) else 0.0))

    def reset_steps(self, dt: float) -> np.ndarray:
        """The steps at which the ride was reset (the engine does it there)."""
        return np.round(self.resets / dt).astype(np.int64)

    @classmethod
    def load(cls, path, on_progress=None) -> "Trace":
        """Read a trace file line by line (bounded memory: a few times the
        numbers' size); on_progress(bytes read, total) as it goes. Every
        problem is a TraceError naming the file, line and column."""
        path = pathlib.Path(path)
        markers, settings, resets = [], [], []
        columns = None        # [(name, interpolation)] from the header
        values = None         # name -> array of floats
        header_line = None
        for line_no, line in text_lines(path, "trace file", TraceError, on_progress):
            stripped = line.strip()
            if line_no == 1 and stripped.startswith("# bikesim log"):
                raise TraceError(f"{path}:1: a bikesim log, not a trace: play it with "
                                 f"bikesim replay {path} (a trace is what a ride is "
                                 "given: ride --record writes one)")
            if stripped.startswith("#"):
                if "cones:" in stripped:
                    markers += _cones(path, line_no, stripped)
                directive = stripped[1:].strip()
                if directive.startswith("set:"):
                    settings.append(_setting(path, line_no, directive[4:].strip()))
                elif directive.startswith("reset:"):
                    resets.append(_reset_time(path, line_no, directive[6:].strip()))
                continue
            cells = (next(csv.reader([line])) if '"' in line else line.split(","))
            if not any(c.strip() for c in cells):
                continue
            if columns is None:
                header_line = line_no
                columns = _header(path, line_no, cells)
                values = {name: array("d") for name, _ in columns}
                continue
            _row(path, line_no, cells, columns, values)
        if columns is None:
            raise TraceError(f"{path}: empty trace: expected a header line "
                             "with a time column, then data rows")
        if not len(values["time"]):
            raise TraceError(f"{path}:{header_line}: empty trace: a header but no data rows")
        times = np.frombuffer(values.pop("time"), dtype=float)
        interp = dict(columns)
        channels = {n: (np.frombuffer(v, dtype=float), interp[n])
                    for n, v in values.items() if n in CHANNELS or n in TARGETS}
        modes = {n: np.frombuffer(v, dtype=float) for n, v in values.items()
                 if n in MODE_COLUMNS}
        return cls(path, times, channels, modes, markers, settings, resets)

    def inputs(self, t0: float, dt: float, n: int, steer_mode: float = 0.0,
               speed_mode: float = 0.0) -> np.ndarray:
        """Input rows (n x N_INPUT) for the steps starting at t0 + k dt.
        steer_mode/speed_mode: the configured modes, where the trace implies
        none."""
        t = t0 + dt * np.arange(n)
        u = np.zeros((n, core.N_INPUT))
        order = sorted(self.channels, key=lambda name: name in RATE_CHANNELS)
        for name in order:
            vals, how = self.channels[name]
            if name in TARGETS:
                continue
            v, d1, d2 = _interpolate(self.times, vals, how, t)
            u[:, CHANNELS[name][0]] = v
            if name in DERIVATIVES:
                i1, i2 = DERIVATIVES[name]
                u[:, i1] = d1
                if i2 is not None:
                    u[:, i2] = d2
        for name, (index, _) in MODE_COLUMNS.items():
            if name in self.modes:
                u[:, index] = _interpolate(self.times, self.modes[name],
                                           "hold", t)[0]
            elif name == "steer_mode":
                u[:, index] = 1.0 if "steer_angle" in self.channels else steer_mode
            else:
                u[:, index] = 1.0 if "speed" in self.channels else speed_mode
        return u


def _interpolate(tk, vk, how, t):
    """Value, first and second derivative of the interpolant at times t."""
    n = len(tk)
    zero = np.zeros_like(t)
    if n == 1:
        return np.full_like(t, vk[0]), zero, zero
    idx = np.clip(np.searchsorted(tk, t, side="right") - 1, 0, n - 2)
    before = t < tk[0]
    after = t >= tk[-1]
    if how == "hold":
        v = vk[np.clip(np.searchsorted(tk, t, side="right") - 1, 0, n - 1)]
        v = np.where(before, vk[0], v)
        return v, zero, zero
    h = tk[idx + 1] - tk[idx]
    s = np.clip((t - tk[idx]) / h, 0.0, 1.0)
    if how == "linear":
        slope = (vk[idx + 1] - vk[idx]) / h
        v = vk[idx] + s * (vk[idx + 1] - vk[idx])
        d1 = np.where(before | after, 0.0, slope)
        return v, d1, zero
    # cubic Hermite with Catmull-Rom tangents (one-sided at the ends)
    m = np.empty(n)
    m[1:-1] = (vk[2:] - vk[:-2]) / (tk[2:] - tk[:-2])
    m[0] = (vk[1] - vk[0]) / (tk[1] - tk[0])
    m[-1] = (vk[-1] - vk[-2]) / (tk[-1] - tk[-2])
    p0, p1 = vk[idx], vk[idx + 1]
    m0, m1 = m[idx] * h, m[idx + 1] * h
    s2, s3 = s * s, s * s * s
    v = ((2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0
         + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1)
    d1 = ((6 * s2 - 6 * s) * p0 + (3 * s2 - 4 * s + 1) * m0
          + (-6 * s2 + 6 * s) * p1 + (3 * s2 - 2 * s) * m1) / h
    d2 = ((12 * s - 6) * p0 + (6 * s - 4) * m0 + (-12 * s + 6) * p1
          + (6 * s - 2) * m1) / (h * h)
    outside = before | after
    return v, np.where(outside, 0.0, d1), np.where(outside, 0.0, d2)


def _is_float(text):
    """float() reads it (nan, inf, 1e999), though it is no finite number."""
    try:
        float(text)
        return "_" not in text
    except ValueError:
        return False


def _setting(path, line, text):
    """A "# set: section.key=value" line: a configuration key the trace was
    recorded with (bikesim run applies it before --set)."""
    name = text.split("=", 1)[0].strip()
    if "=" not in text or "." not in name or " " in name:
        raise TraceError(f"{path}:{line}: '# set: {text}': expected "
                         "'# set: section.key=value'")
    return SetText(text, f"{path}:{line}: # set: {shown(text)}")   # a bad value names this line


def _reset_time(path, line, text):
    v = number(text)
    if v is None or not 0.0 <= v <= MAX_TIME:
        raise TraceError(f"{path}:{line}: '# reset: {text}': expected a time of 0 to "
                         f"{MAX_TIME:g} s")
    return v


def _cones(path, line, text):
    out = []
    for item in text.split("cones:", 1)[1].split():
        xy = [number(v) for v in item.split(",")]
        if len(xy) != 2 or None in xy:
            raise TraceError(f"{path}:{line}: cone {item!r}: expected x,y in metres "
                             "(finite numbers)")
        out.append((xy[0], xy[1]))
    return out


def _header(path, line, cells):
    columns = []          # (name, interpolation)
    for col, raw in enumerate((c.strip() for c in cells), start=1):
        name, _, interp = raw.partition(":")
        name, interp = name.strip(), (interp.strip() or "linear")
        where = f"{path}:{line}: column {col} {raw!r}"
        if name != "time" and name not in CHANNELS and name not in MODE_COLUMNS \
                and name not in TARGETS:
            raise TraceError(
                f"{where}: unknown channel: expected time, "
                f"{', '.join(CHANNELS)}, {', '.join(MODE_COLUMNS)}, {', '.join(TARGETS)}")
        if interp not in INTERPOLATIONS:
            raise TraceError(f"{where}: unknown interpolation {interp!r}: "
                             f"expected {', '.join(INTERPOLATIONS)}")
        if name in (c for c, _ in columns):
            raise TraceError(f"{where}: {name} appears twice")
        columns.append((name, interp))
    if "time" not in (c for c, _ in columns):
        raise TraceError(f"{path}:{line}: no 'time' column "
                         f"(columns: {', '.join(c.strip() for c in cells)})")
    return columns


def _row(path, line, cells, columns, values):
    if len(cells) != len(columns):
        raise TraceError(f"{path}:{line}: {len(cells)} fields, expected "
                         f"{len(columns)} (as in the header)")
    for col, ((name, _), cell) in enumerate(zip(columns, cells), start=1):
        cell = cell.strip()
        where = f"{path}:{line}: column {name!r}"
        if name in MODE_COLUMNS:
            options = MODE_COLUMNS[name][1]
            if cell not in options:
                raise TraceError(f"{where}: {cell!r}: expected "
                                 f"{' or '.join(options)}")
            values[name].append(options[cell])
            continue
        spec = CHANNELS.get(name) or TARGETS.get(name)
        v = number(cell)
        if v is None:
            unit = spec[1] if spec else "s"
            raise TraceError(f"{where}: {cell}: expected a finite number ({unit})"
                             if _is_float(cell) else
                             f"{where}: {cell!r} is not a number (expected {unit})")
        if name == "time":
            if not 0.0 <= v <= MAX_TIME:
                raise TraceError(f"{where}: {cell}: expected a time of 0 to "
                                 f"{MAX_TIME:g} s")
            if values["time"] and v <= values["time"][-1]:
                raise TraceError(
                    f"{where}: {cell} is not after the previous time "
                    f"{values['time'][-1]:g} (time must increase)")
        else:
            lo, hi = spec[3]
            if not lo <= v <= hi:
                what = " (a brake torque is a magnitude)" if lo == 0 else ""
                raise TraceError(f"{where}: {cell}: expected {lo:g} to {hi:g} "
                                 f"{spec[1]}{what}")
        values[name].append(v)
