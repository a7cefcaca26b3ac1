"""Bad course and path files: every one refused through the real command
with exit 2, the file and the key or line named, no traceback; sizes that
follow from the file refused with their limit before anything is made;
loading interruptible; and, as properties, the course and path readers
give a clear error or a valid course or path, never another exception."""
import math
import os
import re
import signal
import threading
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bikesim.world import course as world_course
from bikesim.world import path as world_path

BIG = "1" + "0" * 399                       # an integer beyond any float
ROAD = '[road]\npath = "straight_30m"\n'


def refused(run_cli, *argv, naming=()):
    """The command's one-line refusal (exit 2, no traceback), naming each of naming."""
    code, out, err = run_cli(*argv)
    assert code == 2, (code, err[-3000:])
    assert "Traceback" not in err and "internal error" not in err, err[-3000:]
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for name in naming:
        assert str(name) in lines[0], (name, lines[0])
    return lines[0]


def run_course(run_cli, tmp_path, course, *naming):
    return refused(run_cli, "run", "--course", course, "--rider", "path", "--duration", "1",
                   "--out", tmp_path / "log.csv", "--no-progress", naming=(course, *naming))


def ride_course(run_cli, course, *naming):
    return refused(run_cli, "ride", "--headless", "--course", course, "--seconds", "1",
                   "--fast", naming=(course, *naming))


def run_path(run_cli, tmp_path, path, *naming):
    return refused(run_cli, "run", "--path", path, "--speed", "4", "--duration", "1",
                   "--out", tmp_path / "log.csv", "--no-progress", naming=(path, *naming))


def write(tmp_path, name, text):
    f = tmp_path / name
    f.write_text(text)
    return f


def points_text(points):
    return "x,y\n" + "".join(f"{float(x)!r},{float(y)!r}\n" for x, y in points)


# --- values that raised something else than a refusal
NUMBER_KEYS = [  # (the file with the key's value as {v}, the key's name)
    ("speed = {v}\n" + ROAD, "speed = "),
    ('[road]\npath = "straight_30m"\nwidth = {v}\n', "road.width"),
    (ROAD + "[finish]\nat = {v}\n", "finish.at"),
    (ROAD + "[[gates]]\nat = {v}\n", "gates[1].at"),
    (ROAD + "[[gates]]\nat = 5\nwidth = {v}\n", "gates[1].width"),
    (ROAD + "[[gates]]\nat = 5\noffset = {v}\n", "gates[1].offset"),
    (ROAD + "[[cones]]\nx = {v}\ny = 0\n", "cones[1].x"),
    (ROAD + "[scenery]\ntrees = {v}\n", "scenery.trees"),
    (ROAD + "[scenery]\nposts = {v}\n", "scenery.posts"),
    (ROAD + "[[buildings]]\nx = 5\ny = {v}\n", "buildings[1].y"),
    (ROAD + "[[buildings]]\nx = 5\ny = 50\nheight = {v}\n", "buildings[1].height"),
    (ROAD + "[road.elevation]\nspacing = {v}\n", "road.elevation.spacing"),
    (ROAD + "[road.elevation]\ncross_fall = {v}\n", "road.elevation.cross_fall"),
    (ROAD + "[[road.bumps]]\nat = {v}\n", "road.bumps[1].at"),
    (ROAD + "[[road.bumps]]\nat = 5\nlength = {v}\n", "road.bumps[1].length"),
    (ROAD + "[[road.bumps]]\nat = 5\nheight = {v}\n", "road.bumps[1].height"),
]


@pytest.mark.parametrize("text, key", NUMBER_KEYS)
@pytest.mark.parametrize("value", [BIG, "-" + BIG, "nan", "inf", '"5"', "true"])
def test_a_number_no_float_holds_is_refused_naming_its_key(run_cli, tmp_path, text, key,
                                                           value):
    f = write(tmp_path, "c.toml", text.format(v=value))
    run_course(run_cli, tmp_path, f, key)


@pytest.mark.parametrize("text, key", [
    ('[road]\npath = "a\\u0000b.csv"\n', "road.path"),
    ('[road]\npath = "road\\u0007.csv"\n', "road.path"),
    ('name = "x\\u0000"\n' + ROAD, "name = "),
    ('description = "tab\\tin it"\n' + ROAD, "description = "),
    ('name = ""\n' + ROAD, "name = "),
    ('name = "' + "n" * 200 + '"\n' + ROAD, "name = "),
    ('[road]\npath = ""\n', "road.path"),
    ('[road]\npath = "' + "r" * 300 + '.csv"\n', "road.path"),
    ('[road]\npath = "/dev/zero"\n', "road.path"),
    ('[road]\npath = "."\n', "road.path"),
    ('[road]\npath = "c.toml"\n', "road.path"),              # itself: not a path file
    (ROAD + "[scenery]\ntrees = 1e-9\n", "scenery.trees"),
    (ROAD + "[scenery]\nposts = 1e-9\n", "scenery.posts"),
    (ROAD + "gates = 5\n", "gates"),
    ("road = 5\n", "road"),
])
def test_a_value_that_raised_is_refused_naming_its_key(run_cli, tmp_path, text, key):
    f = write(tmp_path, "c.toml", text)
    run_course(run_cli, tmp_path, f, key)


@pytest.mark.parametrize("name", ["a\x00b", "a\x00b.toml", "x" * 5000, "", "/dev/null"])
def test_a_course_or_path_name_that_cannot_be_a_file_is_refused(name):
    with pytest.raises(world_course.CourseError):
        world_course.load(name)
    with pytest.raises(world_path.PathError):
        world_path.load(name)


# --- paths a bicycle cannot ride, and courses that would score nonsense
UNRIDEABLE = {  # name: (points, the line named)
    "u_turn": ([(0, 0), (10, 0), (0, 0.5), (-10, 0.5)], 3),
    "repeated_point": ([(0, 0), (10, 0), (10, 0), (20, 0)], 4),
    "nearly_repeated": ([(0, 0), (10, 0), (10.001, 0), (20, 0)], 4),
    "reversal": ([(0, 0), (10, 0), (5, 0), (20, 0)], 5),
    "back_the_way_it_came": ([(0, 0), (10, 0), (20, 0), (10, 0.01), (0, 0.02)], 4),
    "sharp_corner": ([(x, 0) for x in np.arange(0, 10.5, 0.5)]
                     + [(10, y) for y in np.arange(0.5, 10.5, 0.5)], 22),
    "loop_between_two_points": ([(0, 0), (10, 0), (10.5, 0.5), (0, 1), (-10, 1)], 4),
}


@pytest.mark.parametrize("kind", UNRIDEABLE)
def test_a_path_that_doubles_back_is_refused_naming_its_line(run_cli, tmp_path, kind):
    points, line = UNRIDEABLE[kind]
    f = write(tmp_path, f"{kind}.csv", points_text(points))
    message = run_path(run_cli, tmp_path, f)
    named = re.search(rf"{re.escape(str(f))}:(\d+):", message)
    assert named, message
    assert abs(int(named[1]) - line) <= 2, message          # at the turn, not elsewhere


def test_a_course_on_an_unrideable_road_names_the_road_and_its_line(run_cli, tmp_path):
    write(tmp_path, "u.csv", points_text(UNRIDEABLE["u_turn"][0]))
    f = write(tmp_path, "c.toml", '[road]\npath = "u.csv"\n')
    run_course(run_cli, tmp_path, f, "road.path", "u.csv:3")
    ride_course(run_cli, f, "road.path", "u.csv:3")


@pytest.mark.parametrize("text, naming", [
    (ROAD + "[finish]\nat = 10\n[[gates]]\nat = 20\n", ("gates[1].at = 20", "finish.at = 10")),
    (ROAD + "[[gates]]\nat = 5\n[[gates]]\nat = 29.5\n", ("gates[2].at", "finish.at")),
    (ROAD + "[[gates]]\nat = 0\n", ("gates[1].at", ">= 0.1")),
    (ROAD + "[[gates]]\nat = 0.05\n[[gates]]\nat = 5\n", ("gates[1].at",)),
    (ROAD + "[[buildings]]\nx = 15\ny = 0\n", ("buildings[1]", "on the road")),
    (ROAD + "[[buildings]]\nx = 15\ny = 4.4\nwidth = 4\ndepth = 6\n", ("buildings[1]",)),
])
def test_a_course_that_would_score_nonsense_is_refused(run_cli, tmp_path, text, naming):
    f = write(tmp_path, "c.toml", text)
    run_course(run_cli, tmp_path, f, *naming)


ELEVATION = ROAD + "[road.elevation]\n"


@pytest.mark.parametrize("text, naming", [
    (ELEVATION + "points = 5\n", ("road.elevation.points", "pairs")),
    (ELEVATION + "points = [[0, 0]]\n", ("road.elevation.points", "at least two")),
    (ELEVATION + "points = [[0, 0], [10, 1, 2]]\n", ("road.elevation.points", "point 2")),
    (ELEVATION + "points = [[0, 0], [10, \"1\"]]\n", ("road.elevation.points", "point 2")),
    (ELEVATION + "points = [[0, 0], [10, nan]]\n", ("road.elevation.points", "point 2")),
    (ELEVATION + "points = [[0, 0], [10, 1], [10, 2]]\n", ("road.elevation.points",
                                                         "point 3", "increasing")),
    (ELEVATION + "points = [[-1, 0], [10, 1]]\n", ("road.elevation.points", "point 1")),
    (ELEVATION + "points = [[0, 0], [40, 1]]\n", ("road.elevation.points", "40 m",
                                                 "within the road")),
    (ELEVATION + "points = [[0, 0], [10, true]]\n", ("road.elevation.points",)),
    (ELEVATION + "spacing = 0.1\n", ("road.elevation.spacing", "0.25")),
    (ELEVATION + "cross_fall = 0.5\n", ("road.elevation.cross_fall",)),
    (ELEVATION + "slope = 0.5\n", ("slope", "unknown key")),
    (ELEVATION + 'grid = "none.csv"\n', ("road.elevation.grid", "none.csv", "no such")),
    (ELEVATION + 'grid = "g.csv"\npoints = [[0, 0], [10, 1]]\n', ("road.elevation.grid",
                                                                 "no points")),
    (ROAD + "[[road.bumps]]\nat = 31\n", ("road.bumps[1].at = 31", "within the road")),
    (ROAD + "[[road.bumps]]\nlength = 1\n", ("road.bumps[1].at", "missing")),
    ('[road]\npath = "circle_10m"\n[road.elevation]\n'
     "points = [[0, 0], [30, 1], [62.83, 1]]\n", ("road.elevation.points", "closed")),
])
def test_a_bad_elevation_is_refused_naming_its_key(run_cli, tmp_path, text, naming):
    write(tmp_path, "g.csv", "x0,y0,dx,dy\n0,0,1,1\n0,0\n0,0\n")
    f = write(tmp_path, "c.toml", text)
    message = run_course(run_cli, tmp_path, f, *naming)
    assert re.search(r"\(line \d+\)", message), message          # the key's line


@pytest.mark.parametrize("grid, naming", [
    ("x,y\n", ("g.csv:1", "header", "x0,y0,dx,dy")),
    ("x0,y0,dx,dy\n0,0,1\n", ("g.csv:2", "3 fields", "expected 4")),
    ("x0,y0,dx,dy\n0,0,0,1\n0,0\n0,0\n", ("g.csv:2", "'dx'", "spacing")),
    ("x0,y0,dx,dy\n0,0,1,1\n0,0\n0,abc\n", ("g.csv:4", "column 2", "finite number")),
    ("x0,y0,dx,dy\n0,0,1,1\n0,0\n0,1e5\n", ("g.csv:4", "column 2", "height within")),
    ("x0,y0,dx,dy\n0,0,1,1\n0,0,0\n0,0\n", ("g.csv:4", "2 heights", "expected 3")),
    ("x0,y0,dx,dy\n0,0,1,1\n0,0\n", ("g.csv", "1 row(s)", "at least 2 rows")),
    ("# only a comment\n", ("g.csv", "no grid", "x0,y0,dx,dy")),
    ("x0,y0,dx,dy\n9.995e5,0,1000,1\n0,0\n0,0\n", ("g.csv:2", "reaches")),
])
def test_a_bad_height_grid_is_refused_naming_its_line(run_cli, tmp_path, grid, naming):
    write(tmp_path, "g.csv", grid)
    f = write(tmp_path, "c.toml", ROAD + '[road.elevation]\ngrid = "g.csv"\n')
    run_course(run_cli, tmp_path, f, "road.elevation.grid", *naming)


def test_a_height_grid_too_large_is_refused_with_its_limit_at_once(tmp_path, monkeypatch):
    from bikesim.world import heightgrid
    monkeypatch.setattr(heightgrid, "MAX_NODES", 6)
    f = write(tmp_path, "g.csv", "x0,y0,dx,dy\n0,0,1,1\n" + "0,0,0\n" * 3)
    with pytest.raises(heightgrid.GridError, match=r"g\.csv:5: more than 6 heights"):
        heightgrid.load(f)
    monkeypatch.setattr(heightgrid, "MAX_FILE", 10)
    with pytest.raises(heightgrid.GridError, match="too large for a height grid: at most"):
        heightgrid.load(f)


def test_a_gate_on_the_finish_line_and_a_house_beside_the_road_load(tmp_path):
    f = write(tmp_path, "c.toml", ROAD + "[finish]\nat = 20\n[[gates]]\nat = 20\n"
              "[[buildings]]\nx = 15\ny = 4.6\nwidth = 4\ndepth = 6\n")
    c = world_course.load(f)
    assert c.gates[0].s == c.finish == 20 and len(c.buildings) == 1


# --- messages that name what the user wrote, with ranges the right way round
def test_a_road_too_short_is_blamed_on_the_road_not_a_default(run_cli, tmp_path):
    write(tmp_path, "short.csv", "x,y\n0,0\n0.3,0\n")
    f = write(tmp_path, "c.toml", '[road]\npath = "short.csv"\n')
    message = run_course(run_cli, tmp_path, f, "road.path", "at least 2 m")
    assert "finish.at" not in message.split("(")[0] and "-0.75" not in message
    ride_course(run_cli, f, "road.path", "at least 2 m")


def test_a_finish_beyond_a_short_road_is_given_the_range_the_right_way_round(run_cli,
                                                                            tmp_path):
    write(tmp_path, "three.csv", "x,y\n0,0\n1.5,0\n3,0\n")
    f = write(tmp_path, "c.toml", '[road]\npath = "three.csv"\n[finish]\nat = 10\n')
    message = run_course(run_cli, tmp_path, f, "finish.at = 10")
    high = float(re.search(r"<= ([\d.]+) m", message)[1])
    assert world_course.MIN_AT < high < 3.0, message


@pytest.mark.parametrize("text", [ROAD + "[[gates]]\nat = 5\n[[gates]]\nat = 80\n",
                                  ROAD + "[finish]\nat = 50\n"])
def test_every_range_in_a_refusal_is_low_to_high(run_cli, tmp_path, text):
    message = run_course(run_cli, tmp_path, write(tmp_path, "c.toml", text))
    for low, high in re.findall(r"from (-?[\d.]+) to (-?[\d.]+)", message):
        assert float(low) < float(high), message


# --- sizes: refused with the limit and its reason, at once
def _quick(seconds=5.0):
    class Clock:
        def __enter__(self):
            self.t = time.monotonic()

        def __exit__(self, *exc):
            assert time.monotonic() - self.t < seconds, "took too long to refuse"
    return Clock()


def test_a_path_1000_km_long_is_refused_at_once_with_the_limit(run_cli, tmp_path):
    f = write(tmp_path, "long.csv", "x,y\n-500000,0\n500000,0\n")
    with _quick():
        run_path(run_cli, tmp_path, f, "20 km", "sampled every 5 cm")
    c = write(tmp_path, "c.toml", '[road]\npath = "long.csv"\n')
    with _quick():
        run_course(run_cli, tmp_path, c, "road.path", "20 km")
        ride_course(run_cli, c, "road.path", "20 km")


def test_too_many_points_or_too_large_a_file_is_refused_with_the_limit(run_cli, tmp_path):
    n = world_path.MAX_POINTS + 1
    f = write(tmp_path, "many.csv", "x,y\n" + "".join(f"{0.1 * k:.1f},0\n" for k in range(n)))
    with _quick():
        run_path(run_cli, tmp_path, f, f"{f}:{n + 1}:", str(world_path.MAX_POINTS))
    big = tmp_path / "big.csv"
    with open(big, "w") as out:
        out.write("x,y\n0,0\n1,0\n")
        out.write(("#" * 1023 + "\n") * (world_path.MAX_FILE // 1024 + 1))
    with _quick():
        run_path(run_cli, tmp_path, big, "MB", str(world_path.MAX_POINTS))


@pytest.mark.parametrize("text, naming", [
    (ROAD + "[scenery]\ntrees = 0.001\n", ("scenery.trees", "at most 3000", "vertex buffer")),
    (ROAD + "[scenery]\nposts = 0.001\n", ("scenery.posts", "at most 5000")),
    (ROAD + "[[gates]]\nat = 5\n" * 1001, ("gates", "1001 gates", "at most 1000")),
    (ROAD + "[[cones]]\nx = 5\ny = 1\n" * 2001, ("cones", "at most 2000")),
    (ROAD + "[[buildings]]\nx = 5\ny = 50\n" * 501, ("buildings", "at most 500")),
])
def test_counts_that_follow_from_a_course_are_refused_with_their_limit(run_cli, tmp_path,
                                                                       text, naming):
    f = write(tmp_path, "c.toml", text)
    with _quick():
        run_course(run_cli, tmp_path, f, *naming)


# --- loading stays interruptible
@pytest.fixture(scope="module")
def large_road(tmp_path_factory):
    """A path at the limit of points (15 km, gently curved): a few seconds to load."""
    folder = tmp_path_factory.mktemp("large")
    x = np.arange(world_path.MAX_POINTS) * 0.3
    y = 5.0 * np.sin(2 * math.pi * x / 200.0)
    f = folder / "large.csv"
    f.write_text("x,y\n" + "".join(f"{a:.3f},{b:.3f}\n" for a, b in zip(x, y)))
    (folder / "large.toml").write_text('[road]\npath = "large.csv"\n[scenery]\n'
                                       'trees = 15.0\nposts = 10.0\n')
    return folder


@pytest.mark.parametrize("command", ["run", "ride"])
def test_sigterm_while_a_large_road_loads_ends_the_command_promptly(
        run_cli, tmp_path, large_road, monkeypatch, command):
    """The CLI's own handler, a real SIGTERM a moment into the load: the
    command ends with the interrupted exit code within a second, the load
    left unfinished."""
    real_load, seen = world_path.load, {}

    def load(name):
        seen["started"] = time.monotonic()
        threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGTERM)).start()
        result = real_load(name)
        seen["finished"] = True
        return result
    monkeypatch.setattr(world_path, "load", load)
    if command == "run":
        argv = ("run", "--path", large_road / "large.csv", "--speed", "4", "--duration", "1",
                "--out", tmp_path / "log.csv", "--no-progress")
    else:
        argv = ("ride", "--headless", "--course", large_road / "large.toml", "--seconds", "1",
                "--fast")
    code, out, err = run_cli(*argv)
    ended = time.monotonic()
    assert "started" in seen and "finished" not in seen, "the load ended before the signal"
    assert code == 128 + signal.SIGTERM, err[-2000:]
    assert "interrupted (SIGTERM)" in err and "Traceback" not in err
    assert ended - seen["started"] < 0.3 + 1.0


# --- properties: a clear refusal or a valid course or path, never anything else
def _one_line_naming(e, *names):
    text = str(e)
    assert "\n" not in text, text
    assert any(str(n) in text for n in names), (names, text)


def _toml_number(v):
    return {math.inf: "inf", -math.inf: "-inf"}.get(v, "nan" if v != v else repr(v))


ODD = st.sampled_from([BIG, "-" + BIG, "nan", "inf", "1e-9", "0", "-1", "1e9", '"x"',
                       "true", "[]", '"\\u0000"', "{}"])


@st.composite
def course_texts(draw):
    """A course file: mostly plausible values, one of them (or none) odd."""
    odd, count = draw(st.integers(0, 30)), [0]

    def value(low, high):
        count[0] += 1
        return draw(ODD) if count[0] == odd else _toml_number(draw(st.floats(low, high)))

    def table(header, keys):
        given = draw(st.integers(0, 2 ** len(keys) - 1))
        return header + "\n" + "".join(f"{key} = {make()}\n" for k, (key, make)
                                       in enumerate(keys) if given >> k & 1)
    parts = [table("", [("speed", lambda: value(-5, 30)),
                        ("goal", lambda: draw(st.sampled_from(GOALS)))]),
             table("[road]", [("width", lambda: value(-1, 60))]) + f"path = {draw(ROADS)}\n"]
    if draw(st.booleans()):
        parts.append(f"[finish]\nat = {value(-5, 80)}\n")
    for _ in range(draw(st.integers(0, 3))):
        parts.append(table("[[gates]]", [("width", lambda: value(0, 25)),
                                         ("offset", lambda: value(-60, 60))])
                     + f"at = {value(-5, 80)}\n")
    for _ in range(draw(st.integers(0, 2))):
        parts.append(f"[[cones]]\nx = {value(-50, 50)}\ny = {value(-50, 50)}\n")
    parts.append(table("[scenery]", [("trees", lambda: value(-1, 40)),
                                     ("posts", lambda: value(-1, 40))]))
    for _ in range(draw(st.integers(0, 2))):
        parts.append(table("[[buildings]]", [("width", lambda: value(0, 30)),
                                             ("depth", lambda: value(0, 30))])
                     + f"x = {value(-60, 60)}\ny = {value(-60, 60)}\n")
    return "".join(parts)


GOALS = ['"fastest"', '"slowest"', '"farthest"', '"prettiest"', "1"]
ROADS = st.sampled_from(['"straight_30m"', '"road.csv"'] * 3 + ['"nowhere"', '""',
                         '"a\\u0000.csv"', '"c.toml"', "5"])
WALK = st.lists(st.tuples(st.floats(0.0, 6.0), st.floats(-1.6, 1.6)), min_size=1,
                max_size=12)


def _walk(steps, x=0.0, y=0.0, heading=0.0):
    points = [(x, y)]
    for step, turn in steps:
        heading += turn
        x, y = x + step * math.cos(heading), y + step * math.sin(heading)
        points.append((round(x, 4), round(y, 4)))
    return points


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture], deadline=None)
@given(course_texts(), WALK)
def test_any_course_file_is_a_valid_course_or_refused_naming_file_and_key(tmp_path, text,
                                                                           road):
    f = write(tmp_path, "c.toml", text)
    write(tmp_path, "road.csv", points_text(_walk(road)))
    try:
        c = world_course.load(f)
    except world_course.CourseError as e:
        _one_line_naming(e, f)
        LOADED.append(False)
        return
    LOADED.append(True)
    road = c.road
    for a in (road.s, road.x, road.y, road.heading, road.curvature):
        assert np.all(np.isfinite(a))
    assert road.length >= world_course.MIN_ROAD and 0 <= c.speed <= 20 and c.width > 0
    assert world_course.MIN_AT <= c.finish <= road.length
    assert [g.s for g in c.gates] == sorted(g.s for g in c.gates)
    assert all(world_course.MIN_AT <= g.s <= c.finish for g in c.gates)
    assert len(c.trees) <= world_course.MAX_TREES and len(c.posts) <= world_course.MAX_POSTS
    everything = [p[:2] for p in (*c.all_cones(), *c.trees, *c.posts)] + [
        (b.x, b.y) for b in c.buildings]
    assert np.all(np.isfinite(np.array(everything, dtype=float).ravel()))


LOADED = []


def test_the_course_property_loads_some_courses_and_refuses_others():
    """(After the property above, in this file's order.) Both outcomes are
    exercised: a property of refusals alone would prove little."""
    if LOADED:
        assert any(LOADED) and not all(LOADED), sum(LOADED)


PATH_BREAKS = st.sampled_from(["", "repeat", "reverse", "junk", "nan", "three", "huge",
                               "close"])


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture], deadline=None)
@given(WALK, PATH_BREAKS, st.integers(0, 12), st.booleans())
def test_any_path_file_is_a_rideable_path_or_refused_naming_file_and_line(
        tmp_path, steps, broken, where, closed):
    points = _walk(steps)
    if closed and len(points) > 3:
        points.append(points[0])
    lines = [f"{x!r},{y!r}" for x, y in points]
    k = min(where, len(lines) - 1)
    lines[k:k] = {"": [], "repeat": [lines[k]], "reverse": lines[max(0, k - 2):k][::-1],
                  "junk": ["1,2,3"], "nan": ["nan,0"], "three": ["1;2"], "huge": [f"{BIG},0"],
                  "close": [lines[k].split(",")[0] + "," + repr(float(lines[k].split(",")[1])
                                                               + 1e-4)]}[broken]
    f = write(tmp_path, "path.csv", "x,y\n" + "\n".join(lines) + "\n")
    try:
        p = world_path.load(f)
    except world_path.PathError as e:
        _one_line_naming(e, f)
        if any(w in str(e) for w in ("turns", "apart", "loops", "fields", "column")):
            assert re.search(rf"{re.escape(str(f))}:\d+:", str(e)), str(e)    # its line
        return
    for a in (p.s, p.x, p.y, p.heading, p.curvature):
        assert np.all(np.isfinite(a))
    assert p.length > 0 and np.all(np.diff(p.s) > 0)
    # what is accepted a bicycle can ride: no turn tighter than the limit
    assert np.max(np.abs(p.curvature)) <= 1.1 / world_path.MIN_RADIUS
    assert np.max(np.abs(np.diff(p.heading))) <= 1.1 * world_path.DS / world_path.MIN_RADIUS
