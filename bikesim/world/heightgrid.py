"""Height grid files: a terrain as heights on a regular grid, in CSV.

::

    # comments anywhere (lines starting with #)
    x0,y0,dx,dy
    -20.0,-40.0,2.0,2.0
    0.0,0.1,0.3,...        # row 1: heights (m, up) at x = x0, y = y0, y0 + dy, ...
    0.1,0.2,0.4,...        # row 2: at x = x0 + dx
    ...

The header names the grid's corner (x0, y0: metres, frame N: x forward,
y right) and its spacings (m); each row after it holds the heights at
one x, from y0 rightwards, every row as long as the first. The surface is
the quintic B-spline on these nodes (bikesim.physics.surface_splines,
GRID: smooth to the third derivative, constant across its edges).

Every mistake names the file, the line (and column) and what was
expected; the grid's size is bounded (``MAX_NODES``, ``MAX_FILE``) before
it is held.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from bikesim.errors import InputError
from bikesim.files import number, regular_size, shown, text_lines

HEADER = ("x0", "y0", "dx", "dy")
MAX_NODES = 1_000_000          # 8 MB of coefficients; every node evaluated by the scene
MAX_FILE = 32 * 1024 * 1024    # bytes: MAX_NODES heights of up to 30 characters
MAX_HEIGHT = 1e4               # m up or down
MAX_COORDINATE = 1e6           # m: as a path's points
SPACING = (0.05, 1000.0)       # m between nodes
LIMIT_REASON = "the scene draws the terrain from every node and the grid is held in memory"


class GridError(InputError):
    """A height grid that cannot be used: the message names the file and line."""


def _numbers(path, line_no, text, names, check):
    """The line's comma-separated numbers, each checked by check(column
    from 0, v): None when it is good, else what was expected."""
    cells = [c.strip() for c in text.split(",")]
    out = []
    for col, cell in enumerate(cells, start=1):
        v = number(cell)
        what = check(col - 1, v) if v is not None else "a finite number"
        if what:
            name = f"{names[col - 1]!r}" if names else f"{col}"
            raise GridError(f"{path}:{line_no}: column {name}: {shown(cell)[:40]!r}: "
                            f"expected {what}")
        out.append(v)
    return out


def _header_values(path, line_no, text):
    cells = text.split(",")
    if len(cells) != 4:
        raise GridError(f"{path}:{line_no}: {len(cells)} fields, expected 4 "
                        "(x0,y0,dx,dy in metres)")

    def check(column, v):
        if column < 2:
            return None if abs(v) <= MAX_COORDINATE else \
                f"a corner within {MAX_COORDINATE:g} m"
        return None if SPACING[0] <= v <= SPACING[1] else \
            f"a spacing of {SPACING[0]:g} to {SPACING[1]:g} m"
    return _numbers(path, line_no, text, HEADER, check)


def _height(column, v):
    return None if abs(v) <= MAX_HEIGHT else f"a height within {MAX_HEIGHT:g} m (up)"


def load(path) -> np.ndarray:
    """Read a height grid file (see the module's docstring).

    Parameters
    ----------
    path : str or pathlib.Path

    Returns
    -------
    numpy.ndarray
        A GRID surface array (bikesim.physics.surface_splines.grid).

    Raises
    ------
    GridError
        Naming the file, the line and the column of what is wrong.
    """
    path = pathlib.Path(path)
    try:
        size = regular_size(path, "height grid", GridError)
    except OSError:
        size = 0                     # text_lines says why it cannot be read
    if size > MAX_FILE:
        raise GridError(f"{path}: {size / 1e6:.1f} MB is too large for a height grid: at "
                        f"most {MAX_FILE / 1e6:.0f} MB ({LIMIT_REASON})")
    header, corner, rows, width = None, None, [], None
    for line_no, line in text_lines(path, "height grid", GridError):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        if header is None:
            if [c.strip().lower() for c in text.split(",")] != list(HEADER):
                raise GridError(f"{path}:{line_no}: header {shown(text)[:60]!r}: expected "
                                f"{','.join(HEADER)} (the corner and the spacings, m)")
            header = line_no
        elif corner is None:
            corner = _header_values(path, line_no, text)
        else:
            row = _numbers(path, line_no, text, None, _height)
            width = len(row) if width is None else width
            if len(row) != width:
                raise GridError(f"{path}:{line_no}: {len(row)} heights, expected {width} "
                                "(as many as the first row)")
            if (len(rows) + 1) * width > MAX_NODES:
                raise GridError(f"{path}:{line_no}: more than {MAX_NODES} heights "
                                f"({LIMIT_REASON})")
            rows.append(row)
    if header is None or corner is None:
        raise GridError(f"{path}: no grid: expected a header {','.join(HEADER)}, its "
                        "values and rows of heights")
    if len(rows) < 2 or width < 2:
        raise GridError(f"{path}: {len(rows)} row(s) of {width or 0} height(s): a grid "
                        "needs at least 2 rows of 2")
    x0, y0, dx, dy = corner
    far = max(abs(x0 + (len(rows) - 1) * dx), abs(y0 + (width - 1) * dy))
    if not math.isfinite(far) or far > MAX_COORDINATE:
        raise GridError(f"{path}:{header + 1}: the grid reaches {far:.4g} m: expected it "
                        f"within {MAX_COORDINATE:g} m")
    from bikesim.physics import surface_splines     # numba: only when a grid is read
    return surface_splines.grid((x0, y0), (dx, dy), np.array(rows))


def save(path, surface) -> None:
    """Write a GRID surface array as a height grid file (its coefficients
    are the heights), which ``load`` reads back exactly."""
    x0, y0, dx, dy, nx, ny = surface[1:7]
    heights = np.asarray(surface[7:], float).reshape(int(nx), int(ny))
    lines = ["# height grid (bikesim.world.heightgrid): rows along x, heights in m",
             ",".join(HEADER), ",".join(repr(float(v)) for v in (x0, y0, dx, dy))]
    lines += [",".join(repr(float(v)) for v in row) for row in heights]
    pathlib.Path(path).write_text("\n".join(lines) + "\n")
