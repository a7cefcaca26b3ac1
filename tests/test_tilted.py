"""The flat model under tilted gravity (a constant incline in its own frame):
generated from the same derivation, equal to the flat model at slope 0,
the released bicycle's acceleration down the slope, energy, and the map to
the level world frame a terrain model uses."""
import importlib.util
import math
import pathlib

import numpy as np
import pytest

import bikesim._data.generated_eom.tilted as gen
from bikesim._data.generated_eom.whipple import PARAMETER_NAMES
from bikesim.physics import core, tilted
from bikesim.physics.incline import TiltedModel, slope_frame, zxy_rotation
from bikesim.physics.model import Inputs, Model

ROOT = pathlib.Path(__file__).resolve().parents[1]
FIVE_PERCENT = math.atan(0.05)


@pytest.fixture(scope="module")
def bike():
    return Model()


@pytest.mark.skipif(importlib.util.find_spec("sympy") is None,
                    reason="sympy (the dev extra) is needed to regenerate")
def test_derivation_regenerates_the_committed_file_byte_for_byte():
    from bikesim.physics import derive, derive_tilted
    assert derive_tilted.fingerprint() == gen.FINGERPRINT, \
        "derive_tilted.py or derive.py changed: run python -m bikesim.physics.derive_tilted"
    text = derive_tilted.render(derive_tilted.generate(derive.Derivation()),
                                derive_tilted.fingerprint())
    assert text == (ROOT / "generated_eom" / "tilted.py").read_text()


def random_states(model, rng, n):
    for _ in range(n):
        st = model.state(speed=rng.uniform(-8, 8), lean=rng.uniform(-0.5, 0.5),
                         steer=rng.uniform(-0.5, 0.5), yaw=rng.uniform(-3, 3),
                         lean_rate=rng.normal(), steer_rate=rng.normal(),
                         upper_lean=rng.uniform(-0.2, 0.2), upper_lean_rate=rng.normal())
        u = Inputs(steer_torque=rng.normal(), drive_torque=5 * rng.normal(),
                   roll_torque=rng.normal(), lateral_force=10 * rng.normal(),
                   brake_front=abs(rng.normal()), upper_lean_accel=rng.normal())
        yield st.vector.copy(), u.as_array()


def test_slope_zero_is_the_flat_model(bike):
    rng = np.random.default_rng(22)
    work = core.make_work()
    worst = 0.0
    for y, u in random_states(bike, rng, 40):
        flat, tilt = np.zeros(core.N_STATE), np.zeros(core.N_STATE)
        core.rhs(y, u, bike.par, flat, np.zeros(12), np.zeros(4), np.zeros(core.N_LOADS),
                 np.zeros(core.N_RED))
        assert tilted.tilted_rhs(y, u, bike.par, 0.0, tilt, work) == core.STATUS_OK
        worst = max(worst, float(np.max(np.abs(tilt - flat) / np.maximum(np.abs(flat), 1.0))))
        out_flat, out_tilt = bike.outputs_at(y, u), np.zeros(core.N_OUT)
        tilted.tilted_outputs(y, u, bike.par, 0.0, out_tilt, work)
        np.testing.assert_allclose(out_tilt, out_flat, rtol=1e-10, atol=1e-9)
    assert worst < 1e-12, worst


def total_mass_and_wheels(par):
    p = dict(zip(PARAMETER_NAMES, par))
    m = sum(p[f"m_{b}"] for b in ("rw", "rf", "ub", "ff", "fw"))
    return p, m, p["Iyy_rw"] / p["rR"] ** 2 + p["Iyy_fw"] / p["rF"] ** 2


@pytest.mark.parametrize("angle", [FIVE_PERCENT, -FIVE_PERCENT, 0.3])
def test_released_upright_accelerates_down_the_slope(bike, angle):
    p, m, wheels = total_mass_and_wheels(bike.par)
    y = bike.state().vector.copy()          # at rest, heading uphill (yaw 0)
    model = TiltedModel(bike, angle)
    dy = model.derivative(y, Inputs().as_array())
    along = dy[core.REAR_WHEEL_RATE] * p["rR"]
    expected = -p["g"] * math.sin(angle) * m / (m + wheels)
    assert along == pytest.approx(expected, rel=1e-9)
    assert dy[core.LEAN_RATE] == dy[core.STEER_RATE] == 0.0
    # the normal forces carry the weight's component normal to the slope
    out = model.outputs(y, Inputs().as_array())
    normal = out[core.OUT_REAR_NORMAL] + out[core.OUT_FRONT_NORMAL]
    assert normal == pytest.approx(m * p["g"] * math.cos(angle), rel=1e-12)


def test_energy_is_conserved_riding_hands_free_on_the_slope(bike):
    # across the 5 % slope at 5 m/s, perturbed: it turns downhill and gathers
    # speed while weaving
    model = TiltedModel(bike, FIVE_PERCENT)
    y = bike.state(speed=5.0, yaw=1.0, lean_rate=0.3).vector
    n = 10000
    states, energy, done = model.simulate(y, np.tile(Inputs().as_array(), (n, 1)), 1e-3)
    assert done == n
    drift = np.abs(energy - energy[0]).max() / abs(energy[0])
    assert drift < 1e-9, drift
    # kinetic and potential energy really were exchanged: the speed changed
    speed = states[:, core.REAR_WHEEL_RATE] * bike.rR
    assert abs(speed[-1] - speed[0]) > 0.5
    assert np.abs(states[:, core.LEAN]).max() > 0.02
    # the potential follows the height along the slope: at rest, moved 1 m
    # uphill, the energy grows by m g sin(slope)
    p, m, _ = total_mass_and_wheels(bike.par)
    rest = bike.state().vector.copy()
    up = rest.copy()
    up[core.X] = 1.0
    e0, e1 = (model.outputs(s, Inputs().as_array())[core.OUT_ENERGY] for s in (rest, up))
    assert e1 - e0 == pytest.approx(m * p["g"] * math.sin(FIVE_PERCENT), rel=1e-12)


def test_the_world_pose_round_trips_and_its_rates_are_the_poses_rates(bike):
    angle, bearing, dt = FIVE_PERCENT, 0.7, 1e-3
    model = TiltedModel(bike, angle)
    y = bike.state(speed=5.0, yaw=0.4, lean=0.1, steer=0.05, lean_rate=0.3,
                   steer_rate=-0.2, x=3.0, y=-2.0).vector
    pose = model.to_world(y, bearing)
    # the rear contact is on the incline h = tan(a) (cos(b) x + sin(b) y)
    h = math.tan(angle) * (math.cos(bearing) * pose["x"] + math.sin(bearing) * pose["y"])
    assert pose["z"] == pytest.approx(-h, abs=1e-14)
    np.testing.assert_allclose(model.from_world(pose, bearing), y, atol=1e-13)
    # the rear wheel centre placed by xi_rear in the level-lean frame
    # (a terrain model's rear rim angle) is the tilted model's axle
    rR = bike.rR
    S = slope_frame(angle, bearing)
    axle_tilted = -S @ zxy_rotation(y[core.YAW], y[core.LEAN], 0.0) @ [0, 0, rR]
    axle_level = -zxy_rotation(pose["yaw"], pose["lean"], 0.0) @ (
        rR * np.array([math.sin(pose["xi_rear"]), 0.0, math.cos(pose["xi_rear"])]))
    np.testing.assert_allclose(axle_level, axle_tilted, atol=1e-15)
    # the mapped rates are the time derivatives of the mapped angles
    states, _, done = model.simulate(y, np.tile(Inputs().as_array(), (1000, 1)), dt)
    assert done == 1000
    before, now, after = (model.to_world(s, bearing) for s in states[-3:])
    for name in ("yaw", "lean", "pitch", "xi_rear"):
        rate = (after[name] - before[name]) / (2 * dt)
        assert rate == pytest.approx(now[name + "_rate"], abs=1e-6), name


@pytest.mark.parametrize("mode", ["imposed", "free"])
def test_leaning_to_hold_gravity_in_its_plane_it_runs_straight_across_the_slope(bike, mode):
    # the sideways pull of the slope, nonlinearly: heading 1 rad off the fall
    # line of a 30 % slope, leaned so that gravity lies in the bicycle's
    # plane (tan(lean) = -tan(a) sin(yaw)), steer zero, it neither leans nor
    # steers nor turns (on flat ground this lean would fall over)
    angle, yaw = math.atan(0.3), 1.0
    lean = math.atan(-math.tan(angle) * math.sin(yaw))
    y = bike.state(speed=5.0, yaw=yaw, lean=lean).vector
    u = Inputs(speed=5.0, speed_mode=mode).as_array()
    dy = TiltedModel(bike, angle).derivative(y, u)
    assert abs(dy[core.LEAN_RATE]) < 1e-12 and abs(dy[core.STEER_RATE]) < 1e-12
    assert abs(dy[core.YAW]) < 1e-14 and abs(dy[core.PITCH]) < 1e-14
    fallen = TiltedModel(bike, 0.0).derivative(y, u)
    assert abs(fallen[core.LEAN_RATE]) > 1.0


def test_the_world_derivative_is_the_rate_of_the_world_pose(bike):
    # what a terrain model's state derivative on the incline is compared
    # with: every coordinate's and rate's time derivative seen from W,
    # against central differences along a tilted RK4 run
    angle, bearing, dt = 0.2, -1.1, 1e-3
    model = TiltedModel(bike, angle)
    y = bike.state(speed=4.5, yaw=2.0, lean=-0.15, steer=0.1, lean_rate=-0.4,
                   steer_rate=0.3, upper_lean=0.05, upper_lean_rate=0.2).vector
    u = Inputs(steer_torque=0.3, drive_torque=2.0, brake_front=1.0).as_array()
    states, _, done = model.simulate(y, np.tile(u, (700, 1)), dt)
    assert done == 700
    poses = [model.to_world(s, bearing) for s in states[-5:]]
    got = model.world_derivative(states[-3], u, bearing)
    for name, rate in got.items():
        # the five-point stencil: O(dt^4)
        f = [p[name] for p in poses]
        fd = (f[0] - 8 * f[1] + 8 * f[3] - f[4]) / (12 * dt)
        assert rate == pytest.approx(fd, rel=1e-8, abs=1e-9), name
    assert abs(got["lean_rate"]) > 0.1 and abs(got["yaw_rate"]) > 0.01
