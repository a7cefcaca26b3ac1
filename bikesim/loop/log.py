"""Run logs: CSV (default) or NPZ, one row per output sample.

Columns (units in the README): time, the state, derived speeds, the inputs
in force (steer and drive torque applied or, when imposed, required),
contact forces, energy, constraint residuals, and the events since the
previous row. The bicycle and the settings the run had (the sections a
recording carries, as ``section.key=value``) head the file, so that a
replay needs no ``--bike``: ``# set:`` comment lines above the CSV header
(read the CSV with ``comment="#"`` in pandas, or skip lines starting with
``#``), a ``settings`` array of strings in the NPZ. A ride on a course names it
(``# course: REF`` below the settings, a one-string ``course`` array in the
NPZ: the name of a shipped course or a course file's absolute path), so
that a replay draws the course's road and terrain. A headless run's log is byte-identical across repeated runs
(floats written in Python's shortest round-trip form). The CSV is flushed
every flush_interval seconds of wall time and on close, so an interrupted
run keeps what it had; NPZ is written on close (Ctrl-C and SIGTERM
included). The format follows the file's suffix (.csv or .npz); an event
after the last row (a solve that failed) gets a last row of its own that
holds only its time and the event.
"""

from __future__ import annotations

import io
import pathlib
import time
import zipfile
from dataclasses import dataclass, field

import numpy as np

from bikesim import files
from bikesim.errors import InputError
from bikesim.loop import logread
from bikesim.loop.engine import Listener
from bikesim.loop.logread import LogReadError  # noqa: F401  (read_log's error, here too)
from bikesim.physics import core
from bikesim.physics.model import STATE_NAMES

# (column, source, index): source "s" state, "o" outputs, "u" inputs
COLUMNS = (
    [(n, "s", i) for i, n in enumerate(STATE_NAMES)]
    + [("speed", "o", core.OUT_SPEED), ("lateral_speed", "o", core.OUT_LATERAL_SPEED),
       ("yaw_rate", "o", core.OUT_YAW_RATE), ("pitch_rate", "o", core.OUT_PITCH_RATE),
       ("front_wheel_rate", "o", core.OUT_FRONT_WHEEL_RATE),
       ("lean_accel", "o", core.OUT_LEAN_ACCEL), ("steer_accel", "o", core.OUT_STEER_ACCEL),
       ("steer_torque", "o", core.OUT_STEER_TORQUE),
       ("handlebar_torque", "u", core.IN_HANDLEBAR_TORQUE),
       ("roll_torque", "u", core.IN_ROLL_TORQUE),
       ("lateral_force", "u", core.IN_LATERAL_FORCE),
       ("drive_torque", "o", core.OUT_DRIVE_TORQUE),
       ("brake_front", "u", core.IN_BRAKE_FRONT), ("brake_rear", "u", core.IN_BRAKE_REAR),
       ("hip_torque", "o", core.OUT_HIP_TORQUE),
       ("steer_mode", "u", core.IN_STEER_MODE), ("speed_mode", "u", core.IN_SPEED_MODE),
       ("rear_longitudinal_force", "o", core.OUT_REAR_LONGITUDINAL),
       ("rear_lateral_force", "o", core.OUT_REAR_LATERAL),
       ("rear_normal_force", "o", core.OUT_REAR_NORMAL),
       ("front_longitudinal_force", "o", core.OUT_FRONT_LONGITUDINAL),
       ("front_lateral_force", "o", core.OUT_FRONT_LATERAL),
       ("front_normal_force", "o", core.OUT_FRONT_NORMAL),
       ("kinetic_energy", "o", core.OUT_KINETIC),
       ("potential_energy", "o", core.OUT_POTENTIAL),
       ("energy", "o", core.OUT_ENERGY),
       ("residual_height", "o", core.OUT_RESIDUAL_HEIGHT),
       ("residual_lowest", "o", core.OUT_RESIDUAL_LOWEST)])
NAMES = ["time"] + [c for c, _, _ in COLUMNS] + ["events"]
# a terrain ride's 15th state entry (rad: the rear rim angle of
# physics.ground), logged after the standard columns like a rider's extras
XI_REAR_COLUMN = "xi_rear"
_S = np.array([i for _, s, i in COLUMNS if s == "s"])


def _table(batch, rows, extras=()):
    """The logged columns of the chosen step indices (rows x columns), a
    rider's extras last."""
    # the outputs exist at batch.output_steps, which the sampler's rows are
    # among (log rows and event steps get outputs)
    at = np.searchsorted(batch.output_steps, rows)
    parts = {"s": (batch.states, rows), "o": (batch.outputs, at), "u": (batch.inputs, rows)}
    out = np.empty((len(rows), len(COLUMNS) + 1 + len(extras)))
    out[:, 0] = batch.times[rows]
    for j, (_, src, i) in enumerate(COLUMNS, start=1):
        table, index = parts[src]
        out[:, j] = table[index, i]
    for j, name in enumerate(extras, start=len(COLUMNS) + 1):
        if name == XI_REAR_COLUMN:
            out[:, j] = batch.states[rows, core.N_STATE]
        else:
            out[:, j] = batch.extras[name][rows]
    return out


class _Sampler(Listener):
    """Picks the steps to log (every physics_rate / log_rate steps) and
    collects the events that happened since the previous row."""

    def __init__(self, physics_rate, log_rate, extras=()):
        self.every = max(1, int(round(physics_rate / log_rate)))
        self.count = 0
        self.pending = []
        self.extras = tuple(extras)
        self.names = NAMES[:-1] + list(self.extras) + NAMES[-1:]

    def on_event(self, event):
        self.pending.append((event.time, event.kind))

    def rows(self, batch):
        """Regular rows, plus a row at each step where an event happened."""
        n = len(batch.times)
        first = (-self.count) % self.every
        self.count += n
        rows = np.arange(first, n, self.every)
        if batch.events and n:
            dt = (batch.times[1] - batch.times[0]) if n > 1 else 1.0
            at = [int(round((e.time - batch.times[0]) / dt)) for e in batch.events]
            rows = np.union1d(rows, [k for k in at if 0 <= k < n])
        return rows.astype(np.int64)


HEADER = "# bikesim log: the bicycle and settings it ran with (bikesim replay reads them)"


class CsvLog(_Sampler):
    """Rows as CSV text; settings ("section.key=value") as ``# set:``
    lines above the column header."""

    def __init__(self, path, physics_rate, log_rate, flush_interval=0.5, extras=(),
                 settings=(), course=None):
        super().__init__(physics_rate, log_rate, extras)
        self.path = pathlib.Path(path)
        files.check_write(self.path, "log")       # never over a file this run read
        self.file = open(self.path, "w", newline="")
        if settings or course:
            self.file.write(HEADER + "\n" + "".join(f"# set: {s}\n" for s in settings))
        if course:
            self.file.write(f"# course: {course}\n")
        self.file.write(",".join(self.names) + "\n")
        self.file.flush()
        self.flush_interval = flush_interval
        self._flushed = time.monotonic()

    def on_batch(self, batch):
        rows = self.rows(batch)
        if len(rows) == 0:
            return
        buf = io.StringIO()
        for row in _table(batch, rows, self.extras).tolist():
            # events go to the first row at or after them
            here = [k for et, k in self.pending if et <= row[0] + 1e-9]
            if here:
                self.pending = [(et, k) for et, k in self.pending
                                if et > row[0] + 1e-9]
            buf.write(",".join(map(repr, row)) + "," + ";".join(here) + "\n")
        self.file.write(buf.getvalue())
        now = time.monotonic()
        if now - self._flushed >= self.flush_interval:
            self.file.flush()
            self._flushed = now

    def close(self):
        if self.file.closed:
            return
        try:
            if self.pending:
                t = self.pending[-1][0]
                self.file.write(repr(float(t)) + "," * (len(self.names) - 2) + ","
                                + ";".join(k for _, k in self.pending) + "\n")
                self.pending = []
            self.file.flush()
        finally:
            try:
                self.file.close()
            except OSError:
                pass            # the flush above already said what failed


class NpzLog(_Sampler):
    """Columns as arrays in a .npz (deterministic: fixed zip timestamps);
    settings ("section.key=value") as the ``settings`` array of strings."""

    def __init__(self, path, physics_rate, log_rate, flush_interval=0.5, extras=(),
                 settings=(), course=None):
        super().__init__(physics_rate, log_rate, extras)
        self.path = pathlib.Path(path)
        self.settings = list(settings)
        self.course = course
        self.tables = []
        self.event_log = []
        self._closed = False

    def on_batch(self, batch):
        rows = self.rows(batch)
        if len(rows):
            self.tables.append(_table(batch, rows, self.extras))

    def on_event(self, event):
        self.event_log.append((event.time, event.kind, event.message))
        super().on_event(event)

    def close(self):
        if self._closed:
            return
        self._closed = True
        table = (np.concatenate(self.tables) if self.tables
                 else np.zeros((0, len(self.names) - 1)))
        arrays = {name: table[:, j] for j, name in enumerate(self.names[:-1])}
        arrays["event_time"] = np.array([e[0] for e in self.event_log], float)
        arrays["event_kind"] = np.array([e[1] for e in self.event_log], str)
        arrays["event_message"] = np.array([e[2] for e in self.event_log], str)
        arrays["settings"] = np.array(self.settings, str)
        if self.course:
            arrays["course"] = np.array([self.course], str)
        files.check_write(self.path, "log")       # never over a file this run read
        with zipfile.ZipFile(self.path, "w", zipfile.ZIP_DEFLATED) as zf:
            for name, arr in arrays.items():
                info = zipfile.ZipInfo(name + ".npy", date_time=(1980, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                with zf.open(info, "w", force_zip64=True) as f:
                    np.lib.format.write_array(f, np.ascontiguousarray(arr),
                                              allow_pickle=False)


class LogError(InputError):
    """A log that cannot be written as asked: the message names the file
    and the option or key."""


FORMATS = {".csv": "csv", ".npz": "npz"}


def log_format(path, configured: str = "auto", option: str = "log.format") -> str:
    """The format of a log file: its suffix decides (.csv, .npz, in any
    case); a configured format other than "auto" must agree."""
    suffix = pathlib.Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise LogError(f"{path}: a log must end in .csv or .npz (got "
                       f"{suffix or 'no suffix'!r})")
    fmt = FORMATS[suffix]
    if configured not in ("auto", fmt):
        raise LogError(f"{option} {configured} disagrees with {path} (a {fmt} "
                       f"file): name the file .{configured} or leave {option} out")
    return fmt


def open_log(path, cfg, fmt: str | None = None, extras=(), terrain=False,
             course: str | None = None):
    """A CSV or NPZ log at path (fmt from log_format, else worked out here);
    extras: a rider's columns (its ``extras``), after the standard ones;
    terrain: the states carry xi_rear (a ``GroundModel``'s), logged last;
    course: the course ridden, as ``bikesim.world.course.reference`` gives
    it (None: none). The log names its bicycle and settings (those a
    recording carries) and its course."""
    from bikesim.loop.record import settings_of
    fmt = fmt or log_format(path, cfg["log"]["format"])
    cls = NpzLog if fmt == "npz" else CsvLog
    extras = tuple(extras) + ((XI_REAR_COLUMN,) if terrain else ())
    return cls(path, cfg["physics"]["rate"], cfg["log"]["rate"],
               cfg["log"]["flush_interval"], extras, settings_of(cfg), course)


@dataclass
class LoadedLog:
    """A log read back: columns (name -> array, rows with numbers only: an
    event-only last row is left out), events [(time, kind)] and the
    settings it names ("section.key=value", for ``config.load``'s sets;
    none in a log from before logs named them) and the course it was
    ridden on (its reference; None: none, or a log from before logs named
    it, replayed on flat ground)."""
    path: pathlib.Path
    columns: dict
    events: list
    settings: list = field(default_factory=list)
    course: str | None = None

    @property
    def times(self) -> np.ndarray:
        return self.columns["time"]

    def states(self) -> np.ndarray:
        """(rows x N_STATE) state vectors, N_STATE + 1 with a terrain
        ride's xi_rear last."""
        names = list(STATE_NAMES) + ([XI_REAR_COLUMN] if XI_REAR_COLUMN in self.columns
                                     else [])
        return np.column_stack([self.columns[n] for n in names])

    def outputs(self) -> np.ndarray:
        """(rows x N_OUT) outputs where the log has them (NaN elsewhere)."""
        out = np.full((len(self.times), core.N_OUT), np.nan)
        for name, src, i in COLUMNS:
            if src == "o" and name in self.columns:
                out[:, i] = self.columns[name]
        out[:, core.OUT_STATUS] = core.STATUS_OK
        return out

    def inputs(self) -> np.ndarray:
        """(rows x N_INPUT) inputs where the log has them (zero elsewhere)."""
        u = np.zeros((len(self.times), core.N_INPUT))
        for name, src, i in COLUMNS:
            if src == "u" and name in self.columns:
                u[:, i] = self.columns[name]
        return u


def read_log(path) -> LoadedLog:
    """A CSV or NPZ log written by bikesim, checked whole (see
    ``bikesim.loop.logread``): LogReadError naming the file, the line or
    row and the column if it is not one, or holds what cannot be replayed
    (NaN or infinite states, times not increasing, unknown events, more
    than ``logread.MAX_LOG_BYTES`` of numbers)."""
    path = pathlib.Path(path)
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise LogReadError(f"{path}: a log ends in .csv or .npz (got "
                           f"{path.suffix or 'no suffix'!r})")
    if fmt == "npz":        # read by numpy, not files.text_lines: noted here
        files.note_read(path, "log", LogReadError)
    reader = logread.read_npz if fmt == "npz" else logread.read_csv
    columns, events, settings, course = reader(path, NAMES[:-1])
    return LoadedLog(path, columns, events, settings, course)
