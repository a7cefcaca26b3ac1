"""Rolling resistance at the dynamic normal forces on flat ground (issue
22: "acting against each wheel's rolling in proportion to its normal
force"): the hot path (generated reduced terms, rolling_flat) against the
outputs' path (the multipliers, solved on their own in full_equations),
and the normal forces under hard braking against a moment balance about
the rear contact written from the benchmark parameters."""

import numpy as np
import pytest

from bikesim.physics import core
from bikesim.physics.model import Inputs, Model
from bikesim.physics.parameters import ModelParameters
from bikesim.physics.resistance import Resistance, static_normal_forces
from bikesim.physics.rolling import dense_reference, normal_forces
from bikesim.physics.rolling import rolling_gain
from bikesim._data.generated_eom.whipple import reduced_rolling

CRR_REAR, CRR_FRONT = 0.004, 0.006


def _model(crr_rear=CRR_REAR, crr_front=CRR_FRONT, CdA=0.5):
    return Model(ModelParameters(resistance=Resistance(
        CdA=CdA, CdA_side=1.0, Crr_rear=crr_rear, Crr_front=crr_front)))


def _random_states(model, rng, n):
    for _ in range(n):
        st = model.state(speed=rng.uniform(0.2, 9), lean=rng.uniform(-0.4, 0.4),
                         steer=rng.uniform(-0.5, 0.5), lean_rate=rng.uniform(-1, 1),
                         steer_rate=rng.uniform(-1, 1), yaw=rng.uniform(-3, 3),
                         upper_lean=rng.uniform(-0.1, 0.1))
        u = Inputs(drive_power=rng.uniform(50, 400), brake_front=rng.uniform(20, 60),
                   wind_speed=rng.uniform(0, 6), wind_direction=rng.uniform(-3, 3),
                   steer_torque=rng.uniform(-2, 2), upper_lean_accel=rng.uniform(-1, 1))
        y = st.vector.copy()
        yield y, u.as_array()


def _both_paths(model, y, u, work):
    core.project(y, model.par, work)
    fast = np.zeros(core.N_STATE)
    assert core.rhs(y, u, model.par, fast, work.trig, work.wi, work.loads,
                    work.red) == core.STATUS_OK
    full, out = np.zeros(core.N_STATE), np.zeros(core.N_OUT)
    core.contact(work.q, model.par, work.c)
    assert core.full_rhs(y, u, model.par, full, out, True, work) == core.STATUS_OK
    return fast, full, out


def test_hot_path_equals_the_full_equations_braking_and_pedalling():
    """Crr 0.004 rear, 0.006 front, the front brake hard and pedalling: the
    reduced path's derivatives equal the full equations' (which couple the
    rolling couples by their own solve) to 1e-12, and the couples at the
    dynamic loads change them by far more than that (against the same
    bicycle without rolling resistance)."""
    rng = np.random.default_rng(2022)
    model, bare = _model(), _model(0.0, 0.0)
    work = core.make_work()
    worst = change = 0.0
    for y, u in _random_states(model, rng, 25):
        fast, full, _ = _both_paths(model, y.copy(), u, work)
        worst = max(worst, np.abs(fast - full).max())
        _, other, _ = _both_paths(bare, y.copy(), u, work)
        change = max(change, np.abs(full - other).max())
    assert worst < 1e-12
    assert change > 1e-3


def test_reduced_normal_forces_equal_the_multipliers():
    """normal_forces() on the generated terms (N = Nrow a + N0 + Ng C at
    the rhs' accelerations) equals the outputs' normal forces (from the
    multipliers) to 1e-10 N; the rank-two update's accelerations equal one
    dense coupled solve's."""
    rng = np.random.default_rng(7)
    model = _model()
    par = model.par
    work = core.make_work()
    red = np.zeros(core.N_RED)
    for y, u in _random_states(model, rng, 15):
        fast, _, out = _both_paths(model, y, u, work)
        reduced_rolling(work.trig, work.wi, work.loads, par, red)
        k_rear = rolling_gain(par[core.P_ROLLING_REAR], y[core.REAR_WHEEL_RATE])
        k_front = rolling_gain(par[core.P_ROLLING_FRONT], red[21])
        G, Nrow = red[24:32].reshape(4, 2), red[32:40].reshape(2, 4)
        N0, Ng = red[40:42], red[42:46].reshape(2, 2)
        acc = fast[[core.LEAN_RATE, core.STEER_RATE, core.REAR_WHEEL_RATE,
                    core.UPPER_LEAN_RATE]]
        N = np.zeros(2)
        normal_forces(Nrow, N0, Ng, k_rear, k_front, acc, N)
        assert N == pytest.approx([out[core.OUT_REAR_NORMAL], out[core.OUT_FRONT_NORMAL]],
                                  abs=1e-10)
        # one dense solve of (a, N) together, the upper lean's row replaced
        # by its imposed acceleration
        M4 = np.zeros((4, 4))
        M4[np.triu_indices(4)] = np.append(red[:9], 0.0)
        M4 = M4 + np.triu(M4, 1).T
        M4[3] = [0.0, 0.0, 0.0, 1.0]
        F4 = np.append(red[10:13], acc[3])
        G_free = G.copy()
        G_free[3] = 0.0
        a, N_dense = dense_reference(M4, F4, G_free, Nrow, N0, Ng, k_rear, k_front)
        assert a == pytest.approx(acc, rel=1e-10, abs=1e-10)
        assert N_dense == pytest.approx(N, rel=1e-12)


def _moment_balance_front_normal(model, dy, c_rear, c_front):
    """Upright and straight on flat ground (every body accelerating
    forward at a = rR rear_wheel'', the wheels spinning up at a / r): the
    moments about the rear contact, nose-up positive, of the front normal
    force (arm w), gravity, the rolling couples (against each wheel's
    forward spin) and the inertia (the mass centres' heights, the wheels'
    spin inertia). The rolling couples work against the wheels' spin, so
    they tip the bicycle nose-up: N_f w = sum m g x - sum m a h - IRyy
    a / rR - IFyy a / rF - C_r - C_f."""
    b = model.params.bicycle
    a = b.rR * dy[core.REAR_WHEEL_RATE]
    mgx = b.g * (b.mB * b.xB + b.mH * b.xH + b.mF * b.w)
    mh = b.mR * b.rR - b.mB * b.zB - b.mH * b.zH + b.mF * b.rF
    return (mgx - a * mh - b.IRyy * a / b.rR - b.IFyy * a / b.rF
            - c_rear - c_front) / b.w


def test_hard_front_braking_moves_the_load_and_its_rolling_couple_forward():
    """Braking the front wheel hard upright at 6 m/s: the front normal
    force (the outputs') is the moment balance's to 1e-9 relative, well
    above its static share; the front rolling couple is arm * N_front at
    that dynamic load, and so is the rear's (less load)."""
    model = _model(CdA=0.0)
    work = core.make_work()
    static_rear, static_front = static_normal_forces(model.params.bicycle)
    y = model.state(speed=6.0).vector.copy()
    u = Inputs(brake_front=120.0).as_array()
    fast, full, out = _both_paths(model, y, u, work)
    c_rear, c_front = work.rolling[20], work.rolling[21]
    n_rear, n_front = out[core.OUT_REAR_NORMAL], out[core.OUT_FRONT_NORMAL]
    assert n_front == pytest.approx(_moment_balance_front_normal(model, full, c_rear, c_front),
                                    rel=1e-9)
    assert n_front > 1.3 * static_front and n_rear < 0.8 * static_rear
    b = model.params.bicycle
    assert n_rear + n_front == pytest.approx(
        (b.mR + b.mB + b.mH + b.mF) * b.g, rel=1e-12)
    assert c_front == pytest.approx(CRR_FRONT * b.rF * n_front, rel=1e-12)
    assert c_rear == pytest.approx(CRR_REAR * b.rR * n_rear, rel=1e-12)
    assert c_front > CRR_FRONT * b.rF * static_front * 1.3
    # and the hot path decelerates as the full equations do
    assert fast == pytest.approx(full, rel=1e-12, abs=1e-12)


def test_stopped_bicycle_has_no_rolling_couple():
    """At rest the fade takes the couples to zero: no creep, and the
    normal forces are the static ones."""
    model = _model()
    work = core.make_work()
    y = model.state(speed=0.0).vector.copy()
    fast, full, out = _both_paths(model, y, Inputs().as_array(), work)
    assert work.rolling[20] == 0.0 and work.rolling[21] == 0.0
    assert fast[core.REAR_WHEEL_RATE] == 0.0
    assert out[core.OUT_FRONT_NORMAL] == pytest.approx(
        static_normal_forces(model.params.bicycle)[1], rel=1e-12)
