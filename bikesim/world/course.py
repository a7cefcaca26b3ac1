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
``speed``. Every mistake names the file and the key. A gate or the finish
stands at least ``MIN_AT`` along the road, no gate past the finish, no
building on the road; the road is at least ``MIN_ROAD`` long (and a path
as ``bikesim.world.path`` allows); the counts of gates, cones, trees, posts
and buildings are bounded (``MAX_GATES`` ...: the scene's vertex buffer and
the score's time), each refused with its limit before any is made.
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass, field

from bikesim import files, schema
from bikesim.errors import InputError
from bikesim.resources import config_file
from bikesim.world import path as world_path
from bikesim.world import scenery, terrain

COURSE_DIR = config_file("courses")
GOALS = ("fastest", "slowest", "farthest")
CONE_RADIUS = 0.14            # m at the base (render/meshes.cone)
TREE_CLEARANCE = 2.5          # m from the road's edge to any tree or post
MIN_AT = 0.1                  # m along the road: a gate or finish the ride starts past
                              # (at 0, on its start) would never be crossed
FINISH_BEFORE_END = 1.0       # m: an open road's finish line, unless finish.at
MIN_ROAD = 2.0                # m: room for the start, a gate and that finish
MAX_NAME = 80                 # characters of a name (the HUD, best.json)
MAX_DESCRIPTION = 500         # characters of the line said when it loads

# Counts that follow from the file, refused before any is made. Each cone is
# a mesh of 48 vertices (1.7 kB) in the scene's static vertex buffer and is
# measured against both wheels at every 5 ms of scored ride; a tree is 246
# vertices (8.9 kB), a post up to 72, a building 72, each building measured
# against the road as the course loads. At these limits, with a road of
# bikesim.world.path.MAX_LENGTH (about 1.3 kB a metre), the buffer stays
# under about 70 MB and a course loads in a few seconds.
MAX_GATES = 1000
MAX_CONES = 2000              # single cones and the gates' two each
MAX_TREES = 3000
MAX_POSTS = 5000
MAX_BUILDINGS = 500
LIMIT_REASON = ("the scene draws each as a mesh of its own and the score measures "
                "every cone at every step")


class CourseError(InputError):
    """A course that cannot be used: the message names the file and key."""


@dataclass(frozen=True)
class Gate:
    """A pair of cones to ride between.

    Attributes
    ----------
    number : int
        1, 2, ... in riding order.
    s : float
        Where it stands along the road, m.
    centre, left, right : tuple of float
        (x, y) of its centre and its cones, m, ground frame (x forward, y right).
    width : float
        Between the cones' centres, m.
    """
    number: int               # 1, 2, ... in riding order
    s: float                  # m along the road
    centre: tuple             # (x, y), m
    left: tuple               # the left cone (x, y)
    right: tuple              # the right cone (x, y)
    width: float              # m between the cones


@dataclass(frozen=True)
class Building:
    """A house beside the road: centre (x, y), width along x, depth along y
    and height, all m."""
    x: float
    y: float
    width: float
    depth: float
    height: float


@dataclass(frozen=True)
class Course:
    """A course as ``load`` reads it (``SCHEMA``).

    Attributes
    ----------
    name, description : str
    file : pathlib.Path
    speed : float
        The start speed, m/s.
    goal : str
        "fastest", "slowest" or "farthest".
    road : bikesim.world.path.Path
    width : float
        The road's width, m.
    finish : float
        The finish line, m along the road.
    gates : tuple of Gate
    cones : tuple of (x, y)
        Single cones, m.
    trees : tuple of (x, y)
        m.
    posts : tuple of (x, y, s)
        Distance posts, m, and m along the road.
    buildings : tuple of Building
    terrain : bikesim.world.terrain.Terrain
        The ground's surface (``terrain.surface``: the surface array of
        bikesim.physics.surface_splines; FLAT for a level course).
    """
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
    terrain: terrain.Terrain = field(
        default_factory=lambda: terrain.Terrain(terrain.FLAT_SURFACE.copy()), compare=False)

    @property
    def surface(self):
        """The ground's surface array (kind FLAT = 0 on a level course)."""
        return self.terrain.surface

    @property
    def start(self):
        """(x, y, heading) where the ride starts."""
        return self.road.start

    def inputs(self) -> list:
        """The files the course was read from (pathlib.Path): the course
        file, its road's path file and its height grid, which a run must
        not overwrite."""
        out = [self.file] if self.file is not None else []
        if self.terrain.file is not None:
            out.append(self.terrain.file)
        road = pathlib.Path(self.road.name)
        try:
            if road.is_file():
                out.append(road)
        except (OSError, ValueError):       # a road made in memory ("random path")
            pass
        return out

    def all_cones(self):
        """Every cone on the course (gates' and single), (x, y)."""
        out = [c for g in self.gates for c in (g.left, g.right)]
        return out + list(self.cones)


def resolve(name_or_path) -> pathlib.Path:
    """A course file by name (config/courses/NAME.toml) or file name."""
    return world_path.resolve_file(name_or_path, COURSE_DIR, ".toml", "course",
                                   "a .toml course file", CourseError)


def names() -> list[str]:
    return sorted(q.stem for q in COURSE_DIR.glob("*.toml"))


_ALONG = "m along the road"


def _length_problem(v: str, most: int, least: int = 0) -> str | None:
    if least <= len(v.strip()) and len(v) <= most:
        return None
    return f"text of {least} to {most} characters" if least else \
        f"text of at most {most} characters"

_COORDINATE = dict(unit="m", low=-1e5, high=1e5, default=schema.REQUIRED)

SCHEMA = {
    "name": schema.text("the course's name", default_doc="the file's stem",
                        check=lambda v: _length_problem(v, MAX_NAME, 1)),
    "description": schema.text("one line, said when it loads", default="",
                               check=lambda v: _length_problem(v, MAX_DESCRIPTION)),
    "speed": schema.number("the speed the course is meant for (the start speed)", "m/s",
                           0.0, 20.0, 5.0),
    "goal": schema.choice("fastest; slowest (a slow race); farthest (stay on as far as "
                          "you can)", GOALS, "fastest"),
    "road": schema.table("the road", {
        "path": schema.text("a path name (config/paths) or a CSV file beside the course "
                            "file", schema.REQUIRED, expected="a path name or a CSV file "
                            "(in quotes)", check=lambda v: _length_problem(v, 4096, 1)),
        "width": schema.number("the road's width", "m", 0.05, 50.0, 3.0),
        "elevation": terrain.ELEVATION,
        "bumps": terrain.BUMPS},
        default=schema.REQUIRED),
    "finish": schema.table("the finish line", {
        "at": schema.number("where the finish line is", _ALONG, MIN_AT,
                            default_doc="1 m before the road's end; a closed road: one lap")}),
    "gates": schema.tables("pairs of cones to ride between, in riding order", {
        "at": schema.number("where the gate is", _ALONG, MIN_AT, default=schema.REQUIRED),
        "width": schema.number("between the cones", "m", 0.3, 20.0, 1.5),
        "offset": schema.number("right of the road's centre", "m", -50.0, 50.0, 0.0)}),
    "cones": schema.tables("single cones", {
        "x": schema.number("forward", **_COORDINATE),
        "y": schema.number("right", **_COORDINATE)}),
    "scenery": schema.table("trees and posts along the road", {
        "trees": schema.number("between trees on both sides (0: none)", "m", 0.0, 1e3, 0.0),
        "posts": schema.number("between distance posts on the right (0: none)", "m",
                               0.0, 1e3, 0.0)}),
    "buildings": schema.tables("houses to judge the speed by", {
        "x": schema.number("centre, forward", **_COORDINATE),
        "y": schema.number("centre, right", **_COORDINATE),
        "width": schema.number("along x", "m", 0.5, 200.0, 6.0),
        "depth": schema.number("along y", "m", 0.5, 200.0, 6.0),
        "height": schema.number("height", "m", 0.5, 200.0, 5.0)}),
}


def _refuse(file, text, path, message):
    schema.refuse(CourseError, file, text, path, message)


def _check_counts(file, text, raw) -> None:
    """Refuse more gates, cones or buildings than the limits, from the
    parsed file, before each is checked and made."""
    def count(key):
        v = raw.get(key) if isinstance(raw, dict) else None
        return len(v) if isinstance(v, list) else 0
    gates, cones, buildings = count("gates"), count("cones"), count("buildings")
    for key, n, most, what in (
            ("gates", gates, MAX_GATES, "gates"),
            ("cones", cones + 2 * gates, MAX_CONES, "cones (each gate's two included)"),
            ("buildings", buildings, MAX_BUILDINGS, "buildings")):
        if n > most:
            _refuse(file, text, (key,), f"{key}: {n} {what}: at most {most} ({LIMIT_REASON})")


def _road_file(file, ref) -> pathlib.Path | str:
    """A shipped path's name as it is, else the file relative to the course."""
    local = file.parent / ref
    try:
        beside = local.exists()
    except OSError:                 # a name too long: the path reader says so
        beside = False
    plain = not (pathlib.PurePath(ref).suffix or "/" in ref or "\\" in ref)
    return ref if plain and not beside else local


def _road(file, text, ref) -> world_path.Path:
    try:
        with files.reading_as(f"the road of course {file}"):   # for an output's clash
            road = world_path.load(_road_file(file, ref))
    except world_path.PathError as e:
        _refuse(file, text, ("road", "path"), f"road.path: {e}")
    if road.length < MIN_ROAD:
        _refuse(file, text, ("road", "path"),
                f"road.path = {schema.show(ref)}: the road is {road.length:.3g} m long: a "
                f"course's road must be at least {MIN_ROAD:g} m (its finish line is "
                f"{FINISH_BEFORE_END:g} m before the end unless finish.at says where)")
    return road


def _finish(file, text, road, given) -> tuple:
    """(the finish line in m along the road, how messages name it)."""
    # an open road's finish line is a metre before its end, which a rider
    # following the road reaches (a closed road's is one lap round)
    high = road.length if road.closed else road.length - 0.5
    if given is None:
        at = road.length if road.closed else road.length - FINISH_BEFORE_END
        said = (f"the finish line (finish.at by default: "
                f"{'one lap' if road.closed else '1 m before the road ends'}, {at:.4g} m)")
        return at, said
    key = schema.number("", _ALONG, MIN_AT, high)
    at = schema.check_number(CourseError, file, text, ("finish", "at"), given, key)
    return at, f"finish.at = {at:g} m"


def _gates(file, text, road, tables, finish, finish_said) -> list:
    at = schema.number("", _ALONG, MIN_AT, road.length)
    gates = []
    for i, g in enumerate(tables):
        s = schema.check_number(CourseError, file, text, ("gates", i, "at"), g["at"], at)
        if s > finish:
            _refuse(file, text, ("gates", i, "at"),
                    f"gates[{i + 1}].at = {s:g} m is past {finish_said}: a gate beyond "
                    "the finish is never ridden through; move the gate or the finish")
        w, off = g["width"], g["offset"]
        x, y, heading, _ = road.point_at(s)
        rx, ry = -math.sin(heading), math.cos(heading)          # to the right
        cx, cy = x + off * rx, y + off * ry
        gates.append(Gate(i + 1, s, (cx, cy), (cx - w / 2 * rx, cy - w / 2 * ry),
                          (cx + w / 2 * rx, cy + w / 2 * ry), w))
    if [g.s for g in gates] != sorted(g.s for g in gates):
        _refuse(file, text, ("gates",), "gates: expected in riding order (increasing at)")
    return gates


def _scenery(file, text, road, width, spacing) -> tuple:
    """(trees, posts), their numbers checked before any is placed."""
    for key, most, sides, first, size in (("trees", MAX_TREES, 2, spacing["trees"] / 2,
                                           "about 9 kB"),
                                          ("posts", MAX_POSTS, 1, 0.0, "about 2 kB")):
        gap = spacing[key]
        n = scenery.count_along(road.length, gap, first) * sides
        if n > most:
            _refuse(file, text, ("scenery", key),
                    f"scenery.{key} = {gap:g} m: {n:.4g} {key} along the {road.length:.4g} m "
                    f"road: at most {most} (each is {size} of the scene's vertex buffer, "
                    f"made as the course loads): expected at least "
                    f"{sides * road.length / most:.3g} m (or 0: none)")
    trees = scenery.along(road, width, spacing["trees"], (-1, 1), 4.0, TREE_CLEARANCE)
    posts = scenery.along(road, width, spacing["posts"], (1,), 0.6, TREE_CLEARANCE,
                          with_s=True)
    return trees, posts


def _buildings(file, text, road, width, tables) -> list:
    on_road = scenery.first_on_road(road, width / 2, [
        (b["x"], b["y"], b["width"], b["depth"]) for b in tables])
    if on_road is not None:
        b = tables[on_road]
        _refuse(file, text, ("buildings", on_road),
                f"buildings[{on_road + 1}] at ({b['x']:g}, {b['y']:g}), {b['width']:g} m by "
                f"{b['depth']:g} m, stands on the road: expected it beside the road "
                f"(the road is {width:g} m wide)")
    return [Building(**b) for b in tables]


def reference(course: Course) -> str | None:
    """How a log names the course (``load`` reads it back): a shipped
    course's name, any other course file's absolute path; None for a
    course made in memory (no file)."""
    if course.file is None:
        return None
    file = pathlib.Path(course.file).resolve()
    shipped = (pathlib.Path(COURSE_DIR).resolve() / f"{file.stem}.toml")
    return file.stem if file == shipped else str(file)


def load(name_or_path) -> Course:
    """Read a course file (``SCHEMA``; see the module's docstring).

    Parameters
    ----------
    name_or_path : str or path
        A shipped course's name (``config/courses/NAME.toml``) or a file.

    Returns
    -------
    Course

    Raises
    ------
    CourseError
        Naming the file, the key and its line.
    """
    file = resolve(name_or_path)
    raw, text = schema.parse(file, "course file", CourseError)
    _check_counts(file, text, raw)
    data = schema.check(raw, SCHEMA, str(file), CourseError, text)
    road = _road(file, text, data["road"]["path"])
    width = data["road"]["width"]
    finish, finish_said = _finish(file, text, road, data["finish"].get("at"))
    gates = _gates(file, text, road, data["gates"], finish, finish_said)
    cones = [(c["x"], c["y"]) for c in data["cones"]]
    buildings = _buildings(file, text, road, width, data["buildings"])
    trees, posts = _scenery(file, text, road, width, data["scenery"])
    ground = terrain.course_terrain(CourseError, file, text, road, width, data["road"])
    return Course(data.get("name", file.stem), file, data["description"], data["speed"],
                  data["goal"], road, width, finish, tuple(gates), tuple(cones),
                  tuple(trees), tuple(posts), tuple(buildings), terrain=ground)
