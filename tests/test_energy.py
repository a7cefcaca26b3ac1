"""Check 3: coasting conserves energy; the holonomic constraints hold."""
import numpy as np

from bikesim.physics import core
from bikesim.physics.model import Inputs


def coast(model, seconds=10.0, dt=1e-3, **initial):
    st = model.state(**initial)
    n = int(round(seconds / dt))
    u = np.tile(Inputs().as_array(), (n, 1))
    states, outs, done = model.simulate(st, u, dt)
    assert done == n, outs[done, core.OUT_STATUS]
    return states, outs


def test_energy_conserved_while_coasting(model):
    # a lean/steer perturbation at 4.5 m/s: the bicycle weaves, leans and
    # turns while the speed changes freely
    states, outs = coast(model, speed=4.5, lean=0.05, lean_rate=0.4,
                         steer_rate=-0.3)
    energy = outs[:, core.OUT_ENERGY]
    drift = np.abs(energy - energy[0]).max() / energy[0]
    assert drift < 1e-7, drift
    # the run really exchanged kinetic and potential energy
    kinetic = outs[:, core.OUT_KINETIC]
    assert kinetic.max() - kinetic.min() > 1e-3 * energy[0] / 100
    assert np.abs(states[:, core.LEAN]).max() > 0.05


def test_holonomic_residual_below_1e12_every_step(model):
    # released at 17 degrees of lean: it swings up to 30 degrees of lean
    # and 12 of steer into a steady turn, both wheels loaded throughout
    states, outs = coast(model, seconds=5.0, speed=5.0, lean=0.3)
    assert np.abs(states[:, core.LEAN]).max() > 0.5
    assert np.abs(states[:, core.STEER]).max() > 0.2
    assert outs[:, core.OUT_FRONT_NORMAL].min() > 0
    assert np.abs(outs[:, core.OUT_RESIDUAL_HEIGHT]).max() < 1e-12
    assert np.abs(outs[:, core.OUT_RESIDUAL_LOWEST]).max() < 1e-12


def test_energy_changes_under_drive_torque(model):
    """The energy check is not vacuous: pedalling adds energy."""
    st = model.state(speed=5.0)
    n = 1000
    u = np.tile(Inputs(drive_torque=20.0).as_array(), (n, 1))
    _, outs, done = model.simulate(st, u, 1e-3)
    assert done == n
    gained = outs[-1, core.OUT_ENERGY] - outs[0, core.OUT_ENERGY]
    # work = torque x wheel angle turned (5 m/s / 0.3 m for ~1 s)
    assert 0.9 * 20 * 16.6 < gained < 1.1 * 20 * 17.2


def test_ab4_restarts_on_mode_change_and_matches_rk4():
    """With steady inputs the multistep integrator follows RK4 closely,
    through mode switches (each restarts its history). (With inputs that
    change every step they differ at O(dt): RK4 holds each sample over its
    stages, AB4 effectively interpolates between samples.)"""
    from bikesim.physics.model import Model
    dt = 1e-3
    results = []
    for name in ("rk4", "ab4"):
        m = Model(integrator=name)
        st = m.state(speed=5.0, lean_rate=0.3)
        data = m.new_data()             # one run: the history goes on
        u = Inputs(steer_torque=0.2)
        trace = []
        for k in range(3000):
            if k == 1000:
                u = u.holding(st, m, steer_mode="angle", speed_mode="imposed")
            elif 1000 < k < 1100:
                u = u.holding(st, m)    # steer on at constant rate
            elif k == 1100:
                u = u.holding(st, m, steer_mode="torque", speed_mode="free")
            m.step(st, u, dt, data)
            trace.append(st.vector.copy())
        results.append(np.array(trace))
    diff = np.abs(results[0] - results[1]).max()
    assert 0.0 < diff < 1e-7, diff


def test_unknown_integrator_is_rejected():
    import pytest

    from bikesim.physics.model import Model
    with pytest.raises(ValueError, match="integrator"):
        Model(integrator="euler")
