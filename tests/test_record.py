"""Record and replay: a ride in the window (scripted keys, a virtual pad),
recorded with its log, replays headless with bikesim run to the same log,
byte for byte: assists switched, modes switched and a reset included."""
import json
import os
import pathlib
import subprocess
import sys

import pytest

from bikesim.loop.trace import Trace

ROOT = pathlib.Path(__file__).resolve().parents[1]

SCRIPT = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
import pygame
import person as P
from bikesim.loop import config
from bikesim.loop.log import open_log
from bikesim.loop.record import TraceRecorder
from bikesim.physics.model import Model
from bikesim.render.app import App
how, record, log = sys.argv[2], sys.argv[3], sys.argv[4]
clock = P.FrameClock()
cfg = config.load(sets=["initial.speed=4.0", "initial.lean_rate=0.2"])
device = None
if how == "pad":
    from sdl_virtual import Virtual, sdl
    pygame.display.init()
    pygame.joystick.init()
    pad = Virtual(sdl(), "Xbox Wireless Controller", axes=6, buttons=24)
    pad.axis(2, -1.0)
    pad.axis(5, -1.0)                       # triggers released
    pygame.event.pump()
    device = pad.index
from bikesim.physics import bicycles
# the model of the configuration's bicycle (with its resistances), as the replay's
app = App(Model(bicycles.load(cfg["model"]["bicycle"])), cfg, size=(160, 90), clock=clock,
          device=device,
          assist="balance" if how == "keys" else "off")
listeners = [TraceRecorder(record, cfg, app.engine.dt), open_log(log, cfg)]
app.engine.listeners += listeners
key = lambda t, k: pygame.event.Event(t, key=k, mod=0, unicode="", scancode=0)
D, U = pygame.KEYDOWN, pygame.KEYUP
s = lambda seconds: int(seconds * 60)
if how == "keys":
    script = [(s(1.0), key(D, pygame.K_RIGHT)), (s(1.5), key(U, pygame.K_RIGHT)),
              (s(3.0), key(D, pygame.K_b)),                      # assist: heading
              (s(3.5), key(D, pygame.K_LEFT)), (s(4.5), key(U, pygame.K_LEFT)),
              (s(6.0), key(D, pygame.K_b)),                      # assist: off
              (s(6.5), key(D, pygame.K_m)),                      # steer angle mode
              (s(6.6), key(D, pygame.K_RIGHT)), (s(6.8), key(U, pygame.K_RIGHT)),
              (s(7.5), key(D, pygame.K_m)),                      # back to torque
              (s(8.0), key(D, pygame.K_v)),                      # imposed speed
              (s(8.2), key(D, pygame.K_UP)), (s(8.7), key(U, pygame.K_UP)),
              (s(9.0), key(D, pygame.K_d)), (s(9.5), key(U, pygame.K_d)),   # lean
              (s(10.0), key(D, pygame.K_r)),                     # reset
              (s(10.5), key(D, pygame.K_LEFT)), (s(10.8), key(U, pygame.K_LEFT))]
    each = lambda app: clock.tick()
else:
    script = []
    def each(app):
        clock.tick()
        f = app.frames
        pad.axis(0, 0.5 if 60 <= f < 80 else (-0.4 if 200 <= f < 215 else 0.0))
        pygame.event.pump()
app.run(script, sim_seconds=12.0, each_frame=each, max_frames=2000)
for listener in listeners:
    listener.close()
print(json.dumps(dict(t=app.engine.t, events=[e.kind for e in app.engine.events],
                      assist=app.assist, frames=app.frames)))
app.close()
"""


def ride_and_replay(tmp_path, how, run_cli):
    record, log, replay = tmp_path / "ride.csv", tmp_path / "log.csv", tmp_path / "log2.csv"
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen", SDL_AUDIODRIVER="dummy",
               PYGAME_HIDE_SUPPORT_PROMPT="1", PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-c", SCRIPT, str(ROOT / "tests"), how, str(record),
                        str(log)], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    ride = json.loads(r.stdout.strip().splitlines()[-1])
    code, _, err = run_cli("run", record, "--out", replay, "--no-progress")
    assert code in (0, 1), err
    return ride, record, log, replay


def test_a_keyboard_ride_replays_byte_for_byte(tmp_path, run_cli):
    ride, record, log, replay = ride_and_replay(tmp_path, "keys", run_cli)
    assert ride["t"] >= 12.0 - 1e-9 and "reset" in ride["events"]
    trace = Trace.load(record)
    assert len(trace.resets) == 1
    modes = trace.modes
    assert set(modes["steer_mode"]) == {0.0, 1.0} and set(modes["speed_mode"]) == {0.0, 1.0}
    assert log.read_bytes() == replay.read_bytes()
    assert len(log.read_text().splitlines()) > 1000       # 12 s at 100 Hz


def test_a_virtual_pad_ride_replays_byte_for_byte(tmp_path, run_cli):
    ride, record, log, replay = ride_and_replay(tmp_path, "pad", run_cli)
    trace = Trace.load(record)
    torque = trace.channels["steer_torque"][0]
    assert torque.max() > 0.5 and torque.min() < -0.5      # the stick steered
    assert log.read_bytes() == replay.read_bytes()


def test_a_recording_carries_its_configuration(tmp_path, run_cli):
    code, _, err = run_cli("ride", "--headless", "--fast", "--speed", "6", "--seconds", "2",
                           "--bike", "city", "--record", tmp_path / "r.csv",
                           "--log", tmp_path / "a.csv")
    assert code == 0, err
    trace = Trace.load(tmp_path / "r.csv")
    assert "initial.speed=6.0" in trace.settings
    assert any(s.startswith("model.bicycle=") and "city" in s for s in trace.settings)
    code, _, err = run_cli("run", tmp_path / "r.csv", "--out", tmp_path / "b.csv")
    assert code == 0, err
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


@pytest.mark.parametrize("args, message", [
    (["--record", "ride.txt"], "ride.txt: a recording must end in .csv"),
    (["--log", "same.csv", "--record", "same.csv"], "same file"),
    (["--log", "log.json"], "a log must end in .csv or .npz"),
])
def test_bad_record_and_log_paths_are_refused_before_the_ride(tmp_path, args, message,
                                                              run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli("ride", "--headless", "--fast", "--seconds", "1", *args)
    assert code == 2
    assert message in err and "Traceback" not in err


@pytest.mark.parametrize("line, message", [
    ("physics.rate=abc", "physics.rate = 'abc': expected a number"),
    ("log.rate=5000.0", "log.rate = 5000 Hz is above physics.rate"),
    ("nosuch.key=1", "unknown section [nosuch]"),
])
def test_a_bad_set_line_of_a_recording_is_blamed_on_its_file_and_line(tmp_path, run_cli,
                                                                     line, message):
    """A recording's # set: lines are the run's configuration: a bad one is
    the recording's line, not a --set the user never gave."""
    record = tmp_path / "r.csv"
    record.write_text(f"# a ride\n# set: physics.rate=1000.0\n# set: {line}\n"
                      "time,steer_torque:hold\n0.0,0.0\n1.0,0.0\n")
    code, _, err = run_cli("run", record, "--out", tmp_path / "out.csv")
    assert code == 2
    assert f"{record}:3: # set: {line}" in err and message in err, err
    assert "--set" not in err and "Traceback" not in err
