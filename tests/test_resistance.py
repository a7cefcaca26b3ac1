"""Air drag, wind, rolling resistance and pedalling power (issue 22, checks
1, 5 and 6 on flat ground): against references that are not the new code,
today's trajectories (tests/data), the one-dimensional coast-down solution
and Martin et al. (1998)'s power model."""

import dataclasses
import importlib.util
import math
import pathlib

import numpy as np
import pytest

from bikesim.physics import core
from bikesim.physics.bicycles import load
from bikesim.physics.model import Inputs, Model
from bikesim.physics.parameters import ModelParameters
from bikesim.physics.resistance import NO_RESISTANCE, Resistance, martin_speed

DATA = pathlib.Path(__file__).parent / "data"
RHO = 1.225


def _reference_script():
    spec = importlib.util.spec_from_file_location(
        "make_zero_resistance_reference", DATA / "make_zero_resistance_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("integrator", ["rk4", "ab4"])
def test_zero_resistance_gives_todays_trajectories(integrator):
    """Check 1 (flat): with every resistance zero the model rides today's
    trajectories, those of the main branch's code before the resistances
    (tests/data/zero_resistance_reference.npz), to round-off."""
    script = _reference_script()
    reference = np.load(DATA / "zero_resistance_reference.npz")[integrator]
    params = dataclasses.replace(load("city"), resistance=NO_RESISTANCE)
    model = Model(params, integrator=integrator)
    state = model.state(speed=5.0, lean_rate=0.3)
    states, _, done = model.simulate(state, script.inputs(), script.DT, script.STEPS + 1)
    assert done == script.STEPS
    ours = states[::script.SAMPLE]
    assert ours.shape == reference.shape
    assert np.abs(ours - reference).max() < 1e-10 * max(1.0, np.abs(reference).max())


def _resisting(CdA=0.5, Crr=0.004, **more):
    return ModelParameters(resistance=Resistance(CdA=CdA, CdA_side=2 * CdA,
                                                 Crr_front=Crr, Crr_rear=Crr, **more),
                           air_density=RHO)


def _mass_and_effective_mass(params):
    b = params.bicycle
    m = b.mR + b.mB + b.mH + b.mF
    return m, m + b.IRyy / b.rR ** 2 + b.IFyy / b.rF ** 2


def _speeds(model, states):
    """Forward speed of the rear contact (m/s) of each state: rR times the
    rear wheel's rate (the pitch rate is zero upright on flat ground)."""
    return model.rR * states[:, core.REAR_WHEEL_RATE]


def test_coast_down_follows_the_one_dimensional_solution():
    """Check 5: from 8 m/s, upright, with drag and rolling resistance the
    speed follows m_eff dv/dt = -(0.5 rho CdA v^2 + Crr m g) over 60 s.

    Held upright by symmetry: released exactly upright and straight with
    no lateral load, the lean and steer stay zero (asserted below: the
    weave that grows below 4.3 m/s is never excited), so it coasts from the
    weave-stable 8 m/s down through the speeds where hands-free it would
    fall over."""
    params = _resisting()
    model = Model(params)
    m, m_eff = _mass_and_effective_mass(params)
    k = 0.5 * RHO * params.resistance.CdA
    b = params.resistance.Crr_rear * m * params.bicycle.g
    dt, seconds = 1e-3, 60.0
    n = int(round(seconds / dt))
    states, _, done = model.simulate(model.state(speed=8.0),
                                     np.tile(Inputs().as_array(), (n, 1)), dt, n + 1)
    assert done == n
    t = dt * np.arange(n + 1)
    # m_eff v' = -(k v^2 + b): v = sqrt(b/k) tan(atan(v0 sqrt(k/b)) - sqrt(k b) t / m_eff)
    exact = math.sqrt(b / k) * np.tan(math.atan(8.0 * math.sqrt(k / b))
                                      - math.sqrt(k * b) * t / m_eff)
    assert exact[-1] < 3.0                      # it slowed a lot: the test means something
    error = np.abs(_speeds(model, states) / exact - 1.0).max()
    assert error < 1e-6                         # (the issue asks for 0.5 %)
    assert np.abs(states[:, [core.LEAN, core.STEER]]).max() < 1e-12


def test_standstill_stays_still():
    """Rolling resistance fades in with the rolling rate: a bicycle at
    rest has none, so it does not creep."""
    model = Model(_resisting())
    dy = model.evaluate(model.state(speed=0.0))[0]
    assert dy[core.REAR_WHEEL_RATE] == 0.0


@pytest.mark.parametrize("power", [100.0, 250.0])
def test_steady_speed_at_constant_power_matches_martin(power):
    """Check 6 (flat ground): at constant pedalling power the speed settles
    where Martin et al. (1998)'s model (aerodynamic, rolling and drivetrain
    terms, the same parameters, no bearing or kinetic term) puts it. Start
    5 % below, 150 s (the speed's time constant is about 15 s)."""
    params = _resisting(CdA=0.35, Crr=0.004)
    model = Model(params)
    m, _ = _mass_and_effective_mass(params)
    target = martin_speed(power, m, 0.35, 0.004, grade=0.0, air_density=RHO,
                          efficiency=params.resistance.drivetrain_efficiency,
                          g=params.bicycle.g)
    dt, seconds = 2e-3, 150.0
    n = int(round(seconds / dt))
    u = np.tile(Inputs(drive_power=power).as_array(), (n, 1))
    states, _, done = model.simulate(model.state(speed=0.95 * target), u, dt, n + 1)
    assert done == n
    assert abs(_speeds(model, states[-1:])[0] / target - 1.0) < 1e-4   # issue: 0.5 %


def test_martin_speed_balances_power():
    """The Martin function on a grade (the terrain part's cases -3, 3, 6 %):
    its speed balances the power, an independent evaluation of the terms."""
    m, cda, crr, p = 95.0, 0.4, 0.004, 200.0
    for grade in (-0.03, 0.0, 0.03, 0.06):
        v = martin_speed(p, m, cda, crr, grade=grade)
        a = math.atan(grade)
        resisting = 0.5 * 1.225 * cda * v ** 2 + m * 9.81 * (crr * math.cos(a) + math.sin(a))
        assert v * resisting == pytest.approx(0.976 * p, rel=1e-12)


@pytest.mark.parametrize("yaw, direction", [(0.0, math.pi), (0.7, 0.7), (-2.0, 0.3),
                                            (3.0, -1.2)])
def test_wind_in_heading_frame(yaw, direction):
    """wind_speed and wind_direction (the direction it blows toward in the
    ground frame, measured like yaw) as the heading-frame comps the
    equations take: a rotation by -yaw."""
    model = Model(_resisting())
    y = model.state(speed=5.0, yaw=yaw).vector.copy()
    u = Inputs(wind_speed=3.0, wind_direction=direction).as_array()
    loads = np.zeros(core.N_LOADS)
    core.assemble_loads(y, u, model.par, loads, math.sin(yaw), math.cos(yaw))
    ground = 3.0 * np.array([math.cos(direction), math.sin(direction)])
    c, s = math.cos(yaw), math.sin(yaw)
    heading = np.array([[c, s], [-s, c]]) @ ground
    assert loads[core.LOAD_WIND_FORWARD] == pytest.approx(heading[0], abs=1e-14)
    assert loads[core.LOAD_WIND_RIGHT] == pytest.approx(heading[1], abs=1e-14)
    if direction == yaw:
        assert loads[core.LOAD_WIND_FORWARD] == pytest.approx(3.0)


def test_tail_wind_at_own_speed_leaves_rolling_only():
    """Riding at 5 m/s with the wind blowing the same way at 5 m/s: no air
    drag, and the deceleration is the rolling resistance's, Crr m g /
    m_eff; a head wind of 5 m/s adds k (10 m/s)^2."""
    params = _resisting()
    model = Model(params)
    m, m_eff = _mass_and_effective_mass(params)
    state = model.state(speed=5.0, yaw=0.4)
    crr = params.resistance.Crr_rear * m * params.bicycle.g
    k = 0.5 * RHO * params.resistance.CdA
    for direction, drag in ((0.4, 0.0), (0.4 + math.pi, k * 100.0)):
        dy = model.evaluate(state, Inputs(wind_speed=5.0, wind_direction=direction))[0]
        accel = model.rR * dy[core.REAR_WHEEL_RATE]
        assert accel == pytest.approx(-(crr + drag) / m_eff, rel=1e-9)


def test_crosswind_leans_the_bicycle_downwind():
    """A wind from the left (blowing toward +y at yaw 0) pushes the centre
    of pressure, high on the rider, to the right: the bicycle starts to
    lean right; the reduced equations and the full ones (the outputs'
    path) agree on it."""
    model = Model(_resisting())
    state = model.state(speed=5.0)
    u = Inputs(wind_speed=8.0, wind_direction=math.pi / 2)
    dy = model.evaluate(state, u)[0]
    assert dy[core.LEAN_RATE] > 0.1
    y = state.vector.copy()
    work = core.make_work()
    core.project(y, model.par, work)
    fast = np.zeros(core.N_STATE)
    core.rhs(y, u.as_array(), model.par, fast, work.trig, work.wi, work.loads, work.red)
    assert np.allclose(fast, dy, rtol=1e-10, atol=1e-10)


def test_reduced_and_full_equations_agree_with_resistances():
    """At random states with drag, wind, rolling resistance and pedalling
    power, the hot path (generated reduced) and the full equations give
    the same derivatives to round-off."""
    rng = np.random.default_rng(22)
    model = Model(load("city"))
    work = core.make_work()
    for _ in range(20):
        st = model.state(speed=rng.uniform(-2, 9), lean=rng.uniform(-0.4, 0.4),
                         steer=rng.uniform(-0.5, 0.5), lean_rate=rng.uniform(-1, 1),
                         steer_rate=rng.uniform(-1, 1), yaw=rng.uniform(-3, 3))
        u = Inputs(wind_speed=rng.uniform(0, 10), wind_direction=rng.uniform(-3, 3),
                   drive_power=rng.uniform(0, 300), brake_front=rng.uniform(0, 3)).as_array()
        y = st.vector.copy()
        core.project(y, model.par, work)
        fast = np.zeros(core.N_STATE)
        core.rhs(y, u, model.par, fast, work.trig, work.wi, work.loads, work.red)
        full = np.zeros(core.N_STATE)
        core.full_rhs(y, u, model.par, full, np.zeros(core.N_OUT), False, work)
        assert np.allclose(fast, full, rtol=1e-9, atol=1e-9)


def test_drive_power_becomes_torque():
    """drive_power P at the rear wheel's rate w: efficiency P / w, at most
    the torque limit (at standstill the limit itself); the power that
    reaches the wheel is efficiency * P."""
    params = _resisting()
    model = Model(params)
    r = params.resistance
    for speed, power in ((6.0, 200.0), (0.0, 200.0), (0.5, 300.0)):
        state = model.state(speed=speed)
        out = model.evaluate(state, Inputs(drive_power=power))[1]
        rate = state.vector[core.REAR_WHEEL_RATE]
        expected = min(r.drivetrain_efficiency * power / rate if rate > 0 else math.inf,
                       r.max_drive_torque)
        assert out[core.OUT_DRIVE_TORQUE] == pytest.approx(expected, rel=1e-12)


def test_linear_analysis_is_the_resistance_free_bicycles():
    """Check 7's flat part: the bundled bicycles resist, but eig and linear
    linearise the Whipple model (Meijaard's form has no drag): the same
    matrices as the bicycle with its resistances taken out."""
    from bikesim.physics.linear import canonical_matrices
    params = load("benchmark")
    assert params.resistance != NO_RESISTANCE
    bare = Model(dataclasses.replace(params, resistance=NO_RESISTANCE))
    for ours, theirs in zip(canonical_matrices(Model(params)), canonical_matrices(bare)):
        assert np.array_equal(ours, theirs)


@pytest.mark.parametrize("line, naming", [
    ("CdA = -0.5", "resistance.CdA"),
    ("Crr_rear = 0.5", "resistance.Crr_rear"),
    ("cp_z = 0.4", "resistance.cp_z"),
    ("drivetrain_efficiency = 1.2", "resistance.drivetrain_efficiency"),
    ("CdA = \"big\"", "resistance.CdA"),
    ("Cda = 0.5", "Cda"),
])
def test_bad_resistance_values_are_refused(tmp_path, run_cli, line, naming):
    """A [resistance] value out of its range, of the wrong type or under an
    unknown name: exit 2, the message names the file, the line and the key."""
    from bikesim.physics.bicycles import resolve
    text = resolve("benchmark").read_text()
    key = line.split(" = ")[0]
    lines = text.splitlines()
    start = lines.index("[resistance]      # what pushes back (physics/resistance.py); all "
                        "zero: none")
    row = next(i for i in range(start, len(lines)) if lines[i].startswith(key + " ")) \
        if key != "Cda" else start + 1
    lines[row] = line if key != "Cda" else line + "\n" + lines[row]
    f = tmp_path / "bad.toml"
    f.write_text("\n".join(lines) + "\n")
    code, _, err = run_cli("linear", "--bike", f)
    assert code == 2
    assert f"{f}: " in err and f"(line {row + 1})" in err and naming in err, err
    assert "Traceback" not in err


def test_bad_air_density_is_refused(run_cli):
    code, _, err = run_cli("linear", "--set", "physics.air_density=-1")
    assert code == 2 and "physics.air_density" in err and "Traceback" not in err


def test_the_riders_speed_hold_feeds_the_resistances_forward():
    """A heading rider told to hold 6 m/s on the resisting city bicycle,
    from 6 m/s: the feed-forward of drag and rolling resistance holds the
    speed from the start (the PI alone would first lose some while its
    integral winds up)."""
    from bikesim.rider.rider import Rider
    model = Model(load("city"))
    assert model.params.resistance.CdA > 0
    rider = Rider(model, "heading", speed=6.0, heading=0.0)
    n = 20000
    states, _, done, _ = rider.simulate(model, model.state(speed=6.0),
                                        np.tile(Inputs().as_array(), (n, 1)), 1e-3)
    assert done == n
    speed = _speeds(model, states)
    assert np.abs(speed - 6.0).max() < 0.05
    assert abs(speed[-5000:].mean() - 6.0) < 0.01


def _centre_of_pressure(y, params):
    """Ground-frame position (m) of the centre of pressure at state y,
    from the coordinates' definitions (derive.py): rear contact, heading,
    lean about its forward axis, pitch about the rear axle."""
    r = params.resistance
    rR = params.bicycle.rR
    lean, pitch, yaw = y[core.LEAN], y[core.PITCH], y[core.YAW]

    def rx(a):
        return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])

    def ry(a):
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    def rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    local = rx(lean) @ np.array([0.0, 0.0, -rR]) + rx(lean) @ ry(pitch) @ np.array(
        [r.cp_x, 0.0, r.cp_z + rR])
    return np.array([y[core.X], y[core.Y], 0.0]) + rz(yaw) @ local


def test_the_air_does_the_work_of_its_force_at_the_centre_of_pressure():
    """In a gusty crosswind, leaning, steering and rolling, the energy
    changes at the power of the air's force at the centre of pressure: the
    force 0.5 rho |v_air| (CdA va_x, CdA_side va_y) from the point's
    velocity (by differences of its position from the state, independent
    of the generated code) times that velocity. So its moments on lean and
    steer are right."""
    params = ModelParameters(resistance=Resistance(CdA=0.5, CdA_side=1.1), air_density=RHO)
    model = Model(params)
    state = model.state(speed=5.0, lean=0.1, steer=0.05, lean_rate=0.5, steer_rate=0.3,
                        yaw=0.3)
    wind, direction, h = 6.0, 0.3 + math.pi - 0.8, 1e-4     # a head wind from the right
    u = np.tile(Inputs(wind_speed=wind, wind_direction=direction).as_array(), (2, 1))
    states, outs, done = model.simulate(state, u, h, 1)
    assert done == 2
    energy_rate = (outs[1, core.OUT_ENERGY] - outs[0, core.OUT_ENERGY]) / h
    mid = 0.5 * (states[0] + states[1])
    v = (_centre_of_pressure(states[1], params) - _centre_of_pressure(states[0], params)) / h
    yaw = mid[core.YAW]
    heading = np.array([[math.cos(yaw), math.sin(yaw)], [-math.sin(yaw), math.cos(yaw)]])
    v_air = heading @ (v[:2] - wind * np.array([math.cos(direction), math.sin(direction)]))
    speed = np.hypot(*v_air)
    force = -0.5 * RHO * speed * np.array([0.5 * v_air[0], 1.1 * v_air[1]])
    power = force @ (heading @ v[:2])
    assert abs(power) > 10.0
    assert energy_rate == pytest.approx(power, rel=1e-7)
