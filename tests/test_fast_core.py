"""The fast core keeps its promises: the reduced equations agree with the
full ones, the contact constraints hold to round-off, the rotated sines and
cosines stay exact, outputs appear exactly where they are asked for, AB4 is
fourth order (and restarts at an input jump), events are caught within
1/events.check_rate, and a batch is bit for bit the single runs."""
import pathlib
import tempfile

import numba
import numpy as np
import pytest

from bikesim.loop import config
from bikesim.loop.engine import Engine, Listener
from bikesim.loop.trace import Trace
from bikesim.physics import core
from bikesim.physics.batch import simulate_batch
from bikesim.physics.model import Inputs, Model, ModelParameters
from bikesim.physics.parameters import Bicycle


@pytest.fixture(scope="module")
def model():
    return Model()


def random_states(model, n, seed=1):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        state = model.state(
            speed=rng.uniform(-3, 8), lean=rng.uniform(-0.8, 0.8),
            steer=rng.uniform(-0.8, 0.8), lean_rate=rng.uniform(-2, 2),
            steer_rate=rng.uniform(-3, 3), upper_lean=rng.uniform(-0.3, 0.3),
            upper_lean_rate=rng.uniform(-1, 1))
        u = Inputs(steer_torque=rng.uniform(-5, 5), drive_torque=rng.uniform(-5, 5),
                   brake_front=rng.uniform(0, 3), lateral_force=rng.uniform(-50, 50),
                   handlebar_torque=rng.uniform(-2, 2),
                   roll_torque=rng.uniform(-3, 3)).as_array()
        yield state, u


def test_reduced_equations_agree_with_the_full_ones_at_random_states(model):
    """The hot path (generated straight-line reduced equations) against the
    full path (mass matrix, constraint Jacobian, numeric partitioning)."""
    work = core.make_work()
    trig, wi, loads, red = np.zeros(12), np.zeros(4), np.zeros(core.N_LOADS), np.zeros(core.N_RED)
    worst = 0.0
    for state, u in random_states(model, 200):
        y = state.vector
        fast, full, out = np.zeros(core.N_STATE), np.zeros(core.N_STATE), np.zeros(core.N_OUT)
        assert core.rhs(y, u, model.par, fast, trig, wi, loads, red) == core.STATUS_OK
        assert core.full_rhs(y, u, model.par, full, out, False, work) == core.STATUS_OK
        scale = max(1.0, float(np.abs(full).max()))
        worst = max(worst, float(np.abs(fast - full).max()) / scale)
    assert worst < 1e-12, worst


def test_constraints_hold_to_round_off_after_state_and_after_steps(model):
    for state, u in random_states(model, 30, seed=2):
        out = model.outputs_at(state.vector, u)
        assert abs(out[core.OUT_RESIDUAL_HEIGHT]) < 1e-15
        assert abs(out[core.OUT_RESIDUAL_LOWEST]) < 1e-15
        u_held = np.tile(Inputs().as_array(), (200, 1))
        states, _, done = model.simulate(state, u_held, 1e-3)
        if done < 200:        # a random state may fall or fold: not this test
            continue
        final = model.outputs_at(states[-1], u_held[-1])
        assert abs(final[core.OUT_RESIDUAL_HEIGHT]) < 1e-15
        assert abs(final[core.OUT_RESIDUAL_LOWEST]) < 1e-15


def test_a_rotation_is_the_sine_and_cosine_of_the_sum_to_round_off():
    """trig.rotate's series (products with the coefficients) and its
    fallback above SMALL_SHIFT: sin and cos of a + d to within a couple
    of units in the last place, for shifts from round-off to a radian."""
    from bikesim.physics.trig import SMALL_SHIFT, rotate
    rng = np.random.default_rng(11)
    worst = 0.0
    for a in rng.uniform(-np.pi, np.pi, 40):
        for d in np.concatenate([[0.0, 1e-300, SMALL_SHIFT * (1 - 1e-12), SMALL_SHIFT],
                                 rng.uniform(-1, 1, 20) * 10.0 ** rng.uniform(-12, 0, 20)]):
            s, c = rotate(np.sin(a), np.cos(a), d)
            worst = max(worst, abs(s - np.sin(a + d)), abs(c - np.cos(a + d)))
    assert worst < 6e-16


def test_rotated_sines_and_cosines_stay_those_of_the_state(model):
    """Between refreshes the step's trig is rotated, not recomputed: after
    TRIG_REFRESH - 1 steps of a lively ride it must still be sin and cos of
    the state to round-off."""
    y = model.state(speed=4.0, lean_rate=1.0, steer_rate=2.0, upper_lean_rate=0.5).vector
    work = core.make_work()
    out = np.zeros(core.N_OUT)
    u = Inputs(steer_torque=0.3).as_array()
    for k in range(5 * core.TRIG_REFRESH - 1):
        assert core.step(y, u, model.par, 1e-3, out, work, core.RK4, False) == core.STATUS_OK
    fresh = np.zeros(12)
    core.fill_trig(y, fresh)
    assert np.abs(work.trig_start - fresh).max() < 1e-14


def test_outputs_only_where_asked(model):
    state = model.state(speed=5.0, lean_rate=0.3)
    u = np.tile(Inputs(steer_torque=0.1).as_array(), (50, 1))
    _, every_step, _ = Model().simulate(state.copy(), u, 1e-3)
    _, sampled, done = Model().simulate(state.copy(), u, 1e-3, output_every=10, phase=3)
    assert done == 50
    asked = (3 + np.arange(50)) % 10 == 0
    assert np.isnan(sampled[:50][~asked, core.OUT_REAR_NORMAL]).all()
    # where asked, the same numbers as when every step has them
    np.testing.assert_array_equal(sampled[:50][asked], every_step[:50][asked])
    assert np.isfinite(sampled[:50][:, core.OUT_STATUS]).all()


def ride(model, integrator, dt, seconds=4.0, pulse=True):
    n = int(round(seconds / dt))
    u = np.zeros((n, core.N_INPUT))
    t = dt * np.arange(n)
    if pulse:
        u[:, core.IN_STEER_TORQUE] = np.where((t >= 1.0) & (t < 1.5), 0.5, 0.0)
    states, _, done = Model(model.params, integrator=integrator).simulate(
        model.state(speed=5.0, lean_rate=0.4), u, dt)
    assert done == n
    return states[:: int(round(0.01 / dt))]


@pytest.mark.parametrize("integrator", ["rk4", "ab4"])
def test_integrators_are_fourth_order_across_an_input_jump(model, integrator):
    """A steer-torque step: RK4 is exact about it (inputs are held between
    steps); AB4 restarts its history there, so it stays fourth order (with
    history across the jump the error would be first order, ~1e-4 rad)."""
    ref = ride(model, "rk4", 1e-4)
    errors = []
    for dt in (2e-3, 1e-3):
        states = ride(model, integrator, dt)
        cols = [core.LEAN, core.STEER, core.YAW]
        errors.append(np.abs(states[:, cols] - ref[: len(states), cols]).max())
    assert errors[1] < 1e-9
    assert 10.0 < errors[0] / errors[1] < 24.0, errors     # 2^4 = 16


def test_ab4_costs_one_rhs_on_held_inputs(model):
    """AB4 keeps its history while inputs are held (it would be no faster
    than RK4 otherwise): after three RK4 starting steps, the state
    continues from AB4, which differs from RK4's."""
    u = np.tile(Inputs().as_array(), (20, 1))
    state = model.state(speed=5.0, lean_rate=0.4)
    rk, _, _ = Model(model.params, integrator="rk4").simulate(state.copy(), u, 1e-3)
    ab, _, _ = Model(model.params, integrator="ab4").simulate(state.copy(), u, 1e-3)
    np.testing.assert_array_equal(rk[:4], ab[:4])
    assert not np.array_equal(rk[5], ab[5])


class Lifts(Listener):
    def __init__(self):
        self.times = []

    def on_event(self, event):
        if event.kind == "lift_off":
            self.times.append(event.time)


def lift_off_time(sets):
    trace = pathlib.Path(tempfile.mkdtemp()) / "brake.csv"
    trace.write_text("time,brake_front:hold\n0,0\n0.1,900\n0.4,900\n")
    cfg = config.load(sets=["initial.speed=8.0", "events.lift_off_time=1.0"] + sets)
    lifts = Lifts()
    Engine(Model(), cfg, Trace.load(trace), [lifts]).run(0.4)
    assert lifts.times
    return lifts.times[0]


def test_lift_off_is_caught_within_one_check_interval():
    """Outputs are computed only at log rows and event checks: a lift-off
    is still seen within 1/events.check_rate of the step it starts on."""
    exact = lift_off_time(["events.check_rate=1000", "log.rate=10"])
    for rate in (500.0, 100.0):
        seen = lift_off_time([f"events.check_rate={rate}", "log.rate=10"])
        assert exact <= seen < exact + 1.0 / rate + 1e-9


def test_batch_is_bit_for_bit_the_single_runs():
    bikes = [Bicycle(), Bicycle(c=0.05, w=1.1), Bicycle(lam=np.pi / 9, mB=90.0)]
    models = [Model(ModelParameters(bicycle=b)) for b in bikes]
    starts = [m.state(speed=3.0 + k, lean_rate=0.2 * (k + 1)) for k, m in enumerate(models)]
    y0 = np.array([s.vector for s in starts])
    u = np.zeros((len(models), core.N_INPUT))
    u[:, core.IN_STEER_TORQUE] = [0.1, -0.2, 0.05]
    pars = np.array([m.par for m in models])
    results = []
    for threads in (1, numba.config.NUMBA_NUM_THREADS):
        numba.set_num_threads(threads)
        ys = y0.copy()
        outs, status, done, record = simulate_batch(ys, u, pars, 1e-3, 300, record_every=50)
        results.append((ys, outs))
        assert (status == core.STATUS_OK).all() and (done == 300).all()
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    np.testing.assert_array_equal(results[0][0], results[1][0])
    for k, m in enumerate(models):
        states, _, _ = m.simulate(starts[k].copy(), np.tile(u[k], (300, 1)), 1e-3)
        np.testing.assert_array_equal(results[0][0][k], states[-1])
        np.testing.assert_array_equal(record[k], states[::50])
        physics = np.arange(core.N_OUT) != core.OUT_NEWTON_ITERATIONS
        np.testing.assert_array_equal(results[0][1][k][physics],
                                      m.outputs_at(states[-1], u[k])[physics])


def test_batch_rejects_inputs_of_the_wrong_shape(model):
    with pytest.raises(ValueError, match="expected"):
        simulate_batch(model.state(speed=4.0).vector[None], np.zeros((2, 3)), model.par,
                       1e-3, 10)


def test_a_changed_source_empties_the_cache_of_the_files_that_inline_it(tmp_path, monkeypatch):
    """numba checks a cached function only against its own file: when a
    file it inlines from changes, jitcache must drop the cache."""
    from bikesim import jitcache
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    src = tmp_path / "pkg"
    (src / "__pycache__").mkdir(parents=True)
    (src / "core.py").write_text("@njit\ndef f(): return 1\n")
    (src / "batch.py").write_text("@njit\ndef g(): return f()\n")
    (src / "plain.py").write_text("def h(): return 2\n")

    def cached():
        for name in ("batch.g-2.py311.nbi", "batch.g-2.py311.1.nbc"):
            (src / "__pycache__" / name).write_bytes(b"machine code")
    cached()
    assert jitcache.drop_stale([src]) == 2            # no digest yet: unknown age
    cached()
    assert jitcache.drop_stale([src]) == 0            # nothing changed: kept
    (src / "plain.py").write_text("def h(): return 3\n")
    assert jitcache.drop_stale([src]) == 0            # no numba in it
    (src / "core.py").write_text("@njit\ndef f(): return 4\n")
    assert jitcache.drop_stale([src]) == 2            # the inlined file changed
    assert not list((src / "__pycache__").glob("*.nb?"))
