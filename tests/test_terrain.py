"""The terrain model (bikesim.physics.terrain): the bicycle rolling on a
smooth surface z = -h(x, y), against independent references: the flat
model on level ground, the rolling-mass formula on an incline, energy on
bumps, and the surfaces' jets against finite differences."""
import importlib.util
import pathlib

import numpy as np
import pytest

import bikesim._data.generated_eom.terrain as gen
from bikesim.physics import core, layout as L, surface as sf, terrain
from bikesim.physics.model import Model
from bikesim.physics.terrain_layout import N_TERRAIN_STATE, N_TRIG, XI_REAR
from bikesim.physics.terrain_model import TerrainModel

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAR = dict(zip(gen.PARAMETER_NAMES, Model().par))


def test_terrain_core_was_stamped_with_the_generated_fingerprint():
    assert terrain.GENERATED_FINGERPRINT == gen.FINGERPRINT


@pytest.mark.skipif(importlib.util.find_spec("sympy") is None,
                    reason="sympy (the dev extra) is needed to regenerate")
def test_terrain_derivation_regenerates_the_committed_file_byte_for_byte():
    import sympy

    from bikesim.physics import derive_terrain as dt
    if sympy.__version__ != gen.SYMPY_VERSION:
        pytest.fail(f"generated with sympy {gen.SYMPY_VERSION}, installed {sympy.__version__}")
    assert dt.fingerprint() == gen.FINGERPRINT, \
        "derive_terrain.py or derive.py changed: run python -m bikesim.physics.derive_terrain"
    text = dt.render(dt.generate(dt.TerrainDerivation()), dt.fingerprint())
    assert text == (ROOT / "generated_eom" / "terrain.py").read_text()


def test_the_terrain_derivation_says_its_usage_and_writes_nothing_for_help(tmp_path, capsys,
                                                                        monkeypatch):
    from bikesim.physics import derive_terrain as dt
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as e:
        dt.main(["--help"])
    assert e.value.code == 0
    assert "write a copy there instead" in capsys.readouterr().out
    assert list(tmp_path.iterdir()) == []            # no file named --help


def _jet(surface, x, y):
    jet = np.zeros(10)
    sf.height_jet(surface, x, y, jet)
    return jet


# jet slot -> (the slot one order lower, the axis differentiated)
LOWER = {1: (0, 0), 2: (0, 1), 3: (1, 0), 4: (1, 1), 5: (2, 1),
         6: (3, 0), 7: (3, 1), 8: (4, 1), 9: (5, 1)}


@pytest.mark.parametrize("surface", [
    sf.incline(0.1, 0.7),
    sf.bumps([[0.3, -0.2], [1.0, 0.5]], [0.05, -0.03], [1.0, 0.7]),
    sf.bumps([[0.0, 0.0]], 0.04, 0.5, power=6)], ids=["incline", "bumps", "bumps-p6"])
def test_surface_jets_are_the_derivatives_of_the_height(surface):
    e = 1e-5
    rng = np.random.default_rng(0)
    for x, y in rng.uniform(-0.8, 1.5, (20, 2)):
        jet = _jet(surface, x, y)
        for k, (low, axis) in LOWER.items():
            dx, dy = (e, 0.0) if axis == 0 else (0.0, e)
            fd = (_jet(surface, x + dx, y + dy)[low] - _jet(surface, x - dx, y - dy)[low]) / (2 * e)
            assert jet[k] == pytest.approx(fd, abs=1e-6), (x, y, k)


def test_a_jet_rotated_into_the_heading_frame_is_the_derivatives_along_its_axes():
    surface = sf.bumps([[0.3, -0.2], [1.0, 0.5]], [0.05, -0.03], [1.0, 0.7])
    x0, y0, yaw = 0.6, 0.1, 2.3
    c, s = np.cos(yaw), np.sin(yaw)

    def along(xi, eta):               # h at a point given in heading-frame comps
        return _jet(surface, x0 + c * xi - s * eta, y0 + s * xi + c * eta)[0]
    rotated = np.zeros(10)
    terrain.rotate_jet(_jet(surface, x0, y0), c, s, rotated)
    e = 5e-4                          # central stencils along each axis
    w = np.array([1.0, -8.0, 0.0, 8.0, -1.0]) / (12 * e)
    w2 = np.array([-1.0, 16.0, -30.0, 16.0, -1.0]) / (12 * e * e)
    w3 = np.array([-1.0, 2.0, 0.0, -2.0, 1.0]) / (2 * e ** 3)
    k = np.arange(-2, 3) * e

    def d(a, b):                      # d^(a+b) h / dxi^a deta^b by products of stencils
        wa = {0: None, 1: w, 2: w2, 3: w3}[a]
        wb = {0: None, 1: w, 2: w2, 3: w3}[b]
        total = 0.0
        for i, xi in enumerate(k if wa is not None else [0.0]):
            for j, eta in enumerate(k if wb is not None else [0.0]):
                total += ((wa[i] if wa is not None else 1.0)
                          * (wb[j] if wb is not None else 1.0) * along(xi, eta))
        return total
    for slot, (a, b) in enumerate(gen.JET_ORDERS):
        if slot:
            assert rotated[slot] == pytest.approx(d(a, b), abs=1e-5 * (1 + abs(rotated[slot])))


def test_bumps_are_zero_outside_and_flat_is_zero():
    s = sf.bumps([[0.0, 0.0]], 0.05, 1.0)
    assert not np.any(_jet(s, 1.0, 0.0)) and not np.any(_jet(s, 0.8, 0.7))
    assert _jet(s, 0.0, 0.0)[0] == 0.05
    assert not np.any(_jet(sf.flat(), 3.0, -2.0))
    with pytest.raises(ValueError):
        sf.bumps([[0.0, 0.0]], 0.05, 1.0, power=3)


def _random_flat_pair(rng, flat, tm):
    lean, steer = rng.uniform(-0.4, 0.4), rng.uniform(-0.5, 0.5)
    kw = dict(speed=rng.uniform(0.5, 8.0), lean=lean, steer=steer, yaw=rng.uniform(-3, 3),
              x=rng.uniform(-5, 5), y=rng.uniform(-5, 5), lean_rate=rng.uniform(-1, 1),
              steer_rate=rng.uniform(-1, 1), upper_lean=rng.uniform(-0.2, 0.2),
              upper_lean_rate=rng.uniform(-1, 1))
    u = np.zeros(L.N_INPUT)
    u[[L.IN_STEER_TORQUE, L.IN_HANDLEBAR_TORQUE, L.IN_ROLL_TORQUE, L.IN_LATERAL_FORCE,
       L.IN_DRIVE_TORQUE, L.IN_UPPER_LEAN_ACCEL]] = rng.uniform(-5, 5, 6)
    u[L.IN_BRAKE_FRONT] = rng.uniform(0, 5)
    u[L.IN_UPPER_LEAN], u[L.IN_UPPER_LEAN_RATE] = kw["upper_lean"], kw["upper_lean_rate"]
    u[L.IN_STEER_MODE] = rng.integers(2)
    u[L.IN_STEER_ANGLE], u[L.IN_STEER_RATE] = steer, kw["steer_rate"]
    u[L.IN_SPEED_MODE] = rng.integers(2)
    return flat.state(**kw).vector, tm.state(**kw), u


def test_on_flat_ground_the_derivatives_and_outputs_are_the_flat_models():
    flat, tm = Model(), TerrainModel(surface=sf.flat())
    rng = np.random.default_rng(22)
    work = core.make_work()
    for _ in range(30):
        y, yt, u = _random_flat_pair(rng, flat, tm)
        assert yt[XI_REAR] == 0.0
        np.testing.assert_allclose(yt[:L.N_STATE], y, rtol=0, atol=1e-15)
        dy, out = np.zeros(L.N_STATE), np.zeros(L.N_OUT)
        assert core.full_rhs(y, u, flat.par, dy, out, False, work) == L.STATUS_OK
        core.outputs(y, u, flat.par, out, work)
        dyt, outt = tm.derivative(yt, u), tm.outputs(yt, u)
        scale = 1.0 + np.abs(dy)
        assert np.max(np.abs(dyt[:L.N_STATE] - dy) / scale) < 1e-13
        assert dyt[XI_REAR] == 0.0
        keep = [i for i in range(L.N_OUT) if i != L.OUT_NEWTON_ITERATIONS]
        assert np.max(np.abs(outt[keep] - out[keep]) / (1.0 + np.abs(out[keep]))) < 1e-12


def _flat_ground_runs(surface, integrator):
    flat, tm = Model(integrator=integrator), TerrainModel(surface=surface)
    dt, n = 1e-3, 5000
    t = np.arange(n) * dt
    inputs = np.zeros((n, L.N_INPUT))
    inputs[:, L.IN_STEER_TORQUE] = 0.5 * np.sin(2 * t) * (t < 2)
    inputs[:, L.IN_DRIVE_TORQUE] = 2.0
    inputs[:, L.IN_BRAKE_FRONT] = 1.0 * (t > 4)      # AB4 restarts with RK4 here
    states, outs, done = flat.simulate(flat.state(speed=5.0, lean=0.05), inputs, dt)
    tstates, touts, tdone = tm.simulate(tm.state(speed=5.0, lean=0.05), inputs, dt,
                                        integrator=integrator)
    assert done == tdone == n
    return states, outs, tstates, touts


# FLAT is stepped by core.step; incline(0, b) is h = 0 through the terrain
# equations and their own integrators
@pytest.mark.parametrize("surface", [sf.flat(), sf.incline(0.0, 0.7)], ids=["FLAT", "h=0"])
@pytest.mark.parametrize("integrator", ["rk4", "ab4"])
def test_on_flat_ground_a_5_s_run_is_the_flat_models(surface, integrator):
    states, outs, tstates, touts = _flat_ground_runs(surface, integrator)
    assert tstates.shape == (len(states), N_TERRAIN_STATE)
    assert np.max(np.abs(tstates[:, :L.N_STATE] - states)) < 1e-11
    assert np.max(np.abs(tstates[:, XI_REAR])) == 0.0
    energy = outs[:, L.OUT_ENERGY]
    assert np.max(np.abs(touts[:, L.OUT_ENERGY] - energy)) < 1e-10 * abs(energy[0])
    if integrator == "ab4":          # and AB4 is not RK4: the policy is the same
        rk4 = _flat_ground_runs(surface, "rk4")[2]
        assert np.max(np.abs(rk4 - tstates)) > 1e-10      # (4.8e-10)


def test_ab4_starts_with_rk4_and_restarts_when_the_step_inputs_or_state_change():
    tm = TerrainModel(surface=_bumpy_road())
    y0 = tm.state(speed=5.0, lean=0.05, lean_rate=0.3, x=2.0)
    u = np.zeros(L.N_INPUT)
    u[L.IN_DRIVE_TORQUE] = 1.0

    def steps(y, work, integrator, n, dt=1e-3, inputs=u):
        out = []
        for _ in range(n):
            tm.step(y, inputs, dt, work, integrator)
            out.append(y.copy())
        return out
    ab4, rk4 = tm.new_work(), tm.new_work()
    ya, yr = y0.copy(), y0.copy()
    a, r = steps(ya, ab4, "ab4", 4), steps(yr, rk4, "rk4", 4)
    for k in range(3):                   # three RK4 steps gather the history
        assert np.array_equal(a[k], r[k])
    assert 1e-14 < np.max(np.abs(a[3] - r[3])) < 1e-8     # then Adams-Bashforth

    def restarts_as_rk4(change):
        # two identical AB4 runs (the same states and history, the sines
        # and cosines the steps carry over included), then one step of
        # each: AB4 and, as the reference, RK4
        wa, wr = tm.new_work(), tm.new_work()
        ya, yr = y0.copy(), y0.copy()
        steps(ya, wa, "ab4", 4)
        steps(yr, wr, "ab4", 4)
        kw = change(wa)
        change(wr)
        return np.array_equal(steps(ya, wa, "ab4", 1, **kw)[0],
                              steps(yr, wr, "rk4", 1, **kw)[0])
    assert not restarts_as_rk4(lambda w: {})
    assert restarts_as_rk4(lambda w: tm.reset(w) or {})
    assert restarts_as_rk4(lambda w: {"dt": 2e-3})
    pushed = u.copy()
    pushed[L.IN_STEER_TORQUE] = 0.1
    assert restarts_as_rk4(lambda w: {"inputs": pushed})


@pytest.mark.parametrize("direction", [0.0, 2.0])
def test_released_upright_on_a_5_percent_incline_it_accelerates_as_a_rolling_mass(direction):
    a = np.arctan(0.05)
    tm = TerrainModel(surface=sf.incline(a, direction))
    p = PAR
    m = p["m_rw"] + p["m_rf"] + p["m_ub"] + p["m_ff"] + p["m_fw"]
    expect = p["g"] * np.sin(a) * m / (m + p["Iyy_rw"] / p["rR"] ** 2
                                       + p["Iyy_fw"] / p["rF"] ** 2)
    for speed in (0.0, 3.0):
        y = tm.state(speed=speed, yaw=direction + np.pi, x=2.0, y=-1.0)   # downhill
        dy = tm.derivative(y)
        along_slope = dy[L.REAR_WHEEL_RATE] * tm.rR
        assert along_slope == pytest.approx(expect, rel=1e-9)
        # the horizontal speed's rate is the along-slope one projected
        assert tm.outputs(y)[L.OUT_REAR_WHEEL_ACCEL] * tm.rR == pytest.approx(expect, rel=1e-9)
        assert abs(dy[L.LEAN_RATE]) < 1e-12 and abs(dy[L.YAW]) < 1e-12
    # after 2 s of rolling the speed is still the formula's
    y = tm.state(speed=0.0, yaw=direction + np.pi)
    dt, n = 1e-3, 2000
    states, outs, done = tm.simulate(y, np.zeros((n, L.N_INPUT)), dt)
    assert done == n
    assert states[-1, L.REAR_WHEEL_RATE] * tm.rR == pytest.approx(expect * n * dt, rel=1e-9)
    total = outs[:, L.OUT_REAR_NORMAL] + outs[:, L.OUT_FRONT_NORMAL]
    np.testing.assert_allclose(total, m * p["g"] * np.cos(a), rtol=1e-12)


def _bumpy_road(seed=3):
    rng = np.random.default_rng(seed)
    cx = np.arange(4.0, 110.0, 6.0)
    return sf.bumps(np.column_stack([cx, rng.uniform(-0.4, 0.4, len(cx))]), 0.03, 1.5)


def test_on_bumps_energy_is_conserved_and_the_contacts_hold():
    tm = TerrainModel(surface=_bumpy_road())
    dt, n = 5e-4, 40000                              # 20 s
    y = tm.state(speed=5.0, lean_rate=0.2)
    states, outs, done = tm.simulate(y, np.zeros((n, L.N_INPUT)), dt)
    assert done == n
    energy = outs[:, L.OUT_ENERGY]
    assert np.ptp(outs[:, L.OUT_POTENTIAL]) > 1.0      # it did climb the bumps
    assert np.ptp(states[:, L.LEAN]) > 0.01            # and lean and steer moved
    assert np.max(np.abs(energy - energy[0])) < 1e-9 * abs(energy[0])
    assert np.max(np.abs(outs[:, L.OUT_RESIDUAL_HEIGHT])) < 1e-13
    assert np.max(np.abs(outs[:, L.OUT_RESIDUAL_LOWEST])) < 1e-13
    assert states[-1, L.X] > 90.0
    # the contact forces are the multipliers of the rolling rows alone: the
    # tangency rows' (which move no mass) vanish
    for k in range(0, n, 4000):
        out = tm.outputs(states[k])
        lam = tm._work.lam
        assert abs(lam[4]) + abs(lam[6]) < 1e-9 * out[L.OUT_REAR_NORMAL]


def _over_one_bump(speed, height, radius):
    tm = TerrainModel(surface=sf.bumps([[3.0, 0.0]], height, radius))
    dt = 5e-4
    n = int((3.0 + radius + 1.5) / speed / dt)
    states, outs, done = tm.simulate(tm.state(speed=speed), np.zeros((n, L.N_INPUT)), dt)
    assert done == n
    return states[:n], outs


def test_ab4_rides_over_a_speed_bumps_rim_as_rk4_does():
    # a speed bump's rim is only C3: AB4's extrapolated step across it ends
    # further off the contact constraints than the drift check allows, and
    # the step is taken again by RK4 (it stopped at the rim, x = 8.5 m,
    # before); the ride is RK4's to integration accuracy
    from bikesim.bench.physics import road_parameters
    from bikesim.physics.surface_splines import profile_from_points, speed_bump
    params, power = road_parameters()
    tm = TerrainModel(params, surface=profile_from_points(
        [0.0, 40.0], [0.0, 0.0], bumps=[speed_bump(10.0, 3.0, 0.05)]))
    inputs = np.zeros((4000, L.N_INPUT))
    inputs[:, L.IN_DRIVE_POWER] = power
    runs = {}
    for integrator in ("rk4", "ab4"):
        states, outs, done = tm.simulate(tm.state(speed=5.0, x=2.0), inputs, 1e-3,
                                         integrator=integrator)
        assert done == len(inputs), f"{integrator} stopped at x = {states[done - 1, 0]:.2f} m"
        runs[integrator] = states, outs
    (rk4, _), (ab4, outs) = runs["rk4"], runs["ab4"]
    assert rk4[-1, L.X] > 11.5                           # over the bump
    assert np.ptp(outs[:, L.OUT_POTENTIAL]) > 1.0
    assert 0.0 < np.max(np.abs(ab4 - rk4)) < 1e-4          # (7.7e-6)


def test_the_normal_force_rises_over_a_bump_and_a_fast_bump_lifts_the_wheel():
    states, outs = _over_one_bump(5.0, 0.03, 1.5)
    rear = outs[:, L.OUT_REAR_NORMAL]
    static = rear[0]
    peak = np.argmax(rear)
    assert rear[peak] > 1.1 * static
    assert abs(states[peak, L.X] - 3.0) < 1.5           # on the bump
    assert np.min(rear) > 0 and np.min(outs[:, L.OUT_FRONT_NORMAL]) > 0
    # a sharper bump, slowly: the wheels stay down; fast: the normal force
    # turns negative (the bilateral model would have to pull the wheel down)
    _, slow = _over_one_bump(1.5, 0.03, 0.5)
    assert min(slow[:, L.OUT_REAR_NORMAL].min(), slow[:, L.OUT_FRONT_NORMAL].min()) > 0
    _, fast = _over_one_bump(8.0, 0.03, 0.5)
    assert fast[:, L.OUT_FRONT_NORMAL].min() < 0 and fast[:, L.OUT_REAR_NORMAL].min() < 0


def test_a_fast_bump_fires_the_loops_lift_off_event_for_each_wheel_in_turn():
    # the outputs' normal forces mean what the flat model's do (the push of
    # the ground on the wheel, along the surface normal; negative: the
    # bilateral contact would pull the wheel down), so the loop's event
    # detector reads a terrain batch unchanged
    from bikesim.loop.events import EventDetector
    states, outs = _over_one_bump(8.0, 0.03, 0.5)
    tm, dt = TerrainModel(), 5e-4
    n = len(outs)
    cfg = {"fall_lean": 1.2, "friction": 0.8, "lift_off_time": 1.0}
    events, keep, stop, _ = EventDetector().detect(
        tm, cfg, 0.0, 0, dt, states, outs, n, np.zeros((n, L.N_INPUT)), np.arange(n))
    lifts = [e for e in events if e.kind == "lift_off"]
    assert stop is None and keep == n and not [e for e in events if e.kind == "fall"]
    wheels = [e.values["wheel"] for e in lifts]
    assert wheels[0] == "front" and "rear" in wheels
    for e in lifts:             # each where its wheel is on the bump
        k = int(round(e.time / dt))
        assert e.values["normal"] < 0.0 and outs[k - 1, L.OUT_REAR_NORMAL if e.values[
            "wheel"] == "rear" else L.OUT_FRONT_NORMAL] >= 0.0
        ahead = 0.0 if e.values["wheel"] == "rear" else PAR["wheelbase"]
        assert abs(states[k, L.X] + ahead - 3.0) < 0.5


def test_the_stages_rotated_sines_and_cosines_are_those_of_the_stage_state():
    """RK4's stages 2-4 rotate the step start's trig by the angles'
    changes instead of computing sines and cosines afresh: they must be
    the stage state's to round-off, the heading's included, for changes
    below and above trig.SMALL_SHIFT."""
    tm = TerrainModel(surface=sf.incline(0.05, 0.3))
    y = tm.state(speed=4.0, lean=0.2, steer=0.1, yaw=2.0)
    base, shifted, fresh = (np.zeros(N_TRIG) for _ in range(3))
    terrain.fill_terrain_trig(y, base)
    rng = np.random.default_rng(7)
    for scale in (1e-4, 1e-2, 0.3):
        yt = y + scale * rng.standard_normal(y.shape)
        terrain.shift_terrain_trig(base, y, yt, shifted)
        terrain.fill_terrain_trig(yt, fresh)
        assert np.abs(shifted - fresh).max() < 1e-15


def test_the_rotated_jet_is_the_tensors_contracted_with_the_heading_axes():
    """rotate_jet's shared contractions against the plain sums over the
    derivative tensors (to round-off; the finite-difference test above
    checks what the jet means)."""
    rng = np.random.default_rng(3)
    jn = rng.standard_normal(10)
    for yaw in (0.0, 0.7, 2.3, -1.9):
        c, s = np.cos(yaw), np.sin(yaw)
        e = (np.array([c, s]), np.array([-s, c]))
        H = np.array([[jn[3], jn[4]], [jn[4], jn[5]]])
        T = np.array([[[jn[6 + i + j + k] for k in range(2)] for j in range(2)]
                      for i in range(2)])
        want = [jn[0], e[0] @ jn[1:3], e[1] @ jn[1:3]]
        want += [e[a] @ H @ e[b] for a, b in ((0, 0), (0, 1), (1, 1))]
        want += [np.einsum("ijk,i,j,k", T, e[a], e[b], e[d])
                 for a, b, d in ((0, 0, 0), (0, 0, 1), (0, 1, 1), (1, 1, 1))]
        got = np.zeros(10)
        terrain.rotate_jet(jn, c, s, got)
        assert np.abs(got - np.array(want)).max() < 1e-14


def test_the_trig_carried_over_steps_stays_that_of_the_state():
    """The step's end rotates the trig to the new state (Newton's updates
    included) and the next step starts from it, afresh every
    TRIG_REFRESH steps: after a lively bumpy ride it must be the state's to
    round-off; a state set from outside, or a reset, gets its trig afresh."""
    tm = TerrainModel(surface=_bumpy_road())
    y = tm.state(speed=4.0, lean=0.05, lean_rate=0.8, steer_rate=1.0, x=2.0)
    work = tm.new_work()
    u = np.zeros(L.N_INPUT)
    u[L.IN_STEER_TORQUE] = 0.2
    fresh = np.zeros(N_TRIG)
    for _ in range(3 * 64 - 5):
        tm.step(y, u, 1e-3, work)
    terrain.fill_terrain_trig(y, fresh)
    assert np.abs(work.trig_start - fresh).max() < 1e-14
    assert terrain._trig_current(y, work.trig_of)
    moved = y.copy()
    moved[L.LEAN] += 0.01              # set from outside: computed afresh
    assert not terrain._trig_current(moved, work.trig_of)
    tm.reset(work)
    assert not terrain._trig_current(y, work.trig_of)


def test_an_incline_jet_is_its_plane():
    """INCLINE keeps its gradient, computed once: the jet is the plane's
    height and slope at any point, in any direction."""
    for angle, direction in ((0.05, 0.3), (-0.1, 2.5), (0.0, 1.0)):
        surface = sf.incline(angle, direction)
        t = np.tan(angle)
        for x, y in ((0.0, 0.0), (3.0, -2.0), (-7.5, 11.0)):
            jet = _jet(surface, x, y)
            assert jet[0] == pytest.approx(t * (np.cos(direction) * x + np.sin(direction) * y),
                                           abs=1e-15)
            assert jet[1:3] == pytest.approx([t * np.cos(direction), t * np.sin(direction)],
                                             abs=1e-16)
            assert not jet[3:].any()
