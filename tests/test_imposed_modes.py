"""Check 6 and the input modes: imposed steer angle reproduces the free-steer
torque; imposed speed reports its drive torque; switching modes does not
jump."""
import numpy as np
import pytest

from bikesim.physics import core
from bikesim.physics.model import Inputs


def torque_pulse(t):
    """A smooth steer-torque history (N m)."""
    return 1.0 * np.sin(2 * np.pi * 0.8 * t + 0.5) * np.exp(-0.3 * t)


def replay_error(model, dt, seconds=1.0):
    """Max |required - applied| steer torque when the steer of a free-steer
    run is imposed, and the max lean difference."""
    n = int(round(seconds / dt))
    t = np.arange(n) * dt
    free_inputs = np.array([Inputs(steer_torque=tau, speed=5.0,
                                   speed_mode="imposed").as_array()
                            for tau in torque_pulse(t)])
    states, outs, done = model.simulate(model.state(speed=5.0), free_inputs, dt)
    assert done == n
    if seconds > 0.5:
        assert np.abs(states[:, core.STEER]).max() > 0.01   # it steered
    # the command: angle, rate and acceleration sampled at each step's start
    angle_inputs = np.array([
        Inputs(steer_mode="angle", steer_angle=a, steer_rate=r, steer_accel=c,
               speed=5.0, speed_mode="imposed").as_array()
        for a, r, c in zip(states[:-1, core.STEER], states[:-1, core.STEER_RATE],
                           outs[:, core.OUT_STEER_ACCEL])])
    states2, outs2, done2 = model.simulate(model.state(speed=5.0),
                                           angle_inputs, dt)
    assert done2 == n
    err = np.abs(outs2[:, core.OUT_STEER_TORQUE] - torque_pulse(t)).max()
    return err, np.abs(states2[:, core.LEAN] - states[:, core.LEAN]).max()


def test_imposed_steer_angle_gives_back_the_steer_torque(model):
    # Within integration accuracy: commands are sampled once per step (RK4
    # holds the sampled acceleration through its stages: first order in dt;
    # AB4 only uses step-start derivatives: second order), and a
    # steer-locked bicycle amplifies the difference.
    err, lean_err = replay_error(model, 1e-3)
    assert err < 3e-3 * np.abs(torque_pulse(np.arange(0, 1, 1e-3))).max()
    assert lean_err < 2e-4
    # and it is integration error: it shrinks at least in proportion to dt
    err_half, lean_half = replay_error(model, 0.5e-3)
    assert err_half < err / 1.8
    assert lean_half < lean_err / 1.8


def test_imposed_speed_reports_the_drive_torque(model):
    """Holding the speed against the front brake needs a positive drive
    torque; coasting upright at constant speed needs none."""
    st = model.state(speed=5.0)
    _, out, _, _ = model.evaluate(st, Inputs(speed=5.0, speed_mode="imposed"))
    assert abs(out[core.OUT_DRIVE_TORQUE]) < 1e-9
    u = Inputs(speed=5.0, speed_mode="imposed", brake_front=10.0)
    _, out, _, _ = model.evaluate(st, u)
    # the brake torque at the front contact is reacted through the ground:
    # about 10 N m * rR / rF at the rear wheel (plus a pitch-inertia share)
    assert out[core.OUT_DRIVE_TORQUE] == pytest.approx(10.0 * 0.3 / 0.35,
                                                        rel=0.05)


def test_free_speed_drive_torque_accelerates(model):
    st = model.state(speed=5.0)
    dy, out, _, _ = model.evaluate(st, Inputs(drive_torque=30.0))
    # upright: total inertia seen at the rear wheel = m rR^2 + wheel inertias
    m_total = 94.0
    inertia = m_total * 0.3 ** 2 + 0.12 + 0.28 * (0.3 / 0.35) ** 2
    assert dy[core.REAR_WHEEL_RATE] == pytest.approx(30.0 / inertia, rel=1e-9)


def test_mode_switches_do_not_jump(model):
    """Switching with Inputs.holding leaves the state untouched at the
    switch; afterwards the rates change only by what the accelerations give
    over one step."""
    dt = 1e-3
    st = model.state(speed=5.0, lean_rate=0.6)
    base = Inputs(steer_torque=0.3)
    data = model.new_data()
    for _ in range(200):
        model.step(st, base, dt, data)
    switched = base.holding(st, model, steer_mode="angle",
                            speed_mode="imposed")
    back = switched.holding(st, model, steer_mode="torque", speed_mode="free")
    for inputs in (switched, back):
        y = st.vector.copy()
        core.apply_rheonomic(y, inputs.as_array(), model.par)
        assert np.array_equal(y, st.vector)
        before = st.copy()
        out = model.step(st, inputs, dt, data)
        accel = max(abs(out[core.OUT_LEAN_ACCEL]), abs(out[core.OUT_STEER_ACCEL]))
        assert np.abs(st.vector[9:] - before.vector[9:]).max() <= 1.5 * accel * dt
    # while imposed, the rider's torque was reported
    out = model.step(st.copy(), switched.holding(st, model), dt)
    assert np.isfinite(out[core.OUT_STEER_TORQUE])


def test_bad_mode_is_rejected():
    with pytest.raises(ValueError, match="steer_mode"):
        Inputs(steer_mode="wheel")
    with pytest.raises(ValueError, match="steer_torque"):
        Inputs(steer_torque=float("nan"))


def test_required_steer_torque_is_exact_at_a_state(model):
    st = model.state(speed=5.0, lean=0.05, steer=0.02, lean_rate=0.1,
                     steer_rate=0.3)
    free = Inputs(steer_torque=0.7, speed=5.0, speed_mode="imposed")
    dy, _, _, _ = model.evaluate(st, free)
    held = Inputs(steer_mode="angle", steer_angle=st.steer,
                  steer_rate=st.steer_rate, steer_accel=dy[core.STEER_RATE],
                  speed=5.0, speed_mode="imposed")
    dy2, out2, _, _ = model.evaluate(st, held)
    assert out2[core.OUT_STEER_TORQUE] == pytest.approx(0.7, abs=1e-12)
    assert dy2[core.LEAN_RATE] == pytest.approx(dy[core.LEAN_RATE], abs=1e-12)


def _ramp_run(model, method, dt, seconds, rate_at):
    """A ride whose imposed upper lean ramps at rate_at(t) (rad/s, held
    over each step); returns the states and the AB4 history's entries
    after each step."""
    y = model.state(speed=4.0, lean_rate=0.2).vector.copy()
    work, out = core.make_work(), np.zeros(core.N_OUT)
    u = Inputs(steer_torque=0.05).as_array()
    lean, states, entries = 0.0, [], []
    for k in range(int(round(seconds / dt))):
        rate = rate_at(k * dt)
        u[core.IN_UPPER_LEAN], u[core.IN_UPPER_LEAN_RATE] = lean, rate
        assert core.step(y, u, model.par, dt, out, work, method, False) == core.STATUS_OK
        lean += rate * dt
        states.append(y.copy())
        entries.append(work.history[core.H_AB4_ENTRIES])
    return np.array(states), np.array(entries)


def test_an_upper_lean_ramp_keeps_ab4_and_its_accuracy(model):
    """An imposed upper lean that moves on by its own rate is no jump:
    AB4 keeps its history (one right-hand side a step), and the ride is
    RK4's at a quarter of the step to AB4's own accuracy. A change of the
    ramp's rate is a kink, and the history is forgotten there."""
    def rate_at(t):
        return 0.3 if t < 0.5 else -0.2
    ab4, entries = _ramp_run(model, core.AB4, 1e-3, 1.0, rate_at)
    assert entries[10:499].min() == 3.0             # held along the ramp
    assert entries[500] < 3.0                       # forgotten at the kink
    assert entries[510:].min() == 3.0
    fine, _ = _ramp_run(model, core.RK4, 2.5e-4, 1.0, rate_at)
    # AB4 at 1 ms is 1.4e-10 from it (RK4 at 1 ms: 2e-13)
    assert np.abs(ab4[-1] - fine[3::4][-1]).max() < 1e-8
