"""Paths to ride along: points in riding order, made smooth.

A path file is CSV with the header ``x,y`` (metres, the ground frame: x
forward, y right), one point per line in riding order, ``#`` comments;
errors name the file, line and column as a trace's do. The points are
joined by a cubic spline in their chord length and resampled densely
(``DS``), giving at each arc length s the position, the heading
(``heading``: rad, as the bicycle's yaw, positive turning right) and the
curvature (1/m, positive for a right turn). A path whose last point is its
first is closed: it goes round (a circle, a figure eight).

Signed distances from a path are positive to its right; progress is the
arc length of the nearest point.
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass

import numpy as np

from bikesim.errors import InputError
from bikesim.files import number, text_lines
from bikesim.resources import config_file, named
from bikesim.world.spline import CubicSpline

DS = 0.05            # m between resampled points
MAX_COORDINATE = 1e6
PATH_DIR = config_file("paths")


class PathError(InputError):
    """A path that cannot be used: the message names the file, line and
    column, or what is wrong with the points."""


@dataclass(frozen=True)
class Path:
    """A smooth path resampled every DS metres (arrays of equal length)."""
    s: np.ndarray          # arc length, m
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray    # rad, unwrapped
    curvature: np.ndarray  # 1/m
    closed: bool
    name: str = "path"

    @property
    def length(self) -> float:
        return float(self.s[-1])

    @property
    def start(self):
        """(x, y, heading) of the first point."""
        return float(self.x[0]), float(self.y[0]), float(self.heading[0])

    @classmethod
    def from_points(cls, points, name="path") -> "Path":
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise PathError(f"{name}: a path needs at least two points (x, y)")
        keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 1e-9])
        pts = pts[keep]
        if len(pts) < 2:
            raise PathError(f"{name}: a path needs at least two distinct points")
        chord = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        closed = len(pts) > 3 and np.hypot(*(pts[-1] - pts[0])) < 1e-6
        if closed:
            pts[-1] = pts[0]
        bc = "periodic" if closed else "natural"
        cx, cy = CubicSpline(chord, pts[:, 0], bc_type=bc), CubicSpline(chord, pts[:, 1], bc_type=bc)
        # arc length of the spline (its chord parameter is close to it, not equal)
        u = np.linspace(0.0, chord[-1], max(200, int(chord[-1] / DS) * 4 + 1))
        speed = np.hypot(cx(u, 1), cy(u, 1))
        if np.any(speed < 1e-9):
            raise PathError(f"{name}: the path stops or turns back on itself")
        arc = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u))])
        s = np.arange(0.0, arc[-1], DS)
        if len(s) < 2:
            raise PathError(f"{name}: the path is shorter than {2 * DS:g} m")
        ui = np.interp(s, arc, u)
        dx, dy = cx(ui, 1), cy(ui, 1)
        ddx, ddy = cx(ui, 2), cy(ui, 2)
        heading = np.unwrap(np.arctan2(dy, dx))
        curvature = (dx * ddy - dy * ddx) / (dx * dx + dy * dy) ** 1.5
        return cls(s, cx(ui), cy(ui), heading, curvature, bool(closed), name)

    def point_at(self, s: float):
        """(x, y, heading, curvature) at arc length s (wrapped if closed)."""
        if self.closed:
            s = s % self.length
        i = min(max(int(s / DS), 0), len(self.s) - 1)
        return (float(self.x[i]), float(self.y[i]), float(self.heading[i]),
                float(self.curvature[i]))

    def nearest(self, px: float, py: float):
        """(progress s, signed distance, positive right of the path) of the
        nearest path point to (px, py), searched over the whole path."""
        i = int(np.argmin((self.x - px) ** 2 + (self.y - py) ** 2))
        th = self.heading[i]
        along = (px - self.x[i]) * math.cos(th) + (py - self.y[i]) * math.sin(th)
        side = -(px - self.x[i]) * math.sin(th) + (py - self.y[i]) * math.cos(th)
        return float(self.s[i] + along), float(side)


def resolve(name_or_path) -> pathlib.Path:
    """A path file by name (config/paths/NAME.csv) or file name."""
    path, shipped = named(name_or_path, PATH_DIR, ".csv")
    if path is None:
        raise PathError(f"unknown path {name_or_path!r}: expected one of "
                        f"{', '.join(shipped)} or a CSV file of x,y points")
    return path


def load(name_or_path) -> Path:
    """Read a path file (see the module's docstring)."""
    path = resolve(name_or_path)
    points, header = [], None
    for line_no, line in text_lines(path, "path file", PathError):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        cells = [c.strip() for c in text.split(",")]
        if header is None:
            if [c.lower() for c in cells] != ["x", "y"]:
                raise PathError(f"{path}:{line_no}: header {text!r}: expected x,y "
                                "(metres: x forward, y right)")
            header = line_no
            continue
        if len(cells) != 2:
            raise PathError(f"{path}:{line_no}: {len(cells)} fields, expected 2 (x,y)")
        xy = []
        for col, (name, cell) in enumerate(zip(("x", "y"), cells), start=1):
            v = number(cell)
            if v is None or abs(v) > MAX_COORDINATE:
                raise PathError(f"{path}:{line_no}: column {name!r}: {cell!r}: expected "
                                f"a finite number of metres (at most {MAX_COORDINATE:g})")
            xy.append(v)
        points.append(xy)
    if header is None:
        raise PathError(f"{path}: empty path: expected a header x,y and points")
    if len(points) < 2:
        raise PathError(f"{path}: {len(points)} point(s): a path needs at least two")
    try:
        return Path.from_points(points, str(path))
    except PathError as e:
        raise PathError(str(e)) from None
