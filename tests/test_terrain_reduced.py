"""The generated reduced terrain equations (``reduced``: D's sparsity
followed explicitly, Kane's projection) against the numeric path (D's
7x7 LU, the 11x11 eom, B^T M B): the same derivatives to round-off at
random states on every kind of surface, in every input mode, with drive,
brakes, wind and the resistances; the rolling couples at the dynamic
normal forces against the numeric path given those couples as loads (its
multipliers' normal forces are then the same)."""
import numpy as np
import pytest

from bikesim.physics import layout as L, surface as sf, surface_splines as sp_, terrain, terrain_full
from bikesim.physics.parameters import ModelParameters
from bikesim.physics.resistance import Resistance
from bikesim.physics.terrain_layout import N_TERRAIN_STATE
from bikesim.physics.terrain_model import TerrainModel

SURFACES = {
    "incline": sf.incline(0.08, 0.6),
    "bumps": sf.bumps([[1.0, 0.3], [2.2, -0.4], [0.2, 1.1]], [0.05, -0.03, 0.04],
                      [1.2, 0.9, 1.5]),
    "profile": sp_.profile_from_points([0.0, 20.0, 40.0], [0.0, 1.2, 0.4], spacing=3.0,
                                      origin=(-10.0, -2.0), heading=0.3, cross_fall=0.03),
    "grid": sp_.grid((-10.0, -10.0), 2.0,
                    0.3 * np.sin(0.4 * np.arange(11))[:, None]
                    * np.cos(0.3 * np.arange(11))[None, :]),
}


def _random_inputs(rng, steer_mode, speed_mode):
    u = np.zeros(L.N_INPUT)
    u[[L.IN_STEER_TORQUE, L.IN_HANDLEBAR_TORQUE, L.IN_ROLL_TORQUE, L.IN_LATERAL_FORCE,
       L.IN_DRIVE_TORQUE, L.IN_UPPER_LEAN_ACCEL]] = rng.uniform(-5, 5, 6)
    u[[L.IN_BRAKE_FRONT, L.IN_BRAKE_REAR]] = rng.uniform(0, 3, 2)
    u[L.IN_STEER_MODE], u[L.IN_SPEED_MODE] = steer_mode, speed_mode
    u[L.IN_STEER_ANGLE], u[L.IN_STEER_RATE], u[L.IN_STEER_ACCEL] = rng.uniform(-0.3, 0.3, 3)
    u[L.IN_SPEED], u[L.IN_SPEED_RATE] = rng.uniform(1, 6), rng.uniform(-1, 1)
    u[L.IN_UPPER_LEAN], u[L.IN_UPPER_LEAN_RATE] = rng.uniform(-0.1, 0.1, 2)
    u[L.IN_WIND_SPEED], u[L.IN_WIND_DIRECTION] = rng.uniform(0, 8), rng.uniform(-3, 3)
    return u


def _random_state(tm, rng, u):
    y = tm.state(speed=rng.uniform(-6, 8), lean=rng.uniform(-0.4, 0.4),
                 steer=rng.uniform(-0.4, 0.4), yaw=rng.uniform(-3, 3),
                 x=rng.uniform(-4, 4), y=rng.uniform(-4, 4), lean_rate=rng.normal(),
                 steer_rate=rng.normal(), upper_lean=u[L.IN_UPPER_LEAN],
                 upper_lean_rate=u[L.IN_UPPER_LEAN_RATE])
    if u[L.IN_STEER_MODE] > 0.5:
        u[L.IN_STEER_ANGLE], u[L.IN_STEER_RATE] = y[L.STEER], y[L.STEER_RATE]
    return y


def _rolling_loads(tm, y, u):
    """The rolling couples' full magnitudes (arm times normal force) the
    fast path found: the numeric path's loads (it fades them itself)."""
    out = tm.outputs(y, u)
    return np.array([tm.par[L.P_ROLLING_REAR] * out[L.OUT_REAR_NORMAL],
                     tm.par[L.P_ROLLING_FRONT] * out[L.OUT_FRONT_NORMAL]])


@pytest.fixture(scope="module")
def resisted():
    return ModelParameters(resistance=Resistance(CdA=0.5, CdA_side=0.8, Crr_front=0.004,
                                                 Crr_rear=0.006))


@pytest.mark.parametrize("name", sorted(SURFACES))
@pytest.mark.parametrize("steer_mode, speed_mode", [(0, 0), (1, 0), (0, 1), (1, 1)])
def test_the_reduced_equations_are_the_numeric_paths_to_round_off(name, steer_mode,
                                                                    speed_mode, resisted):
    tm = TerrainModel(resisted, SURFACES[name])
    rng = np.random.default_rng(17 + 5 * steer_mode + 3 * speed_mode)
    work = tm.new_work()
    worst = 0.0
    for _ in range(12):
        u = _random_inputs(rng, steer_mode, speed_mode)
        y = _random_state(tm, rng, u)
        fast, full = np.zeros(N_TERRAIN_STATE), np.zeros(N_TERRAIN_STATE)
        assert terrain.terrain_rhs(y, u, tm.par, tm.surface, fast, work) == L.STATUS_OK
        assert terrain.terrain_rhs_full(y, u, tm.par, tm.surface, full, work,
                                        _rolling_loads(tm, y, u)) == L.STATUS_OK
        worst = max(worst, np.max(np.abs(fast - full)) / np.max(np.abs(full)))
    assert worst < 1e-12, worst


@pytest.mark.parametrize("name", sorted(SURFACES))
def test_the_outputs_from_the_multipliers_rows_are_the_numeric_paths(name, resisted):
    """Contact forces from reduced()'s virtual columns against D_d^T lambda
    = (F - M w')_d; kinetic energy 0.5 wi' M4 wi against 0.5 w' M w."""
    tm = TerrainModel(resisted, SURFACES[name])
    rng = np.random.default_rng(5)
    work = tm.new_work()
    forces = [L.OUT_REAR_LONGITUDINAL, L.OUT_REAR_LATERAL, L.OUT_REAR_NORMAL,
              L.OUT_FRONT_LONGITUDINAL, L.OUT_FRONT_LATERAL, L.OUT_FRONT_NORMAL]
    worst_force = worst_rest = 0.0
    for k in range(16):
        u = _random_inputs(rng, k % 2, (k // 2) % 2)
        y = _random_state(tm, rng, u)
        dy = np.zeros(N_TERRAIN_STATE)
        new, ref = np.zeros(L.N_OUT), np.zeros(L.N_OUT)
        assert terrain.terrain_rhs(y, u, tm.par, tm.surface, dy, work) == L.STATUS_OK
        terrain.terrain_outputs(y, u, tm.par, new, work)
        terrain.terrain_rhs_full(y, u, tm.par, tm.surface, dy, work, _rolling_loads(tm, y, u))
        terrain_full.terrain_outputs_full(y, u, tm.par, ref, work)
        scale = np.max(np.abs(ref[forces]))
        worst_force = max(worst_force, np.max(np.abs(new[forces] - ref[forces])) / scale)
        rest = [L.OUT_KINETIC, L.OUT_ENERGY, L.OUT_STEER_TORQUE, L.OUT_DRIVE_TORQUE,
                L.OUT_HIP_TORQUE, L.OUT_SPEED, L.OUT_YAW_RATE, L.OUT_LEAN_ACCEL]
        worst_rest = max(worst_rest, np.max(np.abs(new[rest] - ref[rest])
                                            / np.maximum(np.abs(ref[rest]), 1.0)))
    assert worst_force < 1e-11, worst_force
    assert worst_rest < 1e-11, worst_rest


def test_a_step_asks_for_the_outputs_in_its_first_stage_and_they_are_terrain_outputs():
    tm = TerrainModel(None, SURFACES["bumps"])
    y = tm.state(speed=4.0, lean_rate=0.2, x=0.5)
    u = np.zeros(L.N_INPUT)
    out_step = tm.step(y.copy(), u, 1e-3)
    assert np.allclose(out_step[:L.OUT_STATUS], tm.outputs(y, u)[:L.OUT_STATUS],
                       rtol=1e-13, atol=1e-12)


def test_over_a_bump_the_energy_lost_is_the_rolling_couples_work_at_the_dynamic_loads():
    """Straight and upright over a bump with Crr 0.004 / 0.006: the
    integrated trajectory's energy loss is the work of the couples k N (N
    the outputs' normal forces, rising over the bump) against the wheels'
    absolute spins (wheel rate less the pitch rate); with the static loads
    the work would differ by far more than the tolerance."""
    params = ModelParameters(resistance=Resistance(Crr_front=0.004, Crr_rear=0.006))
    tm = TerrainModel(params, sf.bumps([[3.0, 0.0]], 0.04, 1.5))
    dt, n = 5e-4, 3000
    states, outs, done = tm.simulate(tm.state(speed=4.0), np.zeros((n, L.N_INPUT)), dt)
    assert done == n
    arm_r, arm_f = tm.par[L.P_ROLLING_REAR], tm.par[L.P_ROLLING_FRONT]
    pitch_rate = outs[:, L.OUT_PITCH_RATE]
    spin_r = states[:n, L.REAR_WHEEL_RATE] - pitch_rate
    spin_f = outs[:, L.OUT_FRONT_WHEEL_RATE] - pitch_rate
    n_r, n_f = outs[:, L.OUT_REAR_NORMAL], outs[:, L.OUT_FRONT_NORMAL]
    assert n_r.max() > 1.1 * n_r[0] and n_f.max() > 1.1 * n_f[0]     # the bump loads them
    power = arm_r * n_r * spin_r + arm_f * n_f * spin_f
    work = np.trapezoid(power, dx=dt)
    lost = outs[0, L.OUT_ENERGY] - outs[-1, L.OUT_ENERGY]
    static = np.trapezoid(arm_r * n_r[0] * spin_r + arm_f * n_f[0] * spin_f, dx=dt)
    assert lost == pytest.approx(work, rel=1e-6)
    assert abs(static - work) > 100 * abs(lost - work)
