"""The rider controllers on the nonlinear model: balance (LQR), turning on
command, path following with preview, holding a speed, a human-like rider;
each target of the issue asserted as a number."""
import dataclasses
import math
import pathlib

import numpy as np
import pytest

from bikesim.cli import main
from bikesim.loop import config
from bikesim.loop.engine import Engine, Listener, ZeroSource
from bikesim.loop.trace import Trace
from bikesim.physics import bicycles, core
from bikesim.physics.closed_form import canonical_matrices as closed_form
from bikesim.physics.model import Model
from bikesim.rider.design import Tuning, design
from bikesim.rider.rider import from_config
from bikesim.world import path as world_path
from bikesim.world import shapes

ROOT = pathlib.Path(__file__).resolve().parents[1]


class Recorder(Listener):
    def __init__(self):
        self.batches, self.events = [], []

    def on_batch(self, batch):
        self.batches.append(batch)

    def on_event(self, event):
        self.events.append(event)

    def states(self, i):
        return np.concatenate([b.states[:, i] for b in self.batches])

    def outputs(self, i):
        return np.concatenate([b.outputs[:, i] for b in self.batches])

    @property
    def output_times(self):
        """The times of the steps that have outputs."""
        return np.concatenate([b.times[b.output_steps] for b in self.batches])

    def extra(self, name):
        return np.concatenate([b.extras[name] for b in self.batches])

    @property
    def times(self):
        return np.concatenate([b.times for b in self.batches])


MODELS = {}


def _model(bike="benchmark"):
    if bike not in MODELS:
        MODELS[bike] = Model(bicycles.load(bike))
    return MODELS[bike]


def ride(mode="balance", speed=5.0, bike="benchmark", source=None, seconds=10.0,
         sets=(), path=None):
    cfg = config.load(sets=[f"initial.speed={speed}", *sets])
    model = _model(bike)
    if path is not None:
        cfg["initial"]["x"], cfg["initial"]["y"], cfg["initial"]["heading"] = path.start
    rider = from_config(model, cfg, mode, path)
    rec = Recorder()
    engine = Engine(model, cfg, source or ZeroSource(), [rec], rider=rider)
    result = engine.run(seconds)
    return result, rec, engine


def trace(tmp_path, text):
    p = tmp_path / "t.csv"
    p.write_text(text)
    return Trace.load(p)


def test_the_riders_loop_steps_the_model_as_model_simulate_does():
    """Rider.simulate's loop (its own compiled loop around the physics
    step) gives, under the inputs it applied (written back into the input
    rows), Model.simulate's states and outputs bit for bit, for both
    integrators, with a push in the middle."""
    for integrator in ("rk4", "ab4"):
        cfg = config.load(sets=["initial.speed=4.0", f"physics.integrator={integrator}"])
        model = Model(bicycles.load("benchmark"), integrator)
        rider = from_config(model, cfg, "balance", None)
        state = model.state(speed=4.0, lean_rate=0.2)
        inputs = np.zeros((1500, core.N_INPUT))
        inputs[500:700, core.IN_LATERAL_FORCE] = 60.0
        states, outs, done, _ = rider.simulate(model, state.copy(), inputs, 1e-3,
                                               output_every=2)
        assert done == 1500 and np.abs(inputs[:, core.IN_STEER_TORQUE]).max() > 0.1
        again, outs_again, done_again = model.simulate(state.copy(), inputs, 1e-3,
                                                       output_every=2)
        assert done_again == 1500
        np.testing.assert_array_equal(states, again)
        np.testing.assert_array_equal(outs, outs_again)


# --- the gains
def test_gains_from_the_models_linearisation_match_the_closed_form():
    model = _model()
    tuning = Tuning()
    own = design(model, tuning)
    closed = design(model, tuning, matrices=closed_form(model.params.bicycle))
    for name in ("balance", "path", "preview"):
        a, b = getattr(own, name), getattr(closed, name)
        assert np.allclose(a, b, rtol=1e-5, atol=1e-6 * np.abs(b).max()), name


def test_designs_are_kept_on_disk_and_redone_for_another_bicycle(tmp_path, monkeypatch):
    from bikesim.rider import design as d
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setattr(d, "_CACHE", {})
    model, tuning = _model(), Tuning(speed_step=1.0)
    fresh = design(model, tuning, path=False)
    kept = list((tmp_path / "bikesim" / "gains").glob("*.npz"))
    assert len(kept) == 1
    d._CACHE.clear()
    calls = []
    monkeypatch.setattr(d, "balance_gain", lambda *a: calls.append(a))
    again = design(model, tuning, path=False)        # from the file: nothing designed
    assert calls == [] and again.bicycle == fresh.bicycle
    for f in dataclasses.fields(d.Gains):
        assert np.array_equal(np.asarray(getattr(again, f.name)),
                              np.asarray(getattr(fresh, f.name))), f.name
    # a damaged file is designed afresh, as is another bicycle or tuning
    kept[0].write_bytes(b"not a zip")
    d._CACHE.clear()
    design(model, tuning, path=False)
    assert len(calls) == len(fresh.speeds)
    monkeypatch.undo()
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    design(model, Tuning(speed_step=0.5), path=False)
    assert len(list((tmp_path / "bikesim" / "gains").glob("*.npz"))) == 2


def test_the_config_defaults_are_the_tunings_defaults():
    cfg = config.load()
    assert Tuning.from_config(cfg["rider"]) == Tuning()


def test_balance_gains_stabilise_the_linear_model_over_the_table():
    from bikesim.physics.linear import canonical_matrices
    from bikesim.rider.design import _state_space
    model = _model()
    g = design(model, Tuning())
    m = canonical_matrices(model)
    for v, K in zip(g.speeds, g.balance):
        A, B = _state_space(*m, model.params.bicycle.g, v)
        assert np.linalg.eigvals(A - B @ K[None, :]).real.max() < -0.5, v


def test_the_riccati_solution_is_scipys_and_scipy_solves_what_it_cannot():
    import scipy.linalg as sla

    from bikesim.physics.linear import canonical_matrices
    from bikesim.rider.design import _state_space, continuous_are
    model, t = _model(), Tuning()
    m = canonical_matrices(model)
    Q = np.diag([t.q_lean, t.q_steer, t.q_lean_rate, t.q_steer_rate])
    R = np.array([[t.r_torque]])
    for v in np.arange(0.5, 12.0, 0.5):
        A, B = _state_space(*m, model.params.bicycle.g, v)
        expected = sla.solve_continuous_are(A, B, Q, R)
        P = continuous_are(A, B, Q, R)
        assert np.abs(P - expected).max() <= 1e-10 * np.abs(expected).max(), v
    # an unstable mode the input cannot reach: no stable U1, so scipy's
    # answer, which is its refusal
    A, B, Q1, R1 = np.eye(1), np.zeros((1, 1)), np.eye(1), np.eye(1)
    with pytest.raises((np.linalg.LinAlgError, ValueError)):
        sla.solve_continuous_are(A, B, Q1, R1)
    with pytest.raises((np.linalg.LinAlgError, ValueError)):
        continuous_are(A, B, Q1, R1)


# --- balance
@pytest.mark.parametrize("speed", [1.5, 2.0, 3.0, 5.0, 8.0, 12.0])
def test_balance_keeps_the_benchmark_upright_hands_on(speed):
    result, rec, _ = ride(speed=speed, sets=["initial.lean=0.05"])
    assert result.stopped is None
    lean = rec.states(core.LEAN)
    assert abs(lean[-1]) < math.radians(0.1)
    assert abs(rec.outputs(core.OUT_STEER_TORQUE)).max() <= 30.0 + 1e-9


@pytest.mark.parametrize("bike, push", [("benchmark", 100.0), ("city", 100.0),
                                        ("two_mass_skate", 14.0)])
@pytest.mark.parametrize("speed", [2.0, 3.0, 5.0, 8.0])
def test_balance_recovers_from_a_push(bike, push, speed):
    # 100 N for 0.2 s; the two-mass skate (13 kg) gets the same push for its
    # weight (14 N): 100 N would lift its rear wheel whatever the steering
    result, rec, _ = ride(speed=speed, bike=bike, source=ZeroSource(push, 1.0, 0.2))
    assert result.stopped is None, [str(e) for e in rec.events]
    lean, t = rec.states(core.LEAN), rec.times
    assert np.abs(lean).max() < math.radians(5.0)
    assert np.abs(lean[t > 6.0]).max() < math.radians(0.2)      # recovered


def test_below_1_5_m_s_it_holds_down_to_0_4_m_s_then_loses_a_wheel():
    for speed in (0.4, 0.75, 1.0, 1.25):
        result, _, _ = ride(speed=speed, source=ZeroSource(100.0, 1.0, 0.2))
        assert result.stopped is None, speed
    # slower, the steering it takes lifts a wheel (and the speed loop's
    # braking with it): the ride ends in a fall, not in a solver failure
    for speed in (0.1, 0.25):
        result, rec, _ = ride(speed=speed, source=ZeroSource(100.0, 1.0, 0.2))
        fall = [e for e in rec.events if e.kind == "fall"]
        assert result.stopped == "fall" and "wheel stayed off the ground" in fall[0].message


def test_a_target_lean_is_held(tmp_path):
    result, rec, _ = ride(speed=5.0, source=trace(
        tmp_path, "time,target_lean:hold\n0,0\n1,0.15\n8,0.15\n"), seconds=8)
    lean, t = rec.states(core.LEAN), rec.times
    assert np.abs(lean[t > 5] - 0.15).max() < math.radians(0.5)


# --- turning on command
@pytest.mark.parametrize("speed", [3.0, 5.0, 8.0])
def test_heading_turns_90_degrees_on_command_and_settles(tmp_path, speed):
    src = trace(tmp_path, "time,target_heading:hold\n0,0\n1,1.5707963\n14,1.5707963\n")
    result, rec, _ = ride("heading", speed, source=src, seconds=14)
    assert result.stopped is None
    yaw, steer, t = rec.states(core.YAW), rec.states(core.STEER), rec.times
    assert np.abs(yaw[t > 10] - math.pi / 2).max() < math.radians(2.0)    # settled
    assert yaw.max() - math.pi / 2 < math.radians(5.0)                     # no big overshoot
    # the countersteer comes out by itself: to turn right it steers left first
    moved = steer[(t > 1.0) & (np.abs(steer) > 1e-3)]
    assert moved[0] < 0 and steer.max() > 0


def test_heading_holds_the_start_heading_against_a_push():
    result, rec, _ = ride("heading", 4.0, source=ZeroSource(100.0, 1.0, 0.2),
                          sets=["initial.heading=0.5"], seconds=15)
    yaw = rec.states(core.YAW)
    assert abs(yaw[-1] - 0.5) < math.radians(1.0)


# --- path following
@pytest.mark.parametrize("speed", [3.0, 5.0, 8.0])
def test_a_lane_change_is_followed_within_the_targets(speed):
    path = world_path.load("lane_change")
    result, rec, engine = ride("path", speed, path=path, seconds=path.length / speed + 5)
    assert result.stopped is None and engine.finished
    error = rec.extra("path_error")
    assert np.abs(error).max() <= 0.25
    assert math.sqrt(np.mean(error ** 2)) <= 0.08
    assert rec.extra("path_progress")[-1] == pytest.approx(path.length, abs=0.2)
    # to go right, it first steers left (at 3 m/s by a tenth of a milliradian)
    steer = rec.states(core.STEER)
    active = steer[np.abs(steer) > 1e-4]
    assert active[0] < 0 and steer.max() > 0


def test_a_10_m_circle_at_4_m_s_is_followed_within_5_cm():
    result, rec, _ = ride("path", 4.0, path=world_path.load("circle_10m"), seconds=30)
    assert result.stopped is None
    error, t = rec.extra("path_error"), rec.times
    assert np.abs(error[t > 10]).max() <= 0.05


def test_the_slalom_at_5_m_s_passes_every_gate():
    path = world_path.load("slalom")
    result, rec, _ = ride("path", 5.0, path=path, seconds=path.length / 5 + 5)
    assert result.stopped is None
    x, y = rec.states(core.X), rec.states(core.Y)
    for gx, gy in shapes.gate_positions():
        assert abs(np.interp(gx, x, y) - gy) < 0.1, (gx, gy)


@pytest.mark.parametrize("radius, speed", [(6.0, 4.2), (8.4, 5.0)])
def test_tight_turns_up_to_3_m_s2_are_followed_without_a_fall(radius, speed):
    assert speed ** 2 / radius <= 3.0
    path = world_path.Path.from_points(np.vstack([
        np.column_stack([np.arange(-10.0, 0.0, 0.5), np.zeros(20)]),
        np.column_stack([radius * np.sin(a := np.linspace(0, 1.5 * math.pi, 200)),
                         radius * (1 - np.cos(a))])]))
    result, rec, _ = ride("path", speed, path=path, seconds=path.length / speed)
    assert result.stopped is None, [str(e) for e in rec.events]
    assert np.abs(rec.extra("path_error")).max() < 0.25


def test_the_figure_eight_at_5_m_s():
    result, rec, _ = ride("path", 5.0, path=world_path.load("figure_eight"), seconds=40)
    assert result.stopped is None
    assert np.abs(rec.extra("path_error")).max() < 0.15


def test_the_path_error_is_signed_positive_right_of_the_path():
    path = world_path.load("lane_change")
    cfg_sets = ["initial.y=0.5"]
    result, rec, _ = ride("path", 5.0, path=path, seconds=1.0, sets=cfg_sets)
    # ride() puts the start on the path; move it 0.5 m right by hand
    cfg = config.load(sets=["initial.speed=5", "initial.y=0.5"])
    model = _model()
    rider = from_config(model, cfg, "path", path)
    rec = Recorder()
    Engine(model, cfg, ZeroSource(), [rec], rider=rider).run(0.5)
    assert rec.extra("path_error")[0] == pytest.approx(0.5, abs=1e-3)


@pytest.mark.parametrize("bike", ["city", "two_mass_skate"])
def test_paths_on_every_shipped_bicycle(bike):
    path = world_path.load("lane_change")
    result, rec, _ = ride("path", 4.0, bike=bike, path=path, seconds=path.length / 4 + 2)
    assert result.stopped is None
    assert np.abs(rec.extra("path_error")).max() <= 0.25


# --- speed
def test_a_target_speed_is_held_within_5_cm_s_after_3_s(tmp_path):
    src = trace(tmp_path, "time,target_speed:hold\n0,4\n1,6\n8,6\n8.01,3\n14,3\n")
    result, rec, _ = ride("balance", 4.0, source=src, seconds=14)
    v, t = rec.outputs(core.OUT_SPEED), rec.output_times
    assert np.abs(v[(t >= 4.0) & (t < 8.0)] - 6.0).max() < 0.05
    assert np.abs(v[t >= 11.01] - 3.0).max() < 0.05
    assert np.abs(rec.states(core.LEAN)).max() < math.radians(0.5)   # balance untouched


# --- a human-like rider
def _stable_speeds(delay):
    ok = []
    for speed in (1.0, 2.0, 3.0, 5.0, 8.0, 12.0):
        result, _, _ = ride(speed=speed, source=ZeroSource(50.0, 1.0, 0.2), sets=[
            f"rider.reaction_delay={delay}", "rider.neuromuscular_lag=0.05",
            "rider.r_torque=10"])
        if result.stopped is None:
            ok.append(speed)
    return ok


def test_a_longer_reaction_delay_shrinks_the_stable_speed_range():
    none, short, long = _stable_speeds(0.0), _stable_speeds(0.1), _stable_speeds(0.2)
    assert none == [1.0, 2.0, 3.0, 5.0, 8.0, 12.0]
    assert min(short) > min(none) and min(long) > min(short)
    assert set(long) <= set(short) <= set(none) and 12.0 in long


# --- on the command line
def test_run_rides_a_path_file_and_logs_the_riders_columns(tmp_path, capsys):
    import csv
    out = tmp_path / "lc.csv"
    assert main(["run", "--path", "lane_change", "--speed", "5", "--out", str(out),
                 "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "max |error|" in printed and "to the end of the path" in printed
    rows = list(csv.DictReader(line for line in open(out) if not line.startswith("#")))
    for name in ("path_error", "path_progress", "target_lean", "target_speed"):
        assert name in rows[0]
    assert float(rows[-1]["path_progress"]) > 84.0
    assert float(rows[-1]["y"]) == pytest.approx(3.0, abs=0.05)


def test_run_adds_a_rider_to_a_trace(tmp_path, capsys):
    t = tmp_path / "turn.csv"
    t.write_text("time,target_heading:hold,lateral_force:hold\n0,0,0\n1,-0.8,0\n"
                 "4,-0.8,80\n4.2,-0.8,0\n10,-0.8,0\n")
    out = tmp_path / "o.csv"
    assert main(["run", str(t), "--rider", "heading", "--out", str(out),
                 "--no-progress"]) == 0
    import csv
    rows = list(csv.DictReader(line for line in open(out) if not line.startswith("#")))
    assert float(rows[-1]["yaw"]) == pytest.approx(-0.8, abs=0.03)


def test_ride_headless_with_the_balance_rider_at_2_m_s(capsys):
    assert main(["ride", "--headless", "--rider", "balance", "--speed", "2", "--fast",
                 "--push", "100"]) == 0
    assert "kept up by the balance rider" in capsys.readouterr().out
    assert main(["ride", "--headless", "--speed", "2", "--fast", "--push", "100"]) == 1


@pytest.mark.parametrize("text, naming", [
    ("a,b\n0,0\n", "t.csv:1: header 'a,b': expected x,y"),
    ("x,y\n0,0\n1,nan\n", "t.csv:3: column 'y'"),
    ("x,y\n0,0\n", "1 point(s)"),
    ("x,y\n0,0\n1\n", "t.csv:3: 1 fields"),
    ("", "empty path"),
])
def test_bad_path_files_are_named(tmp_path, capsys, text, naming):
    f = tmp_path / "t.csv"
    f.write_text(text)
    code = main(["run", "--path", str(f), "--speed", "5", "--out", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert code == 2 and naming in err and "Traceback" not in err


def test_a_rider_refuses_a_trace_that_imposes_the_steer(tmp_path, capsys):
    f = tmp_path / "s.csv"
    f.write_text("time,steer_angle\n0,0\n1,0.1\n")
    assert main(["run", str(f), "--rider", "balance", "--out", str(tmp_path / "o.csv")]) == 2
    assert "steer_angle" in capsys.readouterr().err


def test_the_shipped_paths_are_what_the_script_draws():
    for name in shapes.SHAPES:
        committed = (ROOT / "config" / "paths" / f"{name}.csv").read_text()
        assert committed == shapes.csv_text(name), \
            f"config/paths/{name}.csv is stale: run python -m bikesim.world.shapes"


@pytest.mark.parametrize("name", ["lane_change", "balance_slow"])
def test_the_controller_demos_show_their_claim(name, capsys):
    assert main(["demo", name]) == 0
    assert "shown:" in capsys.readouterr().out


def test_a_parameter_change_retunes_the_rider():
    model = _model()
    cfg = config.load()
    rider = from_config(model, cfg, "balance")
    before = rider.gains.balance.copy()
    heavy = dataclasses.replace(model.params, bicycle=dataclasses.replace(
        model.params.bicycle, mH=8.0))
    rider.retune(Model(heavy))
    assert not np.allclose(before, rider.gains.balance)
