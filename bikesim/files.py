"""Reading the user's files and writing the program's outputs, with one
kind of message for everything that can go wrong: it names the file (and
the line where there is one) and says what was expected.

Every reader of a user file (configuration, trace, bicycle, parameter file,
device profile) goes through ``read_text`` or ``text_lines``; every output
(logs, pictures, videos, tables) is checked by ``check_output`` before any
work starts, so a run never fails at its end for a folder that did not
exist. The error type is the caller's (``error=``), so each file keeps its
own exception class. This module imports nothing of the project.
"""

from __future__ import annotations

import codecs
import math
import os
import pathlib
import re

# small files (configuration, bicycles, profiles) are read whole; a trace is
# read line by line
MAX_SMALL_FILE = 4 * 1024 * 1024

_UTF16_32 = (codecs.BOM_UTF32_LE, codecs.BOM_UTF32_BE, codecs.BOM_UTF16_LE,
             codecs.BOM_UTF16_BE)


# a plain decimal number as people write them in CSV and parameter files:
# no underscores (Python's float() takes "1_000"), no hex, no words
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def number(text: str) -> float | None:
    """A finite float from a decimal number's text, else None ("nan", "inf",
    "1_000", "0x10", "" and overflowing "1e999" are not numbers here)."""
    text = text.strip()
    if not _NUMBER.fullmatch(text):
        return None
    v = float(text)
    return v if math.isfinite(v) else None


def shown(text: str) -> str:
    """User text as it can be shown on one line of a message."""
    return text if text.isprintable() else repr(text)


def _open_error(path, what, e: OSError) -> str:
    if isinstance(e, FileNotFoundError):
        return f"{path}: no such {what}"
    if isinstance(e, IsADirectoryError) or path.is_dir():
        return f"{path}: is a folder, expected a {what}"
    if isinstance(e, PermissionError):
        return f"{path}: cannot read the {what} (permission denied)"
    return f"{path}: cannot read the {what}: {e.strerror or e}"


def _check_head(path, what, head: bytes) -> int:
    """Refuse UTF-16/32 and binary data; returns the length of a UTF-8 BOM
    (skipped) or 0."""
    if any(head.startswith(b) for b in _UTF16_32) or (
            len(head) >= 4 and head[1:4:2] == b"\x00\x00" and head[0] and head[2]):
        raise ValueError(f"{path}: the {what} is UTF-16 or UTF-32 encoded: "
                         "save it as UTF-8 text")
    nul = head.find(b"\x00")
    if nul >= 0:
        raise ValueError(f"{path}: not a text file (binary data at byte {nul}): "
                         f"expected a {what} in UTF-8 text")
    return len(codecs.BOM_UTF8) if head.startswith(codecs.BOM_UTF8) else 0


def _decode(path, what, data: bytes, first_line: int = 1) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = first_line + data.count(b"\n", 0, e.start)
        col = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise ValueError(f"{path}:{line}: column {col}: byte 0x{data[e.start]:02x} is "
                         f"not UTF-8 text: save the {what} as UTF-8") from None


def read_text(path, what: str = "file", error=ValueError,
              max_size: int = MAX_SMALL_FILE) -> str:
    """The whole text of a small UTF-8 file (a UTF-8 BOM is skipped; CRLF
    line ends are fine); every problem raises ``error`` naming the file."""
    path = pathlib.Path(path)
    try:
        if path.is_dir():
            raise IsADirectoryError(path)
        size = path.stat().st_size
        if size > max_size:
            raise error(f"{path}: {size / 1e6:.1f} MB is too large for a {what} "
                        f"(at most {max_size / 1e6:.0f} MB)")
        with open(path, "rb") as f:
            data = f.read(max_size + 1)
    except OSError as e:
        raise error(_open_error(path, what, e)) from None
    try:
        skip = _check_head(path, what, data[:4096])
        if b"\x00" in data:
            raise ValueError(f"{path}: not a text file (binary data at byte "
                             f"{data.index(bytes(1))}): expected a {what} in UTF-8 text")
        return _decode(path, what, data[skip:])
    except ValueError as e:
        raise error(str(e)) from None


def text_lines(path, what: str = "file", error=ValueError, on_progress=None):
    """(line number, text) for each line of a UTF-8 file of any size, read
    in bounded memory; ``on_progress(bytes read, total bytes)`` is called
    now and then. Line ends (LF or CRLF) are removed."""
    path = pathlib.Path(path)
    try:
        if path.is_dir():
            raise IsADirectoryError(path)
        total = path.stat().st_size
        f = open(path, "rb")
    except OSError as e:
        raise error(_open_error(path, what, e)) from None
    with f:
        done = 0
        try:
            head = f.read(4096)
            skip = _check_head(path, what, head)
            f.seek(skip)
            done = skip
            for number, raw in enumerate(f, start=1):
                done += len(raw)
                if b"\x00" in raw:
                    raise ValueError(f"{path}:{number}: not a text file (binary "
                                     f"data): expected a {what} in UTF-8 text")
                text = _decode(path, what, raw, number)
                yield number, text.rstrip("\r\n")
                if on_progress is not None and number % 65536 == 0:
                    on_progress(done, total)
        except OSError as e:
            raise error(f"{path}: reading the {what} failed: {e.strerror or e}") from None
        except ValueError as e:
            raise error(str(e)) from None
        if on_progress is not None:
            on_progress(total, total)


def check_output(path, what: str = "file", error=ValueError, inputs=(),
                 suffixes=None) -> pathlib.Path:
    """Check before any work that ``path`` can be written as a ``what``: its
    folder exists, it is not a folder itself, it is not one of the run's
    ``inputs`` (files read by this run) and, if given, its suffix is one of
    ``suffixes`` (compared case-insensitively). Returns the path."""
    path = pathlib.Path(path)
    if path.is_dir():
        raise error(f"{path}: is a folder: expected a file name for the {what}")
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise error(f"{path}: a {what} must end in {' or '.join(suffixes)} "
                    f"(got {path.suffix or 'no suffix'!r})")
    parent = path.parent
    if not parent.exists():
        raise error(f"{path}: folder {parent} does not exist (create it first)")
    if not parent.is_dir():
        raise error(f"{path}: {parent} is not a folder")
    for source in inputs:
        try:
            same = path.exists() and os.path.samefile(path, source)
        except OSError:
            same = False
        if same:
            raise error(f"{path}: is this run's own input: writing the {what} "
                        "there would destroy it; choose another name")
    if path.exists() and not os.access(path, os.W_OK):
        raise error(f"{path}: cannot write the {what} (permission denied)")
    if not os.access(parent, os.W_OK):
        raise error(f"{path}: cannot write the {what} in {parent} (permission denied)")
    return path


def check_output_folder(path, what: str = "folder", error=ValueError) -> pathlib.Path:
    """A folder to write many files into (frames): created if missing (with
    its parents only if they exist), refused if it is a file."""
    path = pathlib.Path(path)
    if path.exists() and not path.is_dir():
        raise error(f"{path}: is a file, expected a folder for the {what}")
    if not path.exists():
        if not path.parent.is_dir():
            raise error(f"{path}: folder {path.parent} does not exist (create it first)")
        try:
            path.mkdir()
        except OSError as e:
            raise error(f"{path}: cannot create the {what}: {e.strerror or e}") from None
    if not os.access(path, os.W_OK):
        raise error(f"{path}: cannot write the {what} (permission denied)")
    return path


def write_error(path, what: str, e: OSError) -> str:
    """The message for a write that failed part way (a full disk, say)."""
    return f"{path}: writing the {what} failed: {e.strerror or e}"
