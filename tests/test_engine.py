"""The engine: determinism, events, fall handling, controls, and that no
NaN ever reaches a listener."""
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from bikesim.cli import main
from bikesim.loop import config
from bikesim.loop.engine import Engine, Listener, ZeroSource
from bikesim.loop.trace import Trace
from bikesim.physics import core
from bikesim.physics.model import Model

ROOT = pathlib.Path(__file__).resolve().parents[1]
TRACES = ROOT / "config" / "traces"


class Recorder(Listener):
    def __init__(self):
        self.batches, self.events = [], []

    def on_batch(self, batch):
        self.batches.append(batch)

    def on_event(self, event):
        self.events.append(event)

    def all(self, part):
        return np.concatenate([getattr(b, part) for b in self.batches])


@pytest.fixture(scope="module")
def engine_model():
    return Model()


def make(engine_model, sets=(), source=None):
    cfg = config.load(sets=list(sets))
    rec = Recorder()
    return Engine(engine_model, cfg, source or ZeroSource(), [rec]), rec


def test_headless_log_is_byte_identical_across_runs(tmp_path):
    logs = []
    for i in range(2):
        out = tmp_path / f"run{i}.csv"
        assert main(["run", str(TRACES / "coast_push.csv"), "--out", str(out),
                     "--no-progress"]) == 0
        logs.append(out.read_bytes())
    assert logs[0] == logs[1] and len(logs[0]) > 10000
    for i in range(2):
        out = tmp_path / f"run{i}.npz"
        assert main(["run", str(TRACES / "coast_push.csv"), "--out", str(out),
                     "--no-progress"]) == 0
    assert (tmp_path / "run0.npz").read_bytes() == (tmp_path / "run1.npz").read_bytes()
    data = np.load(tmp_path / "run0.npz")
    assert data["time"].shape == (1000,) and data["lean"].max() > 0.01


def test_fall_stops_the_run_and_keeps_the_log(tmp_path, capsys):
    # below the weave speed a push grows into a fall
    trace = tmp_path / "fall.csv"
    trace.write_text("time,lateral_force:hold\n0,0\n0.5,150\n0.7,0\n20,0\n")
    out = tmp_path / "fall_log.csv"
    rc = main(["run", str(trace), "--out", str(out), "--no-progress",
               "--set", "initial.speed=2.5", "--set", "events.fall_lean=0.5"])
    assert rc == 1
    printed = capsys.readouterr().out
    assert "fall" in printed
    # the log's "# set:" lines (its bicycle and settings) above the header
    log = np.genfromtxt([line for line in open(out) if not line.startswith("#")],
                        delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert log["time"][-1] < 20
    assert "fall" in log["events"][-1]
    assert abs(log["lean"][-1]) > 0.5 - 0.01


def test_fall_with_reset_goes_on(engine_model):
    eng, rec = make(engine_model, ["initial.speed=2.5", "events.fall_lean=0.3",
                                   'events.on_fall="reset"'],
                    ZeroSource(150.0, 0.5, 0.2))
    eng.source.duration = None
    result = eng.run(12.0)
    kinds = [e.kind for e in rec.events]
    assert "fall" in kinds and "reset" in kinds
    assert result.stopped is None and result.sim_time == pytest.approx(12.0)
    # after the reset the bicycle is upright again at the initial speed
    k = kinds.index("reset")
    t_reset = rec.events[k].time
    times, states = rec.all("times"), rec.all("states")
    after = np.searchsorted(times, t_reset)
    assert abs(states[after, core.LEAN]) < 1e-12
    assert np.all(np.diff(times) > 0)           # time goes on


def test_lift_off_and_skid_events_on_crafted_inputs(engine_model):
    # hard front brake at speed: the rear wheel lifts (a stoppie)
    eng, rec = make(engine_model, ["initial.speed=8.0"])
    eng.source = Trace.load(write_tmp("time,brake_front:hold\n0,0\n0.1,900\n0.3,900\n"))
    eng.run(0.3)
    lift = [e for e in rec.events if e.kind == "lift_off"]
    assert lift and lift[0].values["wheel"] == "rear" and lift[0].values["normal"] < 0
    # a sharp steer-torque kick at speed: more side force than friction gives
    eng, rec = make(engine_model, ["initial.speed=8.0"])
    eng.source = Trace.load(write_tmp("time,steer_torque:hold\n0,0\n0.1,60\n0.2,0\n0.3,0\n"))
    eng.run(0.3)
    skid = [e for e in rec.events if e.kind == "skid"]
    assert skid and abs(skid[0].values["lateral"]) > 0.8 * skid[0].values["normal"]
    # reported once per episode, not every step
    assert len(skid) < 10


def write_tmp(text, _n=[0]):
    import tempfile
    _n[0] += 1
    p = pathlib.Path(tempfile.mkdtemp()) / f"trace{_n[0]}.csv"
    p.write_text(text)
    return p


def test_a_failed_solve_is_an_event_and_no_nan_reaches_a_listener(engine_model):
    # at 3 m/s with the fall limits off (lean, wheel lift-off), the bicycle
    # tumbles until the contact solve breaks down
    eng, rec = make(engine_model, ["initial.speed=3.0", "events.fall_lean=1.57",
                                   "events.friction=10", "events.lift_off_time=1"],
                    ZeroSource(50.0, 1.0, 0.2))
    result = eng.run(8.0)
    assert result.stopped == "solve_failed"
    assert rec.events[-1].kind == "solve_failed"
    for part in ("states", "outputs", "inputs"):
        assert np.all(np.isfinite(rec.all(part)))
    assert eng.t == pytest.approx(rec.all("times")[-1] + eng.dt)


def test_controls_pause_single_step_time_scale_and_mode_switch(engine_model):
    eng, rec = make(engine_model, ["initial.lean_rate=0.5"])
    eng.advance(100)
    eng.pause()
    assert eng.advance(100) == [] and eng.steps == 100
    eng.single_step()
    assert eng.steps == 101
    eng.resume()
    # switch to steer-angle mode: the steer is caught without a jump
    before = eng.state.copy()
    eng.switch_steer_mode("angle")
    eng.advance(300)
    states = rec.all("states")
    first = states[101]                          # first step in angle mode
    assert np.array_equal(first, before.vector)
    rates = states[101:, core.STEER_RATE]
    assert np.all(np.abs(np.diff(rates)) < 0.05)  # smooth, and comes to rest
    assert abs(rates[-1]) < 0.1 * abs(rates[0]) + 1e-6
    assert np.all(rec.all("inputs")[101:, core.IN_STEER_MODE] == 1)
    eng.switch_steer_mode("torque")
    eng.switch_speed_mode("imposed")
    speed = eng.state.rear_wheel_rate
    eng.advance(50)
    assert np.all(rec.all("states")[-50:, core.REAR_WHEEL_RATE] == speed)
    with pytest.raises(ValueError, match="steer mode"):
        eng.switch_steer_mode("wheel")
    eng.reset()
    assert eng.state.lean == 0.0 and eng.state.lean_rate == 0.5


def test_interrupted_run_keeps_its_partial_log(tmp_path):
    trace = tmp_path / "long.csv"
    trace.write_text("time,lateral_force:hold\n0,0\n1,20\n1.2,0\n3600,0\n")
    out = tmp_path / "partial.csv"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-m", "bikesim", "run", str(trace), "--out", str(out),
         "--realtime", "--no-progress", "--set", "log.flush_interval=0.1"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.time() + 60
    while time.time() < deadline:
        # rows past the "# set:" lines (the log's bicycle and settings)
        if out.exists() and sum(1 for line in out.read_text().splitlines()
                                if not line.startswith("#")) > 21:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    # past the "# set:" lines (the log's bicycle and settings)
    lines = [line for line in out.read_text().splitlines() if not line.startswith("#")]
    assert len(lines) > 20 and lines[0].startswith("time,")
    # every line complete
    assert all(line.count(",") == lines[0].count(",") for line in lines)
