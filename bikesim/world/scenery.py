"""Where a course's scenery stands: trees and posts placed along the road
beside it, and whether a point or a building stands on it.

Every question here is "is anything of the road near this point", asked
for thousands of points against a road of up to 400,000 samples
(``bikesim.world.path.MAX_LENGTH`` at ``DS``): the road's samples are
sorted into square cells the size of the distance asked, so each point is
measured against the samples of the nine cells around it only, in batches
of bounded size (the memory a load takes stays small, and a signal is
handled between batches).
"""

from __future__ import annotations

import numpy as np

from bikesim.world.path import DS

BATCH = 1 << 20          # point-sample pairs measured at once (about 40 MB of temporaries)
_ROW = 1 << 32           # cell keys: row * _ROW + column (coordinates within 1e6 m)


def _cells(x, y, size):
    return np.floor(x / size).astype(np.int64), np.floor(y / size).astype(np.int64)


def near_road(road, px, py, reach) -> np.ndarray:
    """Whether each point (px, py), m, is within reach (m) of a road sample.

    Parameters
    ----------
    road : bikesim.world.path.Path
    px, py : numpy.ndarray
        The points, m, ground frame.
    reach : float
        The distance, m (> 0).

    Returns
    -------
    numpy.ndarray of bool, one per point.
    """
    px, py = np.asarray(px, dtype=float), np.asarray(py, dtype=float)
    near = np.zeros(len(px), dtype=bool)
    if len(px) == 0:
        return near
    rx, ry = _cells(road.x, road.y, reach)
    keys = rx * _ROW + ry
    order = np.argsort(keys, kind="stable")
    keys = keys[order]
    cx, cy = _cells(px, py, reach)
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            wanted = (cx + dx) * _ROW + (cy + dy)
            lo = np.searchsorted(keys, wanted, "left")
            hi = np.searchsorted(keys, wanted, "right")
            _measure(road, px, py, reach, order, lo, hi - lo, near)
    return near


def _measure(road, px, py, reach, order, lo, counts, near):
    """Mark the points with a sample of order[lo:lo + count] within reach,
    in batches of at most BATCH pairs."""
    todo = np.flatnonzero((counts > 0) & ~near)
    start = 0
    while start < len(todo):
        total = np.cumsum(counts[todo[start:]])
        stop = start + max(1, int(np.searchsorted(total, BATCH, "right")))
        which = todo[start:stop]
        n = counts[which]
        point = np.repeat(which, n)
        first = np.repeat(lo[which] - (np.cumsum(n) - n), n)
        sample = order[first + np.arange(len(point))]
        d2 = (road.x[sample] - px[point]) ** 2 + (road.y[sample] - py[point]) ** 2
        near[point[d2 < reach * reach]] = True
        start = stop


def count_along(length, gap, first) -> int:
    """How many places ``along`` gives every gap m from ``first`` on a road
    of length m: known before any is made (0 when gap is 0)."""
    if gap <= 0 or first >= length:
        return 0
    n = (length - first) / gap          # inf for a gap of 1e-308: more than any limit
    return int(np.ceil(n)) if n < 1e15 else 10 ** 15


def along(road, width, gap, sides, beyond, clearance, with_s=False) -> list:
    """Places every gap m along the road, beyond its edge on each side,
    left out where they would stand on or near the road (inside turns).

    Parameters
    ----------
    road : bikesim.world.path.Path
    width : float
        The road's width, m.
    gap : float
        m between places along the road (0: none).
    sides : tuple of int
        -1 (left), 1 (right).
    beyond : float
        m beyond the road's edge.
    clearance : float
        The least distance from the edge that a place keeps to any part of
        the road, m (at most ``beyond``).
    with_s : bool
        Places from 0 with the metres along the road as a third value;
        otherwise from gap / 2, as (x, y).

    Returns
    -------
    list of tuple
        (x, y) or (x, y, s), m.
    """
    first = 0.0 if with_s else gap / 2
    if count_along(road.length, gap, first) == 0:
        return []
    s = np.arange(first, road.length, gap)
    i = np.clip((s / DS).astype(np.int64), 0, len(road.s) - 1)
    x, y, heading = road.x[i], road.y[i], road.heading[i]
    clear = width / 2 + min(beyond, clearance) - 1e-6
    out = []
    places = []
    for side in sides:
        d = side * (width / 2 + beyond)
        places.append((x - d * np.sin(heading), y + d * np.cos(heading)))
    # in riding order, each side in turn at each place (as the scene was drawn)
    px = np.stack([p[0] for p in places], axis=1).ravel()
    py = np.stack([p[1] for p in places], axis=1).ravel()
    keep = ~near_road(road, px, py, clear)
    ss = np.repeat(s, len(sides))
    for k in np.flatnonzero(keep):
        out.append((float(px[k]), float(py[k]), float(ss[k])) if with_s
                   else (float(px[k]), float(py[k])))
    return out


def first_on_road(road, half_width, rectangles) -> int | None:
    """The index of the first axis-aligned rectangle (x, y centre; width
    along x, depth along y; m) that covers any part of the road (half_width
    m either side of its samples), or None.

    The road's samples are sorted by x once: each rectangle is measured
    against the samples in its band of x only."""
    order = np.argsort(road.x, kind="stable")
    xs = road.x[order]
    for k, (x, y, width, depth) in enumerate(rectangles):
        ax, ay = width / 2 + half_width, depth / 2 + half_width
        lo, hi = np.searchsorted(xs, [x - ax, x + ax])
        band = order[lo:hi]
        band = band[np.abs(road.y[band] - y) < ay]
        # beyond a corner a sample is far only if it is in both axes
        dx = np.maximum(np.abs(road.x[band] - x) - width / 2, 0.0)
        dy = np.maximum(np.abs(road.y[band] - y) - depth / 2, 0.0)
        if np.any(dx * dx + dy * dy < half_width * half_width):
            return k
    return None
