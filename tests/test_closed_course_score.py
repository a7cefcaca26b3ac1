"""Closed courses (one lap round a loop) are scored as finished after one
lap, at the right time and distance.

The defect: a closed road's last resampled point (s = length) is its first
again; the scorer's search met it first at the start, scored the start as
a lap done, and the finish (one lap round) lay behind the rider from the
first sample: ``rolling_hills`` reported "not finished (stopped after
813.7 m)" after one lap. The references here are independent of the
scorer: a rear contact marched along the road's own centre line at a known
speed (the time is distance / speed), and the time a logged ride's rear
contact crosses the start line, found in the log.
"""
import json
import math

import numpy as np
import pytest

from bikesim.loop.engine import Batch
from bikesim.loop.log import read_log
from bikesim.physics import core
from bikesim.physics.model import Model
from bikesim.world import course as world_course
from bikesim.world import score as world_score

CLOSED = ("town_loop", "figure_eight", "rolling_hills")
DT = 1e-3                     # s between the marched states


def marched_states(road, s0, speed, seconds):
    """States whose rear contact moves along the road's centre line from
    s0 (m, may be negative: behind the seam) at speed (m/s)."""
    t = np.arange(0.0, seconds, DT)
    s = (s0 + speed * t) % road.length
    states = np.zeros((len(t), core.N_STATE))
    states[:, core.X] = np.interp(s, road.s, road.x)
    states[:, core.Y] = np.interp(s, road.s, road.y)
    states[:, core.YAW] = np.interp(s, road.s, road.heading)
    return t, states


def feed(scorer, t, states, chunk=2000):
    for a in range(0, len(t), chunk):
        b = slice(a, a + chunk)
        scorer.on_batch(Batch(t[b], states[b], np.zeros((len(t[b]), core.N_INPUT)),
                              np.zeros((0, core.N_OUT)), []))
    scorer.close()


@pytest.mark.parametrize("name", CLOSED)
@pytest.mark.parametrize("s0", [0.0, -0.6, 0.3])
def test_one_lap_of_a_closed_course_is_finished_at_length_over_speed(name, s0):
    c = world_course.load(name)
    assert c.road.closed and c.finish == pytest.approx(c.road.length)
    speed = 5.0
    lap = (c.road.length - s0) / speed          # s to the finish line
    scorer = world_score.Scorer(c, Model())
    t, states = marched_states(c.road, s0, speed, lap + 3.0)
    feed(scorer, t, states)
    r = scorer.result()
    assert r["finished"], scorer.summary()
    assert r["time_s"] == pytest.approx(lap, abs=2e-3)
    # the last sample scored, at most one sample past the line
    assert 0 <= r["distance_m"] - c.road.length <= speed * world_score.SAMPLE + 1e-3
    assert "finished in" in scorer.summary()


def test_a_lap_stopped_short_is_not_finished_and_says_how_far():
    c = world_course.load("town_loop")
    scorer = world_score.Scorer(c, Model())
    t, states = marched_states(c.road, 0.0, 4.0, 0.5 * c.road.length / 4.0)
    feed(scorer, t, states)
    r = scorer.result()
    assert not r["finished"]
    assert r["distance_m"] == pytest.approx(0.5 * c.road.length, abs=0.05)


def start_line_crossing(log, road):
    """s at which the logged rear contact crosses the start line (the
    normal to the road at s = 0) forwards, after riding half a lap."""
    x, y = log.columns["x"], log.columns["y"]
    th = road.heading[0]
    ahead = (x - road.x[0]) * math.cos(th) + (y - road.y[0]) * math.sin(th)
    near = np.hypot(x - road.x[0], y - road.y[0]) < 2.0
    t = log.times
    half = t > 0.5 * road.length / 5.0
    k = np.flatnonzero((ahead[:-1] < 0) & (ahead[1:] >= 0) & near[1:] & half[1:])[0]
    a = -ahead[k] / (ahead[k + 1] - ahead[k])
    return t[k] + a * (t[k + 1] - t[k])


def test_the_path_rider_finishes_one_lap_of_the_town_loop(tmp_path, run_cli):
    log, score = tmp_path / "log.csv", tmp_path / "score.json"
    code, out, err = run_cli("run", "--course", "town_loop", "--rider", "path",
                             "--out", log, "--score", score, "--no-progress")
    assert code == 0, err
    r = json.loads(score.read_text())
    road = world_course.load("town_loop").road
    assert r["finished"] and r["falls"] == 0, out
    assert r["time_s"] == pytest.approx(start_line_crossing(read_log(log), road), abs=0.02)
    assert r["distance_m"] == pytest.approx(road.length, abs=0.1)
    assert "town_loop: finished in" in out
