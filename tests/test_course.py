"""Courses and scores: the shipped courses are consistent, and known rides
score as they must: the path rider through every gate, a straight ride
that misses the swerve's gates, one that hits a cone, a fall, the plank,
the slow race; bad course files are named by file and key."""
import json
import math
import pathlib

import numpy as np
import pytest

from bikesim.cli import main
from bikesim.world import course as world_course
from bikesim.world import score as world_score

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHIPPED = ("lane_change", "slalom", "figure_eight", "town_loop", "slow_race", "plank",
           "hill_climb", "rolling_hills", "speed_bumps", "crosswind")


def run_scored(tmp_path, *args):
    out, score = tmp_path / "log.csv", tmp_path / "score.json"
    code = main(["run", *args, "--out", str(out), "--score", str(score), "--no-progress"])
    return code, json.loads(score.read_text())


def straight_trace(tmp_path, seconds, speed=None, push=None):
    lines = ["time,steer_torque"] if push is None else ["time,lateral_force:hold"]
    lines += ["0,0"] if push is None else ["0,0", f"{push[0]},{push[1]}",
                                           f"{push[0] + 0.2},0"]
    lines.append(f"{seconds},0")
    p = tmp_path / "straight.csv"
    p.write_text("\n".join(lines) + "\n")
    return str(p)


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_course_loads_with_its_parts_where_they_belong(name):
    c = world_course.load(name)
    assert c.name == name and c.description and 0 < c.finish <= c.road.length
    road = c.road
    for g in c.gates:
        s, side = road.nearest(*g.centre)
        assert abs(s - g.s) < 0.1 and abs(side) < 1e-6     # the shipped gates: centred
        assert math.dist(g.left, g.right) == pytest.approx(g.width)
    # scenery beside the road, never on it
    for x, y, *_ in list(c.trees) + list(c.posts):
        d = np.min(np.hypot(road.x - x, road.y - y))
        assert d >= c.width / 2 + 0.5, (x, y, d)
    for b in c.buildings:
        d = np.min(np.hypot(road.x - b.x, road.y - b.y))
        assert d > c.width / 2 + max(b.width, b.depth) / 2 - 0.5


def test_the_path_rider_rides_the_lane_change_through_every_gate(tmp_path):
    code, r = run_scored(tmp_path, "--course", "lane_change", "--rider", "path")
    assert code == 0
    c = world_course.load("lane_change")
    assert r["finished"] and r["gates_passed"] == 6 and r["gates_missed"] == []
    assert r["cones_hit"] == 0 and r["falls"] == 0 and r["off_road_s"] == 0
    # at 5 m/s along a road a little longer than its chord
    assert r["time_s"] == pytest.approx(c.finish / 5.0, rel=0.03)
    assert r["result"] == r["time_s"] and r["rms_offset_m"] < 0.02


def test_riding_straight_through_the_lane_change_misses_the_swerves_gates(tmp_path):
    trace = straight_trace(tmp_path, 20)
    code, r = run_scored(tmp_path, trace, "--course", "lane_change")
    assert code == 0 and r["finished"]
    assert r["gates_missed"] == [3, 4] and r["gates_passed"] == 4
    assert r["result"] == pytest.approx(r["time_s"] + 2 * world_score.GATE_PENALTY)
    assert r["max_offset_m"] == pytest.approx(2.5, abs=0.05)   # the swerve's lane


def test_a_cone_in_the_way_is_hit_once_and_costs_its_penalty(tmp_path):
    f = tmp_path / "cone.toml"
    f.write_text('description = "a cone on the line"\nspeed = 5.0\n'
                 '[road]\npath = "straight_30m"\nwidth = 3.0\n'
                 '[[cones]]\nx = 12.0\ny = 0.0\n[[cones]]\nx = 20.0\ny = 1.0\n')
    code, r = run_scored(tmp_path, straight_trace(tmp_path, 10), "--course", str(f))
    assert code == 0 and r["finished"] and r["cones_hit"] == 1
    assert r["result"] == pytest.approx(r["time_s"] + world_score.CONE_PENALTY)


def test_a_fall_ends_the_attempt_unfinished(tmp_path):
    trace = straight_trace(tmp_path, 20, push=(1.0, 100.0))
    code, r = run_scored(tmp_path, trace, "--course", "slalom", "--speed", "2")
    assert code == 1                                   # the run stopped: a fall
    assert not r["finished"] and r["falls"] == 1 and r["result"] is None
    assert r["gates_missed"] == [1, 2, 3, 4, 5, 6] and r["distance_m"] < 20


def test_the_plank_counts_the_metres_ridden_on_it(tmp_path):
    code, r = run_scored(tmp_path, "--course", "plank", "--rider", "balance",
                         "--duration", "8", straight_trace(tmp_path, 8))
    assert r["finished"] and r["result"] == pytest.approx(15.0)
    # pushed off it after about 3 m
    trace = straight_trace(tmp_path, 8, push=(1.0, 60.0))
    code, r = run_scored(tmp_path, trace, "--course", "plank", "--rider", "balance")
    assert not r["finished"] and 2.0 < r["distance_m"] < 12.0
    assert r["result"] == r["distance_m"]


def test_the_slow_race_rewards_the_slow(tmp_path):
    results = {}
    for speed in ("1.5", "3"):
        code, r = run_scored(tmp_path, "--course", "slow_race", "--rider", "balance",
                             "--speed", speed, "--duration", "40",
                             straight_trace(tmp_path, 40))
        assert r["finished"], r
        results[speed] = r["result"]
    assert world_score.better("slowest", results["1.5"], results["3"])
    assert results["1.5"] == pytest.approx(30 / 1.5, rel=0.06)


def test_path_and_course_together(tmp_path, capsys):
    code, r = run_scored(tmp_path, "--path", str(ROOT / "config/paths/slalom.csv"),
                         "--speed", "5", "--course", "slalom")
    assert code == 0 and r["finished"] and r["gates_passed"] == 6
    assert "slalom: finished in" in capsys.readouterr().out


def test_best_results_are_kept_per_course(tmp_path):
    first = dict(course="slalom", goal="fastest", finished=True, result=20.0)
    assert world_score.keep_best(first, tmp_path)[:2] == (None, True)
    worse = dict(first, result=21.0)
    assert world_score.keep_best(worse, tmp_path)[:2] == (20.0, False)
    better = dict(first, result=19.5)
    assert world_score.keep_best(better, tmp_path)[:2] == (20.0, True)
    kept = json.loads((tmp_path / "best.json").read_text())
    assert kept["slalom"]["result"] == 19.5
    unfinished = dict(first, finished=False, result=None)
    assert world_score.keep_best(unfinished, tmp_path)[:2] == (19.5, False)
    # a broken file is left alone and said, the ride is not lost over it
    (tmp_path / "best.json").write_text("{broken")
    previous, new, message = world_score.keep_best(better, tmp_path)
    assert not new and "unreadable" in message
    assert (tmp_path / "best.json").read_text() == "{broken"


@pytest.mark.parametrize("text, naming", [
    ("speed = 5\n", "missing table [road]"),
    ('[road]\npath = "straight_30m"\nwidth = -1\n', "road.width"),
    ('[road]\npath = "straight_30m"\n[[gates]]\nat = 80\n', "gates[1].at"),
    ('[road]\npath = "straight_30m"\n[[gates]]\nwidth = 2\n', "gates[1].at: missing"),
    ('[road]\npath = "nowhere"\n', "road.path: unknown path 'nowhere'"),
    ('[road]\npath = "straight_30m"\nwidht = 3\n', "unknown key road.widht"),
    ('colour = "red"\n[road]\npath = "straight_30m"\n', "unknown key 'colour'"),
    ('goal = "prettiest"\n[road]\npath = "straight_30m"\n', "goal = 'prettiest'"),
    ("[road\n", "not valid TOML"),
    ('[road]\npath = "straight_30m"\n[[gates]]\nat = 20\n[[gates]]\nat = 10\n',
     "riding order"),
])
def test_bad_course_files_are_named_by_file_and_key(tmp_path, capsys, text, naming):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    code = main(["run", straight_trace(tmp_path, 2), "--course", str(f),
                 "--out", str(tmp_path / "log.csv"), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and str(f) in err and naming in err and "Traceback" not in err


def test_unknown_course_and_score_without_course(tmp_path, capsys):
    trace = straight_trace(tmp_path, 2)
    assert main(["run", trace, "--course", "moon", "--out", str(tmp_path / "l.csv")]) == 2
    assert "unknown course 'moon'" in capsys.readouterr().err
    assert main(["run", trace, "--score", str(tmp_path / "s.json"),
                 "--out", str(tmp_path / "l.csv")]) == 2
    assert "--course" in capsys.readouterr().err


WINDOW = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
import numpy as np
import pygame
import person as P
from bikesim.cli.common import course_start
from bikesim.loop import config
from bikesim.physics.model import Model
from bikesim.render.app import App
from bikesim.rider.rider import from_config
from bikesim.world import course as world_course
course = world_course.load(sys.argv[2])
clock = P.FrameClock()
cfg = config.load(overrides=course_start(course))
model = Model()
rider = from_config(model, cfg, "path", course.road)
app = App(model, cfg, size=(480, 270), clock=clock, rider=rider, course=course)
seen = {}
def each(a):
    clock.tick()
    if a.frames == 60:
        seen["early"] = dict(layout=sorted(a.hud.layout), finished=a.finish_text)
    if a.frames == 60 * 4:
        seen["end"] = dict(layout=sorted(a.hud.layout), finished=a.finish_text,
                           result=a.scorer.result())
        a.reset()
    if a.frames == 60 * 4 + 30:
        seen["after_reset"] = dict(finished=a.finish_text, elapsed=a.scorer.result()["elapsed_s"])
app.run(each_frame=each, max_frames=60 * 4 + 31)
img = app.screenshot()
road = np.array([0.33, 0.34, 0.36]) * 255
seen["road_pixels"] = int((np.abs(img.astype(float) - road).max(axis=2) < 40).sum())
print(json.dumps(seen))
app.close()
"""


def test_a_course_ridden_in_the_window_is_drawn_scored_and_kept(tmp_path):
    import os
    import subprocess
    import sys
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen", SDL_AUDIODRIVER="dummy",
               XDG_DATA_HOME=str(tmp_path))
    short = tmp_path / "short.toml"          # 15 m and two gates: 3 s at 5 m/s
    short.write_text('description = "short"\nspeed = 5.0\n[road]\npath = "straight_30m"\n'
                     'width = 3.0\n[finish]\nat = 15.0\n[[gates]]\nat = 5.0\n'
                     '[[gates]]\nat = 10.0\n[scenery]\ntrees = 6.0\nposts = 5.0\n')
    r = subprocess.run([sys.executable, "-c", WINDOW, str(ROOT / "tests"), str(short)], env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    seen = json.loads(r.stdout.strip().splitlines()[-1])
    assert "minimap" in seen["early"]["layout"] and seen["early"]["finished"] is None
    end = seen["end"]
    assert end["result"]["finished"] and end["result"]["gates_passed"] == 2
    assert "banner" in end["layout"] and "FINISHED" in end["finished"][0]
    assert "your first result here" in end["finished"][1]
    best = json.loads((tmp_path / "bikesim" / "best.json").read_text())
    assert best["short"]["result"] == end["result"]["result"]
    # R rides it again: the score starts over
    assert seen["after_reset"]["finished"] is None and seen["after_reset"]["elapsed"] < 1.0
    assert seen["road_pixels"] > 1000


def test_the_road_cones_and_trees_are_drawn_where_the_course_puts_them():
    from bikesim.physics.model import Model
    from bikesim.render import kinematics
    from bikesim.render.offscreen import Offscreen
    from bikesim.render.scene import project
    c = world_course.load("lane_change")
    model = Model()
    size = (480, 270)
    off = Offscreen(model.params, size, "orbit", course=c)
    off.camera.elevation, off.camera.distance = math.radians(80), 24.0   # from high above
    y = model.state(speed=5.0, x=3.0).vector
    img = off.image(y).astype(int)
    poses = kinematics.poses(y, model.params)

    def pixel(x, yy, h=0.0):
        col, row = project(np.array([x, h, yy]), off.camera, poses, size)
        assert 0 <= col < size[0] and 0 <= row < size[1], (x, yy)
        return img[int(row), int(col)]

    road = pixel(4.5, 1.6)                       # on the road, right of the bicycle
    assert np.ptp(road) < 25 and road.max() < 150, road
    ground = pixel(4.5, 4.0)                     # beyond its edge
    assert ground[1] > ground[0] + 10 and ground[1] > ground[2] + 10, ground
    gate = c.gates[0]
    for cone in (gate.left, gate.right):         # the first gate's cones, from above
        r, g, b = pixel(cone[0], cone[1], 0.1)
        assert r > 110 and r > g + 40 and b < 60, (cone, (r, g, b))     # orange
    tree = min(c.trees, key=lambda t: math.dist(t, (3.0, 0.0)))
    r, g, b = pixel(tree[0], tree[1], 2.4)       # its leaves' centre
    assert g > r + 30 and g > b + 30 and g < 160, (tree, (r, g, b))


def test_the_ground_grid_is_one_metre_and_lines_up_with_the_checker():
    from bikesim.render.scene import ground_texture
    tex = ground_texture()
    size = tex.shape[0]                          # one texture is 10 m
    line = tex[:, :, 0] == tex[:, :, 0].max()    # the grid lines are the lightest
    columns = np.nonzero(line.all(axis=0))[0]
    assert list(columns) == [round(k * size / 10) for k in range(10)]
    # the 5 m checker is one colour between lines within a square, and
    # changes colour at the line 5 m along
    row = size // 4 + 3                          # a row between grid lines
    values = tex[row, :, 1]
    first = set(values[:size // 2][~line[row, :size // 2]])
    second = set(values[size // 2:][~line[row, size // 2:]])
    assert len(first) == 1 and len(second) == 1 and first != second


def test_a_rider_rides_a_course_with_no_trace_to_its_finish(tmp_path):
    code, r = run_scored(tmp_path, "--course", "slow_race", "--rider", "balance",
                         "--speed", "1.2")
    assert code == 0 and r["finished"]
    assert r["time_s"] == pytest.approx(world_course.load("slow_race").finish / 1.2, rel=0.03)


@pytest.mark.parametrize("bc, knots", [("natural", 2), ("natural", 3), ("natural", 7),
                                       ("natural", 150), ("periodic", 3),
                                       ("periodic", 4), ("periodic", 150)])
def test_the_path_spline_is_scipys_cubic_spline(bc, knots):
    """world/spline.py stands in for scipy.interpolate (0.5 s to import)."""
    from scipy.interpolate import CubicSpline as Reference

    from bikesim.world.spline import CubicSpline
    rng = np.random.default_rng(knots)
    t = np.cumsum(rng.uniform(0.05, 3.0, knots))
    y = rng.normal(size=knots)
    if bc == "periodic":
        y[-1] = y[0]
    u = np.concatenate([np.linspace(t[0], t[-1], 501), t])
    ours, ref = CubicSpline(t, y, bc), Reference(t, y, bc_type=bc)
    for nu in (0, 1, 2):
        scale = max(1.0, float(np.max(np.abs(ref(u, nu)))))
        assert np.max(np.abs(ours(u, nu) - ref(u, nu))) < 1e-12 * scale, nu


def test_a_course_loads_without_importing_scipy():
    """The load-time budget (0.5 s) has no room for scipy.interpolate."""
    import subprocess
    import sys
    code = ("import sys\n"
            "from bikesim.world import course; course.load('town_loop')\n"
            "print(sorted(m for m in sys.modules if m.startswith('scipy')))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=ROOT, check=True)
    assert r.stdout.strip() == "[]"


@pytest.mark.parametrize("name, length, closed", [
    ("circle_10m", 2 * math.pi * 10.0, True),     # 129 points on the circle
    ("straight_30m", 30.0, False),
])
def test_a_path_is_as_long_as_its_curve_and_ends_where_it_ends(name, length, closed):
    """Resampled every 5 cm and at the end itself: a closed path's seam
    meets its start (no gap of up to 5 cm where a lap wraps)."""
    from bikesim.world import path as world_path
    p = world_path.load(name)
    assert p.closed == closed
    assert p.length == pytest.approx(length, rel=2e-5)
    assert np.all(np.diff(p.s) > 0) and np.diff(p.s).max() <= world_path.DS + 1e-12
    if closed:
        assert math.hypot(p.x[-1] - p.x[0], p.y[-1] - p.y[0]) < 1e-9
