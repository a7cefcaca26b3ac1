"""Check 2 of issue 22: on a constant incline the terrain model is the flat
model with gravity tilted by the slope (``incline.TiltedModel``, generated
from the same derivation). Tilted states are mapped into the level world
(``TiltedModel.to_world``) where the terrain model takes them; its state
derivative must be ``world_derivative``'s, and a hands-free run of each
must trace the same motion to integration accuracy."""
import math

import numpy as np
import pytest

from bikesim.physics import layout as L, surface as sf, terrain
from bikesim.physics.incline import TiltedModel
from bikesim.physics.model import Model
from bikesim.physics.terrain_layout import N_TERRAIN_STATE, XI_REAR
from bikesim.physics.terrain_model import TerrainModel

# terrain state slot -> to_world's key (its derivative: world_derivative's)
POSE_KEYS = {L.X: "x", L.Y: "y", L.YAW: "yaw", L.LEAN: "lean", L.PITCH: "pitch",
             L.REAR_WHEEL: "rear_wheel", L.STEER: "steer", L.FRONT_WHEEL: "front_wheel",
             L.XI: "xi", L.LEAN_RATE: "lean_rate", L.STEER_RATE: "steer_rate",
             L.REAR_WHEEL_RATE: "rear_wheel_rate", L.UPPER_LEAN: "upper_lean",
             L.UPPER_LEAN_RATE: "upper_lean_rate", XI_REAR: "xi_rear"}
# (slope angle, bearing of the uphill direction), rad
SLOPES = [(math.atan(0.05), 0.0), (0.2, -1.1), (-0.3, 2.5), (math.atan(0.15), 1.9)]


@pytest.fixture(scope="module")
def bike():
    return Model()


def terrain_state(pose):
    """The terrain state of a pose seen from the level world."""
    y = np.zeros(N_TERRAIN_STATE)
    for slot, key in POSE_KEYS.items():
        y[slot] = pose[key]
    return y


def random_inputs(rng, steer, steer_rate):
    """Rider torques and brakes with random imposed modes. Not the roll
    torque and the lateral push: on the terrain they act about and along
    the level heading frame's axes (a push from the world is horizontal),
    in the tilted model along the slope's, so they differ by design
    (test_a_lateral_push_along_the_fall_line_is_the_same_push)."""
    u = np.zeros(L.N_INPUT)
    u[[L.IN_STEER_TORQUE, L.IN_HANDLEBAR_TORQUE, L.IN_DRIVE_TORQUE,
       L.IN_UPPER_LEAN_ACCEL]] = rng.uniform(-5, 5, 4)
    u[[L.IN_BRAKE_FRONT, L.IN_BRAKE_REAR]] = rng.uniform(0, 3, 2)
    u[L.IN_STEER_MODE] = rng.integers(2)
    u[L.IN_STEER_ANGLE], u[L.IN_STEER_RATE] = steer, steer_rate
    u[L.IN_SPEED_MODE] = rng.integers(2)
    return u


def random_tilted_state(bike, rng, **fixed):
    kw = dict(speed=rng.uniform(-8, 8), lean=rng.uniform(-0.5, 0.5),
              steer=rng.uniform(-0.5, 0.5), yaw=rng.uniform(-3, 3), x=rng.uniform(-5, 5),
              y=rng.uniform(-5, 5), lean_rate=rng.normal(), steer_rate=rng.normal(),
              upper_lean=rng.uniform(-0.2, 0.2), upper_lean_rate=rng.normal())
    kw.update(fixed)
    return bike.state(**kw).vector.copy(), kw


def worst_relative(dy, ref):
    return max(abs(dy[slot] - ref[key]) / max(abs(ref[key]), 1.0)
               for slot, key in POSE_KEYS.items())


@pytest.mark.parametrize("angle,bearing", SLOPES)
def test_on_an_incline_the_derivative_is_the_tilted_models_seen_from_the_world(
        bike, angle, bearing):
    rng = np.random.default_rng(int(1000 * (angle + bearing)) % 2 ** 31)
    tilt, tm = TiltedModel(bike, angle), TerrainModel(surface=sf.incline(angle, bearing))
    worst = 0.0
    for _ in range(12):
        y_tilted, kw = random_tilted_state(bike, rng)
        u = random_inputs(rng, kw["steer"], kw["steer_rate"])
        y = terrain_state(tilt.to_world(y_tilted, bearing))
        # the mapped state is already consistent on the incline
        before = y.copy()
        assert terrain.terrain_newton(y, tm.par, tm.surface, tm._work, 10, False) == 0
        assert np.array_equal(y, before)
        worst = max(worst, worst_relative(tm.derivative(y, u),
                                          tilt.world_derivative(y_tilted, u, bearing)))
    assert worst < 1e-10, worst


def test_a_lateral_push_along_the_fall_line_is_the_same_push(bike):
    # upright and heading up or down the fall line, the level heading
    # frame's y axis is the slope frame's: the two models' pushes coincide
    angle, bearing = 0.2, 0.8
    rng = np.random.default_rng(5)
    tilt, tm = TiltedModel(bike, angle), TerrainModel(surface=sf.incline(angle, bearing))
    for yaw in (0.0, math.pi):
        y_tilted, kw = random_tilted_state(bike, rng, yaw=yaw, lean=0.0)
        u = np.zeros(L.N_INPUT)
        u[L.IN_LATERAL_FORCE] = 20.0
        ref = tilt.world_derivative(y_tilted, u, bearing)
        dy = tm.derivative(terrain_state(tilt.to_world(y_tilted, bearing)), u)
        assert worst_relative(dy, ref) < 1e-10
        pushed_less = tilt.world_derivative(y_tilted, 0.5 * u, bearing)
        assert abs(pushed_less["lean_rate"] - ref["lean_rate"]) > 1e-3   # it matters


def hands_free_runs(bike, dt, seconds=10.0, angle=0.2, bearing=-1.1, every=500):
    """World poses every ``every`` steps of a tilted and a terrain RK4 run
    from the same start: across the slope at 5 m/s, perturbed, so that it
    weaves, turns downhill and gathers speed."""
    tilt, tm = TiltedModel(bike, angle), TerrainModel(surface=sf.incline(angle, bearing))
    y_tilted = bike.state(speed=5.0, yaw=1.2, lean=0.05, lean_rate=0.3).vector.copy()
    n = int(round(seconds / dt))
    inputs = np.zeros((n, L.N_INPUT))
    states, _, done = tilt.simulate(y_tilted, inputs, dt)
    tstates, _, tdone = tm.simulate(terrain_state(tilt.to_world(y_tilted, bearing)), inputs, dt)
    assert done == tdone == n
    rows = range(0, n + 1, every)
    poses = [tilt.to_world(states[k], bearing) for k in rows]
    return np.array([[p[key] for key in POSE_KEYS.values()] for p in poses]), tstates[
        list(rows)][:, list(POSE_KEYS)]


def test_a_10_s_hands_free_run_on_the_incline_is_the_tilted_models(bike):
    # two RK4s on different coordinates agree to their truncation error,
    # which falls as dt^4 (measured: 5.1e-8 at 8 ms, 3.1e-9 at 4 ms), down
    # to a floor of round-off and Newton tolerance (1.1e-9 at 1 ms, in x
    # after some 50 m)
    coarse = [hands_free_runs(bike, dt, every=int(round(1.0 / dt))) for dt in (8e-3, 4e-3)]
    errors = [np.max(np.abs(got - ref)) for ref, got in coarse]
    assert errors[1] < errors[0] / 12.0, errors
    ref, got = hands_free_runs(bike, 1e-3, every=1000)
    assert np.ptp(ref[:, 1]) > 5.0 and np.ptp(ref[:, 3]) > 0.01     # it moved and weaved
    assert np.max(np.abs(got - ref)) < 3e-9, np.max(np.abs(got - ref))
