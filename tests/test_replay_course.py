"""A ride on a course names its course in the log, and a replay draws that
course's road and terrain (before, a terrain ride replayed on flat ground);
an old log that names none replays on flat ground as it did."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from bikesim.cli.common import course_of_log
from bikesim.loop.config import load as load_config
from bikesim.loop.engine import Batch
from bikesim.loop.log import LogReadError, open_log, read_log
from bikesim.physics import core
from bikesim.world import course as world_course

HILL_AT = 200.0              # m along hill_climb's straight road: 6 % up from 40 m
HILL_HEIGHT = (HILL_AT - 40.0) * 18.0 / 300.0     # its course file's profile there


def write_log(path, course_ref, x=HILL_AT, rows=20):
    """A short log of a bicycle standing upright at x on the straight road
    (states as a flat model's: the renderer raises them onto the terrain)."""
    cfg = load_config()
    log = open_log(path, cfg, course=course_ref)
    t = np.arange(rows) * 0.01
    states = np.zeros((rows, core.N_STATE))
    states[:, core.X] = x + 4.0 * t
    log.on_batch(Batch(t, states, np.zeros((rows, core.N_INPUT)),
                       np.zeros((rows, core.N_OUT)), []))
    log.close()
    return path


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_a_course_rides_log_names_the_course_and_reads_it_back(tmp_path, suffix):
    course = world_course.load("hill_climb")
    ref = world_course.reference(course)
    assert ref == "hill_climb"                     # a shipped course: by name
    back = read_log(write_log(tmp_path / f"ride{suffix}", ref))
    assert back.course == "hill_climb"
    loaded = course_of_log(back)
    assert loaded.name == "hill_climb"
    np.testing.assert_array_equal(loaded.surface, course.surface)


def test_a_course_file_of_ones_own_is_named_by_its_absolute_path(tmp_path, monkeypatch):
    own = tmp_path / "own.toml"
    own.write_text(world_course.resolve("hill_climb").read_text())
    monkeypatch.chdir(tmp_path)
    ref = world_course.reference(world_course.load("own.toml"))
    assert ref == str(own.resolve())
    back = read_log(write_log(tmp_path / "ride.csv", ref))
    monkeypatch.chdir("/")                         # replayed from anywhere
    np.testing.assert_array_equal(course_of_log(back).surface,
                                  world_course.load("hill_climb").surface)


def test_an_old_log_without_a_course_replays_flat(tmp_path):
    back = read_log(write_log(tmp_path / "old.csv", None))
    assert back.course is None and course_of_log(back) is None
    assert "# course:" not in (tmp_path / "old.csv").read_text()


def test_a_course_that_cannot_be_read_replays_flat_and_says_so(tmp_path, capsys):
    back = read_log(write_log(tmp_path / "ride.csv", str(tmp_path / "gone.toml")))
    assert course_of_log(back) is None
    err = capsys.readouterr().err
    assert "gone.toml" in err and "flat ground" in err


def test_an_empty_course_line_is_named_by_its_line(tmp_path):
    path = write_log(tmp_path / "ride.csv", "hill_climb")
    text = path.read_text().replace("# course: hill_climb", "# course:   ")
    path.write_text(text)
    line = text.splitlines().index("# course:   ") + 1
    with pytest.raises(LogReadError, match=f"ride.csv:{line}: course"):
        read_log(path)


SCRIPT = r"""
import dataclasses, json, sys
import numpy as np
from bikesim.cli.common import course_of_log
from bikesim.loop.log import read_log
from bikesim.physics.model import Model
from bikesim.render.replay import LogPlayer
from bikesim.world import terrain as world_terrain

log = read_log(sys.argv[1])
course = course_of_log(log)
flat = dataclasses.replace(course, terrain=world_terrain.Terrain(
    world_terrain.FLAT_SURFACE.copy()))
player = LogPlayer(log, Model().params, (320, 180), course=course)
r = player.view.renderer
same_surface = bool(np.array_equal(r.surface, course.surface))
height = float(r.height_under(player.state()))
hill = player.screenshot()
player.view.course = player.course = flat     # the same course, its ground flat
r.set_course(flat)
level = player.screenshot()
player.close()
print(json.dumps(dict(same_surface=same_surface, height=height,
                      std=float(hill.std()),
                      differ=float(np.abs(hill.astype(int) - level.astype(int)).mean()))))
"""


def test_the_replay_of_a_course_ride_draws_the_courses_terrain(tmp_path):
    log = write_log(tmp_path / "ride.csv", "hill_climb")
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen", SDL_AUDIODRIVER="dummy")
    r = subprocess.run([sys.executable, "-c", SCRIPT, str(log)], env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res["same_surface"]
    # the bicycle drawn at the hill's height there (the course file's
    # straight 6 % profile, away from its rounded corners)
    assert res["height"] == pytest.approx(HILL_HEIGHT, abs=1e-3)
    assert res["std"] > 10 and res["differ"] > 2


@pytest.mark.parametrize("named", [True, False])
def test_bikesim_replay_hands_the_logs_course_to_the_player(tmp_path, monkeypatch,
                                                             run_cli, named):
    log = write_log(tmp_path / "ride.csv", "hill_climb" if named else None)
    seen = []

    class Player:                          # no window: what replay gives the player
        def __init__(self, loaded, params, *a, course=None):
            seen.append(course)

        def run(self):
            pass

        def close(self):
            pass
    monkeypatch.setattr("bikesim.render.replay.LogPlayer", Player)
    code, out, err = run_cli("replay", log)
    assert code == 0, err
    if named:
        assert seen[0].name == "hill_climb" and "course hill_climb" in out
    else:
        assert seen == [None] and "course" not in out
