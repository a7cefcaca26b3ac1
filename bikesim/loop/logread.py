"""Reading a run log back (``bikesim replay LOG``): the CSV and NPZ readers
behind ``bikesim.loop.log.read_log``, and the checks every log passes.

A log read back is a table of numbers the player draws as it stands, so
it is checked whole before anything is drawn, and every problem is a
``LogReadError`` naming the file and the line (CSV) or the array and row
(NPZ) and the column:

* the columns: time and the state (``STATE_NAMES``) must be there, names
  once each, ``events`` last in a CSV header; in an NPZ every column is a
  1-D array of numbers (no strings, objects, complex numbers), all of one
  length. Pickled arrays are refused, never loaded (``allow_pickle`` stays
  False: loading a pickle can run code).
* the values: finite (no NaN or infinity, which is no state to draw) in
  time and every standard column (a rider's extra columns may hold NaN,
  "no target", but no infinity), at most ``MAX_MAGNITUDE`` across; times
  from 0 to ``MAX_TIME`` s, increasing row by row (not repeated, not back).
* events: a known kind (``EVENT_KINDS``) at a finite time; in an NPZ as
  many kinds (and messages) as times. A CSV row with only a time and events
  (a solve that failed after the last row) comes last.
* ``# set:`` lines (a ``settings`` array in an NPZ) are
  ``section.key=value`` texts that keep their place (``config.SetText``),
  so a bad value is blamed on the log's line, not on ``--set``.
* a ``# course:`` line (a one-string ``course`` array in an NPZ) names the
  course ridden: one line of at most ``MAX_COURSE_REFERENCE`` characters.
* sizes: at most ``MAX_LOG_BYTES`` of numbers (refused before they are
  allocated: an NPZ's array headers are read first) and ``MAX_COLUMNS``
  columns. The CSV is read line by line in Python, so Ctrl-C and SIGTERM
  stop it at once.
"""

from __future__ import annotations

import math
import pathlib
import struct
import zipfile
import zlib
from array import array

import numpy as np

from bikesim.errors import InputError
from bikesim.files import number, regular_size, shown, text_lines
from bikesim.loop.config import SetText
from bikesim.loop.events import EVENT_KINDS
from bikesim.loop.trace import MAX_TIME
from bikesim.physics.model import STATE_NAMES

# The numbers are held as 8-byte floats and replay copies them about three
# times more (states, outputs, inputs): 512 MiB of numbers keeps a replay
# within about 2 GiB. That is 1.5 million rows of a standard 44-column log
# (4 hours at 100 Hz); a log past it is refused before it is allocated.
MAX_LOG_BYTES = 512 * 1024 * 1024
# bikesim writes 44 columns and a rider's few more; every column costs a
# row's worth of memory and a header of more is no log of bikesim's
MAX_COLUMNS = 1024
# beyond any quantity a ride reaches (positions in m, wheel angles in rad
# over MAX_TIME s); a larger number is a damaged file, not a state to draw
MAX_MAGNITUDE = 1e9
REQUIRED = ("time",) + tuple(STATE_NAMES)
NPZ_OTHER = ("event_time", "event_kind", "event_message", "settings", "course")
MAX_COURSE_REFERENCE = 4096   # characters: a course name or a file's path
_SIZE_REASON = (f"at most {MAX_LOG_BYTES // 2**20} MiB of numbers, so that a "
                "replay's copies fit in about 2 GiB of memory")


class LogReadError(InputError):
    """A log file that cannot be read back: the message names the file, and
    the line and column where it can."""


def setting(where: str, text: str) -> SetText:
    """A ``# set: section.key=value`` text of a log, named by ``where``
    (``"FILE:LINE"`` or ``"FILE: settings[3]"``) in any later message."""
    name = text.split("=", 1)[0].strip()
    if "=" not in text or "." not in name or " " in name or not text.isprintable():
        raise LogReadError(f"{where}: # set: {shown(text)}: expected "
                           "'# set: section.key=value'")
    return SetText(text, f"{where}: # set: {text}")


def check_table(path, columns: dict, standard, place) -> None:
    """The checks every log's numbers pass (see the module docstring).

    columns: name -> 1-D float64 array, all of one length (at least one
    row); standard: the columns that must be finite; place(row) -> the
    text a message names a row by ("FILE:LINE" or "FILE: row N")."""
    for name, values in columns.items():
        finite = np.isfinite(values)
        bad = ~finite if name in standard else np.isinf(values)
        bad |= finite & (np.abs(np.where(finite, values, 0.0)) > MAX_MAGNITUDE)
        if bad.any():
            k = int(np.argmax(bad))
            v = float(values[k])
            why = (f"expected a number within +-{MAX_MAGNITUDE:g} (no ride reaches "
                   "more)" if math.isfinite(v) else
                   "expected a finite number (no NaN or infinity: there is no state "
                   "to draw)" if name in standard else
                   "expected a finite number or nan")
            raise LogReadError(f"{place(k)}: column {shown(name)!r} = {v!r}: {why}")
    t = columns["time"]
    if t.min() < 0.0 or t.max() > MAX_TIME:
        k = int(np.argmax((t < 0.0) | (t > MAX_TIME)))
        raise LogReadError(f"{place(k)}: time {float(t[k])!r} s: expected 0 to "
                           f"{MAX_TIME:g} s")
    back = np.flatnonzero(np.diff(t) <= 0.0)
    if len(back):
        k = int(back[0]) + 1
        what = "repeats" if t[k] == t[k - 1] else "is before"
        raise LogReadError(f"{place(k)}: time {float(t[k])!r} s {what} the row before's "
                           f"{float(t[k - 1])!r} s: a log's times increase row by row")


def check_event(where: str, t: float, kind: str) -> None:
    """An event of a log: a known kind at a finite time in the log's range."""
    if kind not in EVENT_KINDS:
        raise LogReadError(f"{where}: event {shown(kind)!r}: expected one of "
                           f"{', '.join(EVENT_KINDS)}")
    if not (math.isfinite(t) and 0.0 <= t <= MAX_TIME):
        raise LogReadError(f"{where}: event {kind} at {t!r} s: expected a time of 0 "
                           f"to {MAX_TIME:g} s")


def _row_limit(path, line_no, width) -> int:
    if width > MAX_COLUMNS:
        raise LogReadError(f"{path}:{line_no}: {width} columns: a log has at most "
                           f"{MAX_COLUMNS} (bikesim writes 44 and a rider's few)")
    return MAX_LOG_BYTES // (8 * max(1, width))


def _header(path, line_no, line) -> list:
    cells = line.split(",")
    _row_limit(path, line_no, len(cells))
    seen = set()
    for cell in cells:
        if not cell.strip() or not cell.isprintable():
            raise LogReadError(f"{path}:{line_no}: header column {shown(cell)!r}: "
                               "expected a column name")
        if cell in seen:
            raise LogReadError(f"{path}:{line_no}: header: column {shown(cell)!r} twice: "
                               "each column is named once")
        seen.add(cell)
    missing = [n for n in REQUIRED + ("events",) if n not in seen]
    if missing:
        raise LogReadError(f"{path}:{line_no}: not a bikesim log: the header "
                           f"has no {', '.join(missing[:3])} column")
    if cells[-1] != "events":
        raise LogReadError(f"{path}:{line_no}: header: the events column comes last "
                           f"(found {shown(cells[-1])!r} there)")
    return cells


def _bad_cell(path, line_no, header, cells) -> LogReadError:
    """The first cell of a row that is not a plain decimal number."""
    for name, cell in zip(header[:-1], cells[:-1]):     # the last is the events
        if number(cell) is None and cell.strip().lower() not in ("nan", "inf", "-inf",
                                                                  "+inf"):
            what = "time" if name == "time" else f"column {shown(name)!r}"
            return LogReadError(f"{path}:{line_no}: {what}: {shown(cell)!r} is not a "
                                "number")
    return LogReadError(f"{path}:{line_no}: a cell is not a number")


class _CsvRows:
    """The rows of a CSV log as they are read (numbers in one flat array,
    the line each row came from beside it)."""

    def __init__(self, path, line_no, header):
        self.path, self.header, self.header_line = path, header, line_no
        self.width = len(header)
        self.limit = _row_limit(path, line_no, self.width - 1)
        self.flat, self.lines, self.events = array("d"), array("q"), []
        self.event_row = None           # the line of an event-only row: the last

    def add(self, line_no, line):
        path = self.path
        if self.event_row is not None:
            raise LogReadError(f"{path}:{line_no}: a row after the event-only row on "
                               f"line {self.event_row}: that row (a time and events "
                               "only) comes last")
        cells = line.split(",")
        if len(cells) != self.width:
            short = " (cut short?)" if len(cells) < self.width else ""
            raise LogReadError(f"{path}:{line_no}: {len(cells)} fields{short}, expected "
                               f"{self.width} as in the header on line {self.header_line}")
        if all(c == "" for c in cells[1:-1]):       # an event-only row
            t = number(cells[0])
            if t is None:
                raise LogReadError(f"{path}:{line_no}: time {shown(cells[0])!r}: "
                                   "expected a number")
            if self.lines and t < self.flat[-(self.width - 1)]:
                raise LogReadError(f"{path}:{line_no}: event-only row at {t!r} s: before "
                                   "the row before's time")
            self.event_row = line_no
        else:
            if len(self.lines) >= self.limit:
                raise LogReadError(f"{path}:{line_no}: more than {self.limit} rows of "
                                   f"{self.width - 1} numbers: {_SIZE_REASON}")
            try:
                values = [float(c) for c in cells[:-1]]
            except ValueError:
                values = None
            # float() reads 1_0 (the events cell may hold lift_off)
            if values is None or any("_" in c for c in cells[:-1]):
                raise _bad_cell(path, line_no, self.header, cells)
            self.flat.extend(values)
            self.lines.append(line_no)
            t = values[0]
        for kind in filter(None, cells[-1].split(";")):
            check_event(f"{path}:{line_no}", t, kind)
            self.events.append((t, kind))


def course_reference(where: str, text: str) -> str:
    """The course a log names, checked: one non-empty line, not too long."""
    text = text.strip()
    if not text or len(text) > MAX_COURSE_REFERENCE or "\n" in text or "\x00" in text:
        raise LogReadError(f"{where}: course {shown(text[:80])!r}: expected a course's "
                           f"name or file (one line of 1 to {MAX_COURSE_REFERENCE} "
                           "characters)")
    return text


def read_csv(path, standard) -> tuple[dict, list, list, str | None]:
    """A CSV log's (columns, events, settings, course); see the module
    docstring."""
    path = pathlib.Path(path)
    rows, settings, course = None, [], None
    for line_no, line in text_lines(path, "log", LogReadError):
        if rows is None:
            if line.startswith("#"):
                if line.startswith("# set:"):
                    settings.append(setting(f"{path}:{line_no}", line[6:].strip()))
                elif line.startswith("# course:"):
                    course = course_reference(f"{path}:{line_no}", line[9:])
            elif line.strip():
                rows = _CsvRows(path, line_no, _header(path, line_no, line))
            continue
        if line.strip():
            rows.add(line_no, line)
    if rows is None:
        raise LogReadError(f"{path}: empty: expected a bikesim log's header line")
    if not len(rows.lines):
        raise LogReadError(f"{path}:{rows.header_line}: a header but no rows: nothing "
                           "to replay")
    table = np.frombuffer(rows.flat, dtype=float).reshape(len(rows.lines), -1)
    columns = {name: table[:, j] for j, name in enumerate(rows.header[:-1])}
    lines = rows.lines
    check_table(path, columns, set(standard) | set(REQUIRED),
                lambda k: f"{path}:{lines[k]}")
    return columns, rows.events, settings, course


# --- NPZ: array headers first (shape and type, no data), then the arrays

# what zipfile, zlib and numpy raise on a damaged archive or array (an
# unknown compression, an encrypted member, a header that lies)
_NPZ_READ_ERRORS = (OSError, EOFError, ValueError, zipfile.BadZipFile, zlib.error,
                    NotImplementedError, RuntimeError, OverflowError, struct.error)


def _open_zip(path) -> zipfile.ZipFile:
    try:
        regular_size(pathlib.Path(path), "log", LogReadError)   # a pipe would block
    except OSError:
        pass                        # said below, as zipfile meets it
    try:
        return zipfile.ZipFile(path)
    except FileNotFoundError:
        raise LogReadError(f"{path}: no such log file") from None
    except IsADirectoryError:
        raise LogReadError(f"{path}: is a folder, expected a log file") from None
    except PermissionError:
        raise LogReadError(f"{path}: cannot read the log (permission denied)") from None
    except OSError as e:
        raise LogReadError(f"{path}: cannot read the log: {e.strerror or e}") from None
    except _NPZ_READ_ERRORS:
        raise LogReadError(f"{path}: not a zip archive: an .npz log is a zip of .npy "
                           "arrays (bikesim run --out LOG.npz writes one)") from None


def _npy_header(path, zf, info):
    """(shape, dtype) of one .npy member, read from its header alone."""
    name = info.filename[:-4]
    try:
        with zf.open(info) as f:
            version = np.lib.format.read_magic(f)
            if version == (1, 0):
                shape, _, dtype = np.lib.format.read_array_header_1_0(f)
            elif version == (2, 0):
                shape, _, dtype = np.lib.format.read_array_header_2_0(f)
            else:
                raise ValueError(f"format version {version}, expected 1.0 or 2.0")
    except _NPZ_READ_ERRORS as e:
        raise LogReadError(f"{path}: array {shown(name)!r}: not an .npy array "
                           f"({shown(str(e))[:120]})") from None
    if dtype.hasobject:
        raise LogReadError(f"{path}: array {shown(name)!r} holds pickled Python objects: "
                           "bikesim reads no pickles (allow_pickle stays False: "
                           "loading one can run code)")
    return shape, dtype


def _npz_headers(path, zf) -> dict:
    infos = [i for i in zf.infolist() if i.filename.endswith(".npy")]
    if len(infos) > MAX_COLUMNS + len(NPZ_OTHER):
        raise LogReadError(f"{path}: {len(infos)} arrays: a log has at most "
                           f"{MAX_COLUMNS} columns (bikesim writes 44 and a rider's few)")
    headers, total = {}, 0
    for info in infos:
        name = info.filename[:-4]
        if name in headers:
            raise LogReadError(f"{path}: array {shown(name)!r} twice in the archive")
        shape, dtype = _npy_header(path, zf, info)
        headers[name] = (info, shape, dtype)
        total += 8 * math.prod(shape) if dtype.kind != "U" else dtype.itemsize * math.prod(shape)
        if total > MAX_LOG_BYTES:
            raise LogReadError(f"{path}: arrays of more than {MAX_LOG_BYTES // 2**20} MiB "
                               f"(at {shown(name)!r}): {_SIZE_REASON}")
    return headers


def _npz_kind(path, name, shape, dtype, kinds, expected):
    if len(shape) != 1:
        raise LogReadError(f"{path}: array {shown(name)!r} of shape {shape}: expected "
                           "one value per row (a 1-D array)")
    if dtype.kind not in kinds:
        raise LogReadError(f"{path}: array {shown(name)!r} of type {dtype}: expected "
                           f"{expected}")


def _npz_array(path, zf, info):
    try:
        with zf.open(info) as f:
            return np.lib.format.read_array(f, allow_pickle=False)
    except _NPZ_READ_ERRORS as e:
        raise LogReadError(f"{path}: array {shown(info.filename[:-4])!r} cannot be read "
                           f"(cut short or damaged: {shown(str(e))[:120]})") from None


def _npz_events(path, arrays) -> list:
    times = arrays.get("event_time", np.zeros(0))
    kinds = arrays.get("event_kind", np.zeros(0, str))
    if len(kinds) != len(times):
        raise LogReadError(f"{path}: {len(times)} event_time and {len(kinds)} event_kind "
                           "values: expected one kind for each event time")
    messages = arrays.get("event_message")
    if messages is not None and len(messages) != len(times):
        raise LogReadError(f"{path}: {len(messages)} event_message values for "
                           f"{len(times)} events: expected one for each")
    events = []
    for k, (t, kind) in enumerate(zip(times.tolist(), kinds.tolist())):
        check_event(f"{path}: event {k + 1}", float(t), str(kind))
        events.append((float(t), str(kind)))
    return events


def read_npz(path, standard) -> tuple[dict, list, list, str | None]:
    """An NPZ log's (columns, events, settings, course); see the module
    docstring."""
    path = pathlib.Path(path)
    with _open_zip(path) as zf:
        headers = _npz_headers(path, zf)
        missing = [n for n in REQUIRED if n not in headers]
        if missing:
            raise LogReadError(f"{path}: not a bikesim log: no {', '.join(missing[:3])} "
                               "array")
        for name, (_, shape, dtype) in headers.items():
            if name in ("event_kind", "event_message", "settings", "course"):
                _npz_kind(path, name, shape, dtype, "U", "text (an array of strings)")
            else:
                _npz_kind(path, name, shape, dtype, "fiu", "numbers (float64)")
        rows = headers["time"][1][0]
        for name, (_, shape, _) in headers.items():
            if name not in NPZ_OTHER and shape[0] != rows:
                raise LogReadError(f"{path}: column {shown(name)!r} has {shape[0]} rows, "
                                   f"time has {rows}: every column has one value per row")
        if rows == 0:
            raise LogReadError(f"{path}: no rows: nothing to replay")
        arrays = {name: _npz_array(path, zf, info) for name, (info, _, _) in headers.items()}
    columns = {k: v.astype(float) for k, v in arrays.items() if k not in NPZ_OTHER}
    check_table(path, columns, set(standard) | set(REQUIRED),
                lambda k: f"{path}: row {k + 1} of {rows}")
    settings = [setting(f"{path}: settings[{k}]", str(v))
                for k, v in enumerate(arrays.get("settings", np.zeros(0, str)).tolist())]
    course = arrays.get("course")
    if course is not None:
        if len(course) != 1:
            raise LogReadError(f"{path}: course: {len(course)} values: expected one "
                               "course's name or file")
        course = course_reference(f"{path}: course", str(course[0]))
    return columns, _npz_events(path, arrays), settings, course
