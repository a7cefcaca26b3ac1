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
  ``# cones: x,y x,y ...``: course markers (m, ground frame) for the scene.
"""

from __future__ import annotations

import csv
import math
import pathlib

import numpy as np

from bikesim.physics import core

# channel -> (input index, unit, description)
CHANNELS = {
    "steer_torque": (core.IN_STEER_TORQUE, "N m", "rider's torque about the steer axis"),
    "steer_angle": (core.IN_STEER_ANGLE, "rad", "imposed steer angle (angle mode)"),
    "handlebar_torque": (core.IN_HANDLEBAR_TORQUE, "N m",
                         "hands on the bar about the rear frame's forward axis"),
    "lean_angle": (core.IN_UPPER_LEAN, "rad", "upper-body lean relative to the rear frame"),
    "speed": (core.IN_SPEED, "m/s", "imposed speed"),
    "drive_torque": (core.IN_DRIVE_TORQUE, "N m", "pedalling torque on the rear wheel"),
    "brake_front": (core.IN_BRAKE_FRONT, "N m", "front brake torque (>= 0)"),
    "brake_rear": (core.IN_BRAKE_REAR, "N m", "rear brake torque (>= 0)"),
    "roll_torque": (core.IN_ROLL_TORQUE, "N m", "external roll torque on the rear frame"),
    "lateral_force": (core.IN_LATERAL_FORCE, "N", "external push to the right"),
}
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
NONNEGATIVE = ("brake_front", "brake_rear")


class TraceError(ValueError):
    """A trace file that cannot be used: the message names file, line and
    column."""


class Trace:
    """A loaded trace: knot times and, per channel, values and interpolation."""

    def __init__(self, path, times, channels, modes, markers=()):
        self.path = path
        self.markers = list(markers)        # course cones (x, y), m
        self.times = times                  # (k,)
        self.channels = channels            # name -> (values (k,), interpolation)
        self.modes = modes                  # name -> values (k,) as floats

    @property
    def provides(self) -> set:
        """The channels this trace commands."""
        return set(self.channels)

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    @classmethod
    def load(cls, path) -> "Trace":
        path = pathlib.Path(path)
        try:
            text = path.read_text()
        except FileNotFoundError:
            raise TraceError(f"{path}: no such trace file") from None
        except UnicodeDecodeError:
            raise TraceError(f"{path}: not a text (CSV) file") from None
        markers = []
        for i, line in enumerate(text.splitlines(), start=1):
            if line.lstrip().startswith("#") and "cones:" in line:
                for item in line.split("cones:", 1)[1].split():
                    try:
                        x, y = (float(v) for v in item.split(","))
                    except ValueError:
                        raise TraceError(f"{path}:{i}: cone {item!r}: expected "
                                         "x,y in metres") from None
                    markers.append((x, y))
        rows = [(i + 1, r) for i, r in enumerate(csv.reader(text.splitlines()))
                if r and not r[0].lstrip().startswith("#")
                and any(c.strip() for c in r)]
        if not rows:
            raise TraceError(f"{path}: empty trace: expected a header line "
                             "with a time column, then data rows")
        header_line, header = rows[0]
        names = [h.strip() for h in header]
        columns = []          # (name, interpolation)
        for col, raw in enumerate(names, start=1):
            name, _, interp = raw.partition(":")
            interp = interp or "linear"
            where = f"{path}:{header_line}: column {col} {raw!r}"
            if name != "time" and name not in CHANNELS and name not in MODE_COLUMNS:
                raise TraceError(
                    f"{where}: unknown channel: expected time, "
                    f"{', '.join(CHANNELS)}, {', '.join(MODE_COLUMNS)}")
            if interp not in INTERPOLATIONS:
                raise TraceError(f"{where}: unknown interpolation {interp!r}: "
                                 f"expected {', '.join(INTERPOLATIONS)}")
            if name in (c for c, _ in columns):
                raise TraceError(f"{where}: {name} appears twice")
            columns.append((name, interp))
        if "time" not in (c for c, _ in columns):
            raise TraceError(f"{path}:{header_line}: no 'time' column "
                             f"(columns: {', '.join(names)})")
        data = rows[1:]
        if not data:
            raise TraceError(f"{path}: empty trace: a header but no data rows")
        values = {name: [] for name, _ in columns}
        for line, row in data:
            if len(row) != len(columns):
                raise TraceError(f"{path}:{line}: {len(row)} fields, expected "
                                 f"{len(columns)} (as in the header)")
            for (name, _), cell in zip(columns, row):
                cell = cell.strip()
                where = f"{path}:{line}: column {name!r}"
                if name in MODE_COLUMNS:
                    options = MODE_COLUMNS[name][1]
                    if cell not in options:
                        raise TraceError(f"{where}: {cell!r}: expected "
                                         f"{' or '.join(options)}")
                    values[name].append(options[cell])
                    continue
                try:
                    v = float(cell)
                except ValueError:
                    raise TraceError(f"{where}: {cell!r} is not a number") from None
                if not math.isfinite(v):
                    raise TraceError(f"{where}: {cell}: expected a finite number")
                if name in NONNEGATIVE and v < 0:
                    raise TraceError(f"{where}: {cell}: a brake torque is a "
                                     "magnitude, expected >= 0")
                if name == "time" and values["time"] and v <= values["time"][-1]:
                    raise TraceError(
                        f"{where}: {cell} is not after the previous time "
                        f"{values['time'][-1]:g} (time must increase)")
                values[name].append(v)
        times = np.array(values.pop("time"))
        interp = dict(columns)
        channels = {n: (np.array(v), interp[n]) for n, v in values.items()
                    if n in CHANNELS}
        modes = {n: np.array(v) for n, v in values.items() if n in MODE_COLUMNS}
        return cls(path, times, channels, modes, markers)

    def inputs(self, t0: float, dt: float, n: int, steer_mode: float = 0.0,
               speed_mode: float = 0.0) -> np.ndarray:
        """Input rows (n x N_INPUT) for the steps starting at t0 + k dt.
        steer_mode/speed_mode: the configured modes, where the trace implies
        none."""
        t = t0 + dt * np.arange(n)
        u = np.zeros((n, core.N_INPUT))
        for name, (vals, how) in self.channels.items():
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
