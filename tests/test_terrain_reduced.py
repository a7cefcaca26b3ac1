"""The terrain hot path's generated reduced equations (Kane's form:
``constraint_bias``, ``reduced_eom``) against the full equations (the
11x11 ``eom`` reduced numerically, ``terrain_full_equations``, the
outputs' path) at random consistent states, on bumps, a road profile and
an incline, in every combination of the steer and speed modes."""
import itertools

import numpy as np
import pytest

from bikesim.physics import layout as L, surface as sf, terrain
from bikesim.physics.surface_splines import profile_from_points, speed_bump
from bikesim.physics.terrain_model import TerrainModel
from bikesim.physics.terrain_outputs import terrain_full_equations

SURFACES = {
    "bumps": sf.bumps([[1.0, 0.2], [2.2, -0.3], [3.1, 0.4]], [0.05, -0.03, 0.04],
                      [0.8, 0.6, 0.9]),
    "profile": profile_from_points([0.0, 3.0, 6.0, 9.0], [0.0, 0.25, -0.1, 0.2],
                                   cross_fall=0.03, bumps=[speed_bump(2.0, 1.0, 0.05)]),
    "incline": sf.incline(0.08, 0.6),
}
RATES = (L.LEAN_RATE, L.STEER_RATE, L.REAR_WHEEL_RATE, L.UPPER_LEAN_RATE)


def _random_inputs(rng, steer_mode, speed_mode):
    u = np.zeros(L.N_INPUT)
    u[[L.IN_STEER_TORQUE, L.IN_HANDLEBAR_TORQUE, L.IN_ROLL_TORQUE]] = rng.normal(0, 2, 3)
    u[L.IN_LATERAL_FORCE], u[L.IN_DRIVE_TORQUE] = rng.normal(0, 20, 2)
    u[[L.IN_BRAKE_FRONT, L.IN_BRAKE_REAR]] = rng.uniform(0, 5, 2)
    u[[L.IN_STEER_ACCEL, L.IN_SPEED_RATE, L.IN_UPPER_LEAN_ACCEL]] = rng.normal(0, 1, 3)
    u[L.IN_WIND_SPEED], u[L.IN_WIND_DIRECTION] = rng.uniform(0, 8), rng.uniform(-3, 3)
    u[L.IN_STEER_MODE], u[L.IN_SPEED_MODE] = steer_mode, speed_mode
    return u


@pytest.mark.parametrize("name", sorted(SURFACES))
def test_the_reduced_equations_are_the_full_equations_to_round_off(name):
    tm = TerrainModel(surface=SURFACES[name])
    rng = np.random.default_rng(22)
    work, dy = tm.new_work(), np.zeros(15)
    worst = 0.0
    for _ in range(12):
        x, y = rng.uniform(0.0, 4.0), rng.uniform(-0.5, 0.5)
        s = tm.state(speed=rng.uniform(0.5, 8.0), lean=rng.uniform(-0.4, 0.4),
                     steer=rng.uniform(-0.5, 0.5), yaw=rng.uniform(-np.pi, np.pi), x=x, y=y,
                     lean_rate=rng.normal(0, 1), steer_rate=rng.normal(0, 1),
                     upper_lean=rng.uniform(-0.2, 0.2), upper_lean_rate=rng.normal(0, 0.5))
        for steer_mode, speed_mode in itertools.product((0.0, 1.0), repeat=2):
            u = _random_inputs(rng, steer_mode, speed_mode)
            assert terrain.terrain_rhs(s, u, tm.par, tm.surface, dy, work) == L.STATUS_OK
            m4, f4 = work.M4.copy(), work.F4.copy()
            assert terrain_full_equations(u, tm.par, work) == L.STATUS_OK
            scale_m, scale_f = np.abs(work.M4).max(), np.abs(work.F4).max() + 1.0
            np.testing.assert_allclose(m4, work.M4, rtol=0, atol=1e-13 * scale_m)
            np.testing.assert_allclose(f4, work.F4, rtol=0, atol=1e-12 * scale_f)
            acc = dy[list(RATES)]
            err = np.abs(acc - work.acc).max() / (np.abs(work.acc).max() + 1.0)
            worst = max(worst, err)
            assert err < 1e-11
    print(f"{name}: worst relative acceleration difference {worst:.1e}")
