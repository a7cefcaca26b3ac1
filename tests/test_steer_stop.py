"""The steer stop: a mechanical limit that keeps the fork from spinning
round, so a fall is called as a fall before the solve can fail."""
import dataclasses
import math
import re

import numpy as np
import pytest

from bikesim.loop import config
from bikesim.loop.engine import Engine, Listener, ZeroSource
from bikesim.loop.trace import Trace
from bikesim.physics import bicycles, core
from bikesim.physics.model import Inputs, Model
from bikesim.physics.parameters import ModelParameters, ParameterError, SteerStop
from bikesim.resources import config_file


def test_stop_torque_pushes_back_only_past_the_angle():
    par = ModelParameters(steer_stop=SteerStop(angle=1.0, stiffness=1000.0,
                                               damping=20.0)).as_array()
    assert core.steer_stop_torque(0.99, 5.0, par) == 0.0
    assert core.steer_stop_torque(1.1, 0.0, par) == pytest.approx(-100.0)
    assert core.steer_stop_torque(-1.1, 0.0, par) == pytest.approx(100.0)
    # pressing on: spring and damper; coming out fast: never pulls
    assert core.steer_stop_torque(1.1, 2.0, par) == pytest.approx(-140.0)
    assert core.steer_stop_torque(1.1, -10.0, par) == 0.0
    assert core.steer_stop_torque(-1.1, 10.0, par) == 0.0


class Events(Listener):
    def __init__(self):
        self.kinds, self.max_steer = [], 0.0

    def on_batch(self, batch):
        self.max_steer = max(self.max_steer, float(np.abs(batch.states[:, core.STEER]).max()))

    def on_event(self, event):
        self.kinds.append(event.kind)


def ride_hands_free(params, speed=3.0, seconds=8.0):
    cfg = config.load(sets=[f"initial.speed={speed}", "initial.lean_rate=0.3"])
    events = Events()
    eng = Engine(Model(params), cfg, ZeroSource(), [events])
    eng.run(seconds)
    return events


def test_hands_free_at_3_m_s_falls_without_a_solve_failure():
    events = ride_hands_free(bicycles.load("benchmark"))
    assert "fall" in events.kinds and "solve_failed" not in events.kinds
    assert events.kinds.index("fall") == len(events.kinds) - 1
    assert events.max_steer < math.radians(90)      # in the stop, not round


def test_without_the_stop_the_fork_spins_round():
    """What the stop prevents (so the test above could fail)."""
    free = dataclasses.replace(bicycles.load("benchmark"),
                               steer_stop=SteerStop(stiffness=0.0, damping=0.0))
    model = Model(free)
    states, _, done = model.simulate(model.state(speed=3.0, lean_rate=0.3),
                                     np.tile(Inputs().as_array(), (4000, 1)), 1e-3)
    assert np.abs(states[: done + 1, core.STEER]).max() > math.radians(120)


@pytest.mark.parametrize("trace", sorted(config_file("traces").glob("*.csv")),
                         ids=lambda p: p.stem)
def test_shipped_traces_never_fail_to_solve(trace):
    events = Events()
    src = Trace.load(trace)
    Engine(Model(), config.load(), src, [events]).run(src.duration)
    assert "solve_failed" not in events.kinds


@pytest.mark.parametrize("bike", bicycles.available())
def test_every_shipped_bicycle_has_a_stop_its_default_rate_can_step(bike):
    params = bicycles.load(bike)
    assert params.steer_stop.stiffness > 0
    for integrator in ("rk4", "ab4"):
        assert Model(params, integrator=integrator).longest_stable_step() >= 1e-3


def test_too_slow_a_rate_for_the_stop_is_refused_with_what_to_do(tmp_path, run_cli):
    code, _, err = run_cli("run", "--path", "lane_change", "--speed", "5",
                           "--out", tmp_path / "log.csv", "--set", "physics.rate=100",
                           "--set", "physics.integrator=ab4")
    assert code == 2, err
    assert "benchmark at physics.rate = 100 Hz" in err and "steer stop" in err
    assert "at least" in err and "Traceback" not in err


@pytest.mark.parametrize("table, message", [
    ("[steer_stop]\nangle = 0.01\n", "steer_stop.angle = 0.01 rad: out of range"),
    ("[steer_stop]\nstiffness = -5\n", "steer_stop.stiffness = -5"),
    ("[steer_stop]\nstop = 1\n", "unknown key steer_stop.stop"),
    ("[steer_stop]\ndamping = \"x\"\n", "steer_stop.damping = 'x': expected a number"),
])
def test_a_bad_steer_stop_in_a_bicycle_file_names_the_key(tmp_path, table, message):
    text = config_file("bicycles/benchmark.toml").read_text()
    text = text[: text.index("[steer_stop]")] + table
    path = tmp_path / "bike.toml"
    path.write_text(text)
    with pytest.raises((bicycles.BicycleFileError, ParameterError), match=re.escape(message)):
        bicycles.load(str(path))
