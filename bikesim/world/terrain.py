"""A course's terrain: the surface (bikesim.physics.surface_splines) that
its ``[road.elevation]`` and ``[[road.bumps]]`` describe.

::

    [road.elevation]
    points = [[0, 0], [50, 0], [350, 18], [400, 18]]   # [m along the road, m up]
    spacing = 2.0         # m: the smoothing length (the profile's spline knots)
    cross_fall = 0.0      # m per m to the road's right (0.02: falls 2 % to the left)
    grid = "hills.csv"    # or: a height grid file beside the course (heightgrid.py)
    [[road.bumps]]        # speed bumps across the road
    at = 40.0             # m along the road (the bump's middle)
    length = 2.0          # m along the road
    height = 0.07         # m (negative: a dip)

Between the points the road climbs in straight lines, each change of
grade rounded over about three ``spacing`` either side (a quintic
B-spline: smooth to the third derivative); before the first point and
past the last it is level. A course with none of these is flat: its
surface is ``FLAT_SURFACE`` and everything is as it was.

What the surface is:

* a road whose path is a straight line: PROFILE, exactly the profile
  along it, the cross-fall across it and the bumps in it;
* any other road: a GRID that follows the profile along the road (every
  node within the road's band, ``BAND`` m past its edges, has the height
  of the profile at its nearest road point, cross-fall and bumps
  included; nodes further out are filled smoothly, the heat equation
  relaxed from the band outwards), ``GRID_SPACING`` m apart (coarser on
  large courses: at most ``MAX_GRID_NODES``). Its height on the road's
  centre line departs from the profile by ``Terrain.departure`` (m), a few
  millimetres on the shipped loop; bumps on a curved road are as wide as
  the grid's smoothing lets them be, so give them at least 4 spacings of
  length;
* a course with a ``grid`` file: that grid (no points, cross-fall or
  bumps beside it).

A closed road's profile goes round: from its last point it climbs or
falls in a straight line to the first point's height at the road's start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bikesim import schema
from bikesim.world import heightgrid

FLAT_SURFACE = np.zeros(1)        # kind FLAT (0): no data
GRID_SPACING = 1.0                # m between a curved road's grid nodes
MAX_GRID_NODES = 250_000          # a curved road's grid (2 MB; the scene draws each)
MARGIN = 40.0                     # m of terrain around the road's extent
BAND = 2.0                        # m past the road's edges where the grid is the profile
RELAX_SWEEPS = 400                # heat-equation sweeps that fill the grid off the band
MAX_PROFILE_POINTS = 10_000
CLOSING = 0.5                     # m: a closed road's point this near its end is at its start
STRAIGHT = 1e-6                   # 1/m: a road this little curved is a straight line

_POINTS_EXPECTED = ("a list of [distance, height] pairs (m along the road, m up), "
                    "at least two, distances increasing from 0")


def _splines():
    """bikesim.physics.surface_splines, imported when a course has terrain
    (it brings numba, and numba's look at scipy, into the course's load)."""
    from bikesim.physics import surface_splines
    return surface_splines


def _points_problem(v) -> str | None:
    if not isinstance(v, list) or not 2 <= len(v) <= MAX_PROFILE_POINTS:
        return f"{_POINTS_EXPECTED}, at most {MAX_PROFILE_POINTS}"
    last = -math.inf
    for i, p in enumerate(v):
        ok = (isinstance(p, list) and len(p) == 2
              and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in p)
              and all(math.isfinite(c) and abs(c) < 1e6 for c in p))
        if not ok:
            return f"{_POINTS_EXPECTED}: point {i + 1} is {schema.show(p)}"
        if p[0] < 0 or p[0] <= last:
            return f"{_POINTS_EXPECTED}: point {i + 1} is at {p[0]:g} m, after {last:g} m"
        last = p[0]
    return None


ELEVATION = schema.table("the road's heights (m up; none: a flat course)", {
    "points": schema.value("[m along the road, m up] pairs the road climbs through in "
                           "straight lines", _points_problem, _POINTS_EXPECTED),
    "spacing": schema.number("the smoothing length: each change of grade is rounded over "
                             "about three of these either side", "m", 0.25, 100.0, 2.0),
    "cross_fall": schema.number("height change per metre to the road's right", "m/m",
                                -0.25, 0.25, 0.0),
    "grid": schema.text("a height grid file (CSV: x0,y0,dx,dy and rows of heights) beside "
                        "the course file, instead of points", expected="a CSV file name "
                        "(in quotes)"),
})
BUMPS = schema.tables("speed bumps across the road", {
    "at": schema.number("where the bump's middle is", "m along the road", 0.0,
                        default=schema.REQUIRED),
    "length": schema.number("along the road", "m", 0.1, 50.0, 2.0),
    "height": schema.number("its height (negative: a dip)", "m", -0.5, 0.5, 0.07),
})


@dataclass(frozen=True)
class Terrain:
    """A course's surface and how it was made.

    Attributes
    ----------
    surface : numpy.ndarray
        The surface array (kind FLAT, PROFILE or GRID).
    departure : float
        The most the surface's height on the road's centre line departs
        from the profile (m): 0 for FLAT and PROFILE.
    file : pathlib.Path or None
        The height grid file it was read from.
    """
    surface: np.ndarray
    departure: float = 0.0
    file: object = None


def _refuse(error, file, text, path, message):
    schema.refuse(error, file, text, path, message)


def _profile_points(error, file, text, road, elevation):
    """(distances, heights) of the profile, checked against the road."""
    if "points" not in elevation:
        return np.array([0.0, road.length]), np.zeros(2)
    pts = np.array(elevation["points"], float)
    s, h = pts[:, 0], pts[:, 1]
    where = ("road", "elevation", "points")
    if s[-1] > road.length + 1e-6:
        _refuse(error, file, text, where, f"road.elevation.points: a point at {s[-1]:g} m: "
                f"expected within the road's {road.length:.4g} m")
    if road.closed and s[-1] > road.length - CLOSING and h[-1] != h[0]:
        _refuse(error, file, text, where,
                f"road.elevation.points: the road is closed ({road.length:.4g} m round): a "
                f"point at {s[-1]:g} m, at its end, is at its start: expected the first "
                f"point's height {h[0]:g} m there, not {h[-1]:g} m")
    return s, h


def _bumps(error, file, text, road, tables):
    ss = _splines()
    out = []
    for i, b in enumerate(tables):
        if b["at"] > road.length:
            _refuse(error, file, text, ("road", "bumps", i, "at"),
                    f"road.bumps[{i + 1}].at = {b['at']:g} m: expected within the road's "
                    f"{road.length:.4g} m")
        out.append(ss.speed_bump(b["at"], b["length"], b["height"]))
    return out


def line_profile(s, h, spacing, cross_fall=0.0, bumps=(), period=None, origin=(0.0, 0.0),
                 heading=0.0) -> np.ndarray:
    """The PROFILE along a line; with ``period`` (m) the profile goes round
    (its knots fit the period a whole number of times)."""
    ss = _splines()
    if period is None:
        return ss.profile_from_points(s, h, spacing, origin, heading, cross_fall, bumps)
    spacing = period / max(1, round(period / spacing))
    n = int(round(period / spacing)) + 7
    knots = -3 * spacing + spacing * np.arange(n)
    keep = s < period - 1e-9
    heights = np.interp(knots, s[keep], h[keep], period=period)
    return ss.profile(origin, heading, knots[0], spacing, heights, cross_fall, bumps)


def heights_along(profile, s, period=None) -> np.ndarray:
    """The profile's heights at distances s (m), wrapped by period."""
    ss = _splines()
    s = np.asarray(s, float).ravel()
    s = s % period if period else s
    return ss.jets(profile, s, np.zeros_like(s))[:, 0]


def _nearest(px, py, qx, qy, coarse=20, budget=2e7):
    """(distance, index) of the nearest of the road's points q (in order
    along it) to each point p: first among every ``coarse``-th point, then
    among the points within two coarse steps of that one (the road cannot
    come back nearer within so short a stretch of itself)."""
    dist = np.empty(len(px))
    idx = np.empty(len(px), int)
    anchors = np.arange(0, len(qx), coarse)
    window = np.arange(-2 * coarse, 2 * coarse + 1)
    chunk = max(1, int(budget // max(len(anchors), len(window))))
    for a in range(0, len(px), chunk):
        x, y = px[a:a + chunk, None], py[a:a + chunk, None]
        near = anchors[np.argmin((x - qx[anchors]) ** 2 + (y - qy[anchors]) ** 2, axis=1)]
        cand = np.clip(near[:, None] + window, 0, len(qx) - 1)
        d2 = (x - qx[cand]) ** 2 + (y - qy[cand]) ** 2
        k = np.argmin(d2, axis=1)
        idx[a:a + chunk] = cand[np.arange(len(cand)), k]
        dist[a:a + chunk] = np.sqrt(d2[np.arange(len(cand)), k])
    return dist, idx


def course_terrain(error, file, text, road, width, data) -> Terrain:
    """The terrain of a course's road table (checked ``road`` of the
    course's schema): FLAT, PROFILE or GRID (see the module's docstring).

    Parameters
    ----------
    error : type
        The course's error class (messages name file, key and line).
    file, text
        The course file and its text.
    road : bikesim.world.path.Path
    width : float
        The road's width, m.
    data : dict
        The checked ``road`` table (``elevation``, ``bumps``).
    """
    elevation, bump_tables = data["elevation"], data["bumps"]
    if "grid" in elevation:
        if "points" in elevation or bump_tables or elevation["cross_fall"]:
            _refuse(error, file, text, ("road", "elevation", "grid"),
                    "road.elevation.grid: a height grid is the whole terrain: expected no "
                    "points, cross_fall or bumps beside it")
        grid_file = file.parent / elevation["grid"]
        try:
            return Terrain(heightgrid.load(grid_file), file=grid_file)
        except heightgrid.GridError as e:
            _refuse(error, file, text, ("road", "elevation", "grid"), f"road.elevation.grid: {e}")
    if "points" not in elevation and not bump_tables and not elevation["cross_fall"]:
        return Terrain(FLAT_SURFACE.copy())
    s, h = _profile_points(error, file, text, road, elevation)
    bumps = _bumps(error, file, text, road, bump_tables)
    if not road.closed and np.abs(road.curvature).max() < STRAIGHT:
        x0, y0, heading = road.start
        return Terrain(line_profile(s, h, elevation["spacing"], elevation["cross_fall"],
                                    bumps, origin=(x0, y0), heading=heading))
    return road_grid(road, width, s, h, elevation["spacing"], elevation["cross_fall"], bumps)


def road_grid(road, width, s, h, spacing, cross_fall=0.0, bumps=()) -> Terrain:
    """The GRID that follows a (curved) road's profile (see the module's
    docstring), and how far its centre-line height departs from it."""
    ss = _splines()
    period = road.length if road.closed else None
    profile = line_profile(s, h, spacing, 0.0, bumps, period)
    lo = np.array([road.x.min(), road.y.min()]) - MARGIN
    hi = np.array([road.x.max(), road.y.max()]) + MARGIN
    d = max(GRID_SPACING, math.sqrt(np.prod(hi - lo) / MAX_GRID_NODES))
    nx, ny = (np.ceil((hi - lo) / d).astype(int) + 1)
    gx, gy = np.meshgrid(lo[0] + d * np.arange(nx), lo[1] + d * np.arange(ny), indexing="ij")
    # road points every 0.25 m (sparser on a long road with a large grid: the
    # step along the tangent below puts each node at its own s all the same)
    step = max(1, int(round(max(0.25, road.length * nx * ny / 2e8) / (road.s[1] - road.s[0]))))
    rs, rx, ry, rh = road.s[::step], road.x[::step], road.y[::step], road.heading[::step]
    dist, idx = _nearest(gx.ravel(), gy.ravel(), rx, ry)
    idx = idx.reshape(nx, ny)
    ex, ey = gx - rx[idx], gy - ry[idx]
    along = ex * np.cos(rh[idx]) + ey * np.sin(rh[idx])
    side = -ex * np.sin(rh[idx]) + ey * np.cos(rh[idx])
    band = dist.reshape(nx, ny) <= width / 2 + BAND
    at = rs[idx] + along
    heights = heights_along(profile, at.ravel(), period).reshape(nx, ny)
    heights += cross_fall * np.clip(side, -(width / 2 + BAND), width / 2 + BAND)
    heights = _relax(heights, band)
    surface = ss.grid((lo[0], lo[1]), d, heights)
    departure = _departure(surface, profile, road, period)
    return Terrain(surface, departure)


def _relax(heights, fixed, sweeps=RELAX_SWEEPS) -> np.ndarray:
    """Heights off the fixed nodes relaxed toward the mean of their four
    neighbours (Jacobi sweeps of Laplace's equation, the grid's edges
    mirrored): a smooth fill away from the road, no cliff where two parts
    of the road's profile meet."""
    p = np.pad(heights, 1, mode="edge")
    inner, free = p[1:-1, 1:-1], ~fixed
    mean = np.empty_like(inner)
    for _ in range(sweeps):
        np.add(p[:-2, 1:-1], p[2:, 1:-1], out=mean)
        mean += p[1:-1, :-2]
        mean += p[1:-1, 2:]
        mean *= 0.25
        np.copyto(inner, mean, where=free)
        p[0], p[-1] = p[1], p[-2]
        p[:, 0], p[:, -1] = p[:, 1], p[:, -2]
    return inner.copy()


def _departure(surface, profile, road, period) -> float:
    """The most |grid height - profile height| on the road's centre line (m)."""
    ss = _splines()
    want = heights_along(profile, road.s, period)
    return float(np.abs(ss.jets(surface, road.x, road.y)[:, 0] - want).max())
