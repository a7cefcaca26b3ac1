"""The model's constants apart from a run's data (RunData): a run goes on
exactly where it left off, a reset starts it afresh, and evaluating a
state touches no run."""

import numpy as np
import pytest

from bikesim.loop import config
from bikesim.loop.engine import Engine, ZeroSource
from bikesim.physics import core
from bikesim.physics.model import Inputs, Model, RunData


def _inputs(n, torque=0.1):
    return np.tile(Inputs(steer_torque=torque).as_array(), (n, 1))


@pytest.mark.parametrize("integrator", ["rk4", "ab4"])
def test_a_run_in_two_calls_is_the_run_in_one(integrator):
    model = Model(integrator=integrator)
    start = model.state(speed=5.0, lean_rate=0.3)
    whole, _, _ = model.simulate(start.copy(), _inputs(300), 1e-3)
    st, data = start.copy(), model.new_data()
    first, _, _ = model.simulate(st, _inputs(100), 1e-3, data=data)
    assert data.continues
    second, _, _ = model.simulate(st, _inputs(200), 1e-3, data=data)
    np.testing.assert_array_equal(np.vstack([first[:100], second]), whole)


def test_a_reset_starts_the_history_afresh():
    """AB4 goes on with its history; after reset() it starts again with
    RK4 steps, so the run parts from the continued one."""
    model = Model(integrator="ab4")
    st = model.state(speed=5.0, lean_rate=0.3)
    data = model.new_data()
    model.simulate(st, _inputs(100), 1e-3, data=data)
    again, again_too = st.copy(), st.copy()
    went_on, _, _ = model.simulate(st, _inputs(50), 1e-3, data=data)
    data.reset()
    assert not data.continues
    restarted, _, _ = model.simulate(again, _inputs(50), 1e-3, data=data)
    from_fresh, _, _ = model.simulate(again_too, _inputs(50), 1e-3, data=RunData())
    assert not np.array_equal(went_on, restarted)
    np.testing.assert_array_equal(restarted, from_fresh)


def test_outputs_at_leaves_every_run_as_it_was():
    model = Model(integrator="ab4")
    start = model.state(speed=5.0, lean_rate=0.3)
    plain, _, _ = model.simulate(start.copy(), _inputs(200), 1e-3)
    st, data = start.copy(), model.new_data()
    first, _, _ = model.simulate(st, _inputs(100), 1e-3, data=data)
    out = model.outputs_at(st.vector, _inputs(1)[0])
    assert np.isfinite(out[core.OUT_REAR_NORMAL]) and data.continues
    model.evaluate(st)
    second, _, _ = model.simulate(st, _inputs(100), 1e-3, data=data)
    np.testing.assert_array_equal(np.vstack([first[:100], second]), plain)


def test_a_failed_step_resets_the_data():
    model = Model()
    st = model.state(speed=5.0)
    data = model.new_data()
    model.simulate(st, _inputs(10), 1e-3, data=data)
    bad = _inputs(5)
    bad[2, core.IN_STEER_TORQUE] = np.inf
    _, _, done = model.simulate(st, bad, 1e-3, data=data)
    assert done == 2 and not data.continues


def test_setting_the_engines_state_starts_its_run_afresh():
    cfg = config.load()
    eng = Engine(Model(), cfg, ZeroSource())
    eng.advance(20)
    assert eng.data.continues
    eng.state = eng.state.copy()
    assert not eng.data.continues
    eng.advance(5)
    assert eng.data.continues
    eng.reset()
    assert not eng.data.continues


def test_the_model_holds_constants_only():
    model = Model()
    assert not hasattr(model, "_work") and not hasattr(model, "_last")
    assert not model.par.flags.writeable
    m4 = model.reduced_mass_matrix(model.state())
    assert m4.shape == (4, 4) and np.allclose(m4, m4.T)
