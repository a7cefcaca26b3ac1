"""bikesim replay: a logged ride played back in the window with pause,
scrubbing, slow motion and cameras, driven by scripted keys under SDL's
offscreen driver; and the mistakes a user makes with it."""
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from bikesim.cli import main
from bikesim.loop.log import LogReadError, read_log

ROOT = pathlib.Path(__file__).resolve().parents[1]

SCRIPT = r"""
import json, sys
import numpy as np
import pygame
from bikesim.loop.log import read_log
from bikesim.physics.model import Model
from bikesim.render.replay import LogPlayer

class Clock:
    t = 0.0
    def __call__(self):
        return self.t

clock = Clock()
log = read_log(sys.argv[1])
player = LogPlayer(log, Model().params, (320, 180), clock=clock)
F = 1 / 60
key = lambda k, mod=0: pygame.event.Event(pygame.KEYDOWN, key=k, mod=mod, unicode="",
                                          scancode=0)
script = [(30, key(pygame.K_SPACE)),                     # pause at 0.5 s
          (40, key(pygame.K_RIGHT)),                     # +1 s
          (41, key(pygame.K_PERIOD)),                    # one row on
          (42, key(pygame.K_COMMA)), (43, key(pygame.K_COMMA)),
          (50, key(pygame.K_HOME)),
          (51, key(pygame.K_RIGHT, pygame.KMOD_SHIFT)),  # +10 s: past the end
          (52, key(pygame.K_HOME)), (53, key(pygame.K_SPACE)),      # play again
          (60, key(pygame.K_LEFTBRACKET)), (61, key(pygame.K_LEFTBRACKET)),  # 0.5x, 0.2x
          (90, key(pygame.K_RIGHTBRACKET)), (91, key(pygame.K_RIGHTBRACKET)),
          (92, key(pygame.K_RIGHTBRACKET)),              # 2x
          (120, key(pygame.K_c)),                        # first person
          (121, key(pygame.K_h))]                        # help
seen = {}
pictures = {}
def each(p):
    clock.t += F
    seen[p.frames] = dict(t=p.t, paused=p.paused, speed=p.speed, camera=p.camera.mode,
                          help=p.hud.show_help)
    if p.frames == 119:
        pictures["chase"] = p.screenshot()
    if p.frames == 125:
        pictures["first"] = p.screenshot()
player.run(script, max_frames=130, each_frame=each)
# the state drawn at a row's time is that row's state
row = 7
player.seek(float(log.times[row]))
exact = float(np.abs(player.state() - log.states()[row]).max())
# and between rows it lies between them
player.seek(0.5 * float(log.times[row] + log.times[row + 1]))
mid = player.state()
a, b = log.states()[row], log.states()[row + 1]
between = bool(np.all((mid >= np.minimum(a, b) - 1e-12) & (mid <= np.maximum(a, b) + 1e-12)))
chase, first = pictures["chase"], pictures["first"]
print(json.dumps(dict(
    seen={k: v for k, v in seen.items()}, exact=exact, between=between,
    times=[float(log.times[0]), float(log.times[1]), float(log.times[-1])],
    chase_std=float(chase.std()), first_std=float(first.std()),
    differ=float(np.abs(chase.astype(int) - first.astype(int)).mean()))))
player.close()
"""


@pytest.fixture(scope="module")
def ride_log(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay") / "ride.csv"
    assert main(["run", str(ROOT / "config" / "traces" / "coast_push.csv"), "--out", str(out),
                 "--duration", "4", "--no-progress"]) == 0
    return out


def test_a_logged_ride_plays_back_with_pause_scrub_speed_and_cameras(ride_log):
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen", SDL_AUDIODRIVER="dummy")
    r = subprocess.run([sys.executable, "-c", SCRIPT, str(ride_log)], env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.loads(r.stdout.strip().splitlines()[-1])
    seen = {int(k): v for k, v in res["seen"].items()}
    t0, t1, end = res["times"]
    row = t1 - t0
    F = 1 / 60
    # playing at 1x: one frame of real time per frame
    assert abs(seen[20]["t"] - seen[10]["t"] - 10 * F) < 1e-9
    # paused: time stands still
    assert seen[32]["paused"] and seen[39]["t"] == seen[32]["t"]
    paused_at = seen[39]["t"]
    assert abs(seen[41]["t"] - (paused_at + 1.0)) < 1e-9              # Right: +1 s
    assert abs(seen[42]["t"] - (paused_at + 1.0 + row)) < row * 0.51  # period: a row on
    assert seen[44]["t"] < seen[42]["t"]                              # comma, comma: back
    assert seen[51]["t"] == t0                                        # Home
    assert seen[52]["t"] == end                                       # clamped at the end
    assert seen[54]["t"] < seen[57]["t"] and not seen[57]["paused"]   # playing again
    # slow motion 0.2x, then 2x
    assert seen[62]["speed"] == 0.2
    assert abs(seen[80]["t"] - seen[70]["t"] - 10 * F * 0.2) < 1e-9
    assert seen[93]["speed"] == 2.0
    assert abs(seen[110]["t"] - seen[100]["t"] - 10 * F * 2.0) < 1e-9
    assert seen[119]["camera"] == "chase" and seen[121]["camera"] == "first_person"
    assert seen[122]["help"]
    # states drawn are the log's (interpolated between rows)
    assert res["exact"] < 1e-12 and res["between"]
    # pictures: a scene, not a blank window; the camera changed what is seen
    assert res["chase_std"] > 10 and res["first_std"] > 10 and res["differ"] > 5


def test_replay_stops_at_the_end_and_holds_the_last_picture(ride_log):
    pytest.importorskip("pygame")
    script = SCRIPT.replace("max_frames=130", "max_frames=400").replace(
        "(30, key(pygame.K_SPACE)),", "").replace("player.run(script,", "player.run([],")
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen", SDL_AUDIODRIVER="dummy")
    r = subprocess.run([sys.executable, "-c", script, str(ride_log)], env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    seen = {int(k): v for k, v in json.loads(r.stdout.strip().splitlines()[-1])["seen"].items()}
    end = json.loads(r.stdout.strip().splitlines()[-1])["times"][2]
    assert seen[399]["t"] == end and seen[399]["paused"]
    assert seen[100]["t"] < end


def test_replay_logs_written_as_npz_read_back_the_same(tmp_path, ride_log):
    npz = tmp_path / "ride.npz"
    assert main(["run", str(ROOT / "config" / "traces" / "coast_push.csv"), "--out", str(npz),
                 "--duration", "4", "--no-progress"]) == 0
    a, b = read_log(ride_log), read_log(npz)
    assert np.array_equal(a.times, b.times)
    # the CSV holds repr-exact numbers: the same states to the last bit
    assert np.array_equal(a.states(), b.states())


@pytest.mark.parametrize("content, expected", [
    (None, "no such log"),
    ("", "empty"),
    ("time,x\n1,2\n", "the header has no"),
    ("NOTHING", "the header has no"),
])
def test_a_file_that_is_not_a_log_is_named_with_what_was_expected(tmp_path, capsys,
                                                                 content, expected):
    path = tmp_path / "log.csv"
    if content is not None:
        path.write_text(content)
    assert main(["replay", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and expected in err and "Traceback" not in err


def test_a_damaged_row_is_named_by_line_and_column(tmp_path, ride_log, capsys):
    lines = ride_log.read_text().splitlines(keepends=True)
    # the fifth row of numbers, past the "# set:" lines and the header
    k = next(i for i, line in enumerate(lines) if not line.startswith("#")) + 5
    cells = lines[k].split(",")
    cells[3] = "oops"
    lines[k] = ",".join(cells)
    bad = tmp_path / "bad.csv"
    bad.write_text("".join(lines))
    with pytest.raises(LogReadError, match=rf"bad.csv:{k + 1}: column .*'oops' is not a number"):
        read_log(bad)
    assert main(["replay", str(bad)]) == 2
    assert f"bad.csv:{k + 1}" in capsys.readouterr().err


def test_replay_without_a_display_says_so(ride_log):
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")}
    r = subprocess.run([sys.executable, "-m", "bikesim", "replay", str(ride_log)], env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 2
    assert "no display" in r.stderr and "Traceback" not in r.stderr
