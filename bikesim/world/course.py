"""Courses to ride: a road, gates, cones, scenery, a start and a finish.

A course file is TOML, ``config/courses/NAME.toml`` (or any file given by
path). Ground frame as paths (world/path.py): metres, x forward, y right.

    name = "lane_change"          # default: the file's stem
    description = "..."           # one line, said when it loads
    speed = 5.0                   # m/s: the speed the course is meant for
    goal = "fastest"              # "fastest", "slowest" (a slow race) or
                                  # "farthest" (stay on as far as you can)
    [road]
    path = "double_lane_change"   # a path name (config/paths) or a CSV file,
                                  # relative to the course file
    width = 3.0                   # m
    [finish]
    at = 75.0                     # m along the road (default: a metre
                                  # before its end; a closed road: one lap)
    [[gates]]                     # a pair of cones to ride between
    at = 20.0                     # m along the road
    width = 1.5                   # m between the cones (default 1.5)
    offset = 0.0                  # m right of the road's centre (default 0)
    [[cones]]                     # single cones
    x = 10.0
    y = 2.0
    [scenery]
    trees = 15.0                  # m between trees on both sides (0: none)
    posts = 10.0                  # m between distance posts on the right
    [[buildings]]
    x = 30.0                      # centre, m
    y = -15.0
    width = 8.0                   # along x, m
    depth = 6.0                   # along y, m
    height = 6.0                  # m

The course starts at the road's first point, heading along it, at
``speed``. Every mistake names the file and the key.
"""

from __future__ import annotations

import math
import pathlib
import tomllib
from dataclasses import dataclass, field

import numpy as np

from bikesim.errors import InputError
from bikesim.files import read_text, toml_number, toml_table
from bikesim.resources import config_file, named
from bikesim.world import path as world_path

COURSE_DIR = config_file("courses")
GOALS = ("fastest", "slowest", "farthest")
CONE_RADIUS = 0.14            # m at the base (render/meshes.cone)
TREE_CLEARANCE = 2.5          # m from the road's edge to any tree or post


class CourseError(InputError):
    """A course that cannot be used: the message names the file and key."""


@dataclass(frozen=True)
class Gate:
    number: int               # 1, 2, ... in riding order
    s: float                  # m along the road
    centre: tuple             # (x, y), m
    left: tuple               # the left cone (x, y)
    right: tuple              # the right cone (x, y)
    width: float              # m between the cones


@dataclass(frozen=True)
class Building:
    x: float
    y: float
    width: float
    depth: float
    height: float


@dataclass(frozen=True)
class Course:
    name: str
    file: pathlib.Path
    description: str
    speed: float
    goal: str
    road: world_path.Path
    width: float
    finish: float             # m along the road
    gates: tuple = ()
    cones: tuple = ()         # single cones (x, y), not the gates'
    trees: tuple = ()         # (x, y)
    posts: tuple = ()         # (x, y, metres along the road)
    buildings: tuple = ()
    extra: dict = field(default_factory=dict)

    @property
    def start(self):
        """(x, y, heading) where the ride starts."""
        return self.road.start

    def all_cones(self):
        """Every cone on the course (gates' and single), (x, y)."""
        out = [c for g in self.gates for c in (g.left, g.right)]
        return out + list(self.cones)


def resolve(name_or_path) -> pathlib.Path:
    """A course file by name (config/courses/NAME.toml) or file name."""
    path, shipped = named(name_or_path, COURSE_DIR, ".toml")
    if path is None:
        raise CourseError(f"unknown course {name_or_path!r}: expected one of "
                          f"{', '.join(shipped)} or a .toml course file")
    return path


def names() -> list[str]:
    return sorted(q.stem for q in COURSE_DIR.glob("*.toml"))


def _number(file, key, value, low, high, unit):
    return float(toml_number(file, key, value, low, high, unit, CourseError))


def _table(file, key, value, allowed):
    return toml_table(file, key, value, allowed, CourseError)


def _tables(file, key, value, allowed):
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise CourseError(f"{file}: {key}: expected tables [[{key}]]")
    return [_table(file, f"{key}[{i + 1}]", v, allowed) for i, v in enumerate(value)]


TOP_KEYS = ("name", "description", "speed", "goal", "road", "finish", "gates", "cones",
            "scenery", "buildings")


def load(name_or_path) -> Course:
    """Read a course file (see the module's docstring)."""
    file = resolve(name_or_path)
    text = read_text(file, "course file", CourseError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise CourseError(f"{file}: not valid TOML: {e}") from None
    for k in data:
        if k not in TOP_KEYS:
            raise CourseError(f"{file}: unknown key {k!r}: expected {', '.join(TOP_KEYS)}")
    name = data.get("name", file.stem)
    description = data.get("description", "")
    if not isinstance(name, str) or not isinstance(description, str):
        raise CourseError(f"{file}: name and description are text (in quotes)")
    speed = _number(file, "speed", data.get("speed", 5.0), 0.0, 20.0, "m/s")
    goal = data.get("goal", "fastest")
    if goal not in GOALS:
        raise CourseError(f"{file}: goal = {goal!r}: expected one of {', '.join(GOALS)}")
    if "road" not in data:
        raise CourseError(f"{file}: missing table [road] (path and width)")
    road_t = _table(file, "road", data["road"], ("path", "width"))
    if not isinstance(road_t.get("path"), str):
        raise CourseError(f"{file}: road.path: expected a path name or a CSV file "
                          "(in quotes)")
    width = _number(file, "road.width", road_t.get("width", 3.0), 0.05, 50.0, "m")
    ref = road_t["path"]
    local = file.parent / ref
    try:
        road = world_path.load(local if (local.suffix and local.exists()) else ref)
    except world_path.PathError as e:
        raise CourseError(f"{file}: road.path: {e}") from None
    finish_t = _table(file, "finish", data.get("finish", {}), ("at",))
    # an open road's finish line is a metre before its end, which a rider
    # following the road reaches (a closed road's is one lap round)
    last = road.length if road.closed else road.length - 0.5
    finish = _number(file, "finish.at", finish_t.get("at", road.length if road.closed
                                                     else road.length - 1.0),
                     0.1, last, "m along the road")
    gates = []
    for i, g in enumerate(_tables(file, "gates", data.get("gates", []),
                                  ("at", "width", "offset"))):
        key = f"gates[{i + 1}]"
        if "at" not in g:
            raise CourseError(f"{file}: {key}.at: missing: metres along the road")
        s = _number(file, f"{key}.at", g["at"], 0.0, road.length, "m along the road")
        w = _number(file, f"{key}.width", g.get("width", 1.5), 0.3, 20.0, "m")
        off = _number(file, f"{key}.offset", g.get("offset", 0.0), -50.0, 50.0, "m")
        x, y, heading, _ = road.point_at(s)
        rx, ry = -math.sin(heading), math.cos(heading)          # to the right
        cx, cy = x + off * rx, y + off * ry
        gates.append(Gate(i + 1, s, (cx, cy), (cx - w / 2 * rx, cy - w / 2 * ry),
                          (cx + w / 2 * rx, cy + w / 2 * ry), w))
    if [g.s for g in gates] != sorted(g.s for g in gates):
        raise CourseError(f"{file}: gates: expected in riding order (increasing at)")
    cones = []
    for i, c in enumerate(_tables(file, "cones", data.get("cones", []), ("x", "y"))):
        cones.append(tuple(_number(file, f"cones[{i + 1}].{k}", c.get(k), -1e5, 1e5, "m")
                           for k in ("x", "y")))
    scenery = _table(file, "scenery", data.get("scenery", {}), ("trees", "posts"))
    tree_gap = _number(file, "scenery.trees", scenery.get("trees", 0.0), 0.0, 1e3, "m")
    post_gap = _number(file, "scenery.posts", scenery.get("posts", 0.0), 0.0, 1e3, "m")
    buildings = []
    for i, b in enumerate(_tables(file, "buildings", data.get("buildings", []),
                                  ("x", "y", "width", "depth", "height"))):
        key = f"buildings[{i + 1}]"
        vals = {k: _number(file, f"{key}.{k}", b.get(k, d), lo, hi, "m") for k, d, lo, hi in (
            ("x", None, -1e5, 1e5), ("y", None, -1e5, 1e5), ("width", 6.0, 0.5, 200.0),
            ("depth", 6.0, 0.5, 200.0), ("height", 5.0, 0.5, 200.0))}
        buildings.append(Building(**vals))
    trees = _along(road, width, tree_gap, (-1, 1), 4.0)
    posts = _along(road, width, post_gap, (1,), 0.6, with_s=True)
    return Course(name, file, description, speed, goal, road, width, finish, tuple(gates),
                  tuple(cones), tuple(trees), tuple(posts), tuple(buildings))


def _along(road, width, gap, sides, beyond, with_s=False):
    """Points every gap metres along the road, beyond the edge on each side,
    left out where they would stand on or near the road (inside turns)."""
    if gap <= 0:
        return []
    out = []
    clear = width / 2 + min(beyond, TREE_CLEARANCE) - 1e-6
    for s in np.arange(gap / 2 if not with_s else 0.0, road.length, gap):
        x, y, heading, _ = road.point_at(s)
        for side in sides:
            d = side * (width / 2 + beyond)
            px, py = x - d * math.sin(heading), y + d * math.cos(heading)
            near = np.min((road.x - px) ** 2 + (road.y - py) ** 2) ** 0.5
            if near >= clear:
                out.append((px, py, float(s)) if with_s else (px, py))
    return out
