"""Check 5: the rider's upper body."""
import numpy as np
import pytest

from bikesim.physics import core
from bikesim.physics.model import Inputs
from bikesim.physics.parameters import _carve


def test_default_rider_is_carved_out_of_the_benchmark_rear_frame(model):
    b, r = model.params.bicycle, model.params.rider
    m, x, z, I = _carve(b, r)
    assert m + r.mass == b.mB
    # recombine: mass centre and inertia of the benchmark rear frame
    assert (m * x + r.mass * r.x) / b.mB == pytest.approx(b.xB, abs=1e-15)
    assert (m * z + r.mass * r.z) / b.mB == pytest.approx(b.zB, abs=1e-15)
    def about_B(I, mass, px, pz):
        d = np.array([px - b.xB, 0, pz - b.zB])
        return I + mass * (d @ d * np.eye(3) - np.outer(d, d))
    IU = np.array([[r.Ixx, 0, r.Ixz], [0, r.Iyy, 0], [r.Ixz, 0, r.Izz]])
    total = about_B(I, m, x, z) + about_B(IU, r.mass, r.x, r.z)
    IB = np.array([[b.IBxx, 0, b.IBxz], [0, b.IByy, 0], [b.IBxz, 0, b.IBzz]])
    np.testing.assert_allclose(total, IB, atol=1e-12)


def random_states(model, n=20, seed=1):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield model.state(speed=rng.uniform(-2, 8), lean=rng.uniform(-0.8, 0.8),
                          steer=rng.uniform(-0.8, 0.8),
                          lean_rate=rng.uniform(-2, 2),
                          steer_rate=rng.uniform(-2, 2), yaw=rng.uniform(-3, 3))


def test_zero_lean_full_model_equals_bare_benchmark(model, bare_model):
    inputs = Inputs(steer_torque=1.5, roll_torque=-3.0, lateral_force=20.0,
                    drive_torque=4.0, handlebar_torque=0.7)
    for st in random_states(model):
        a, oa, _, wa = model.evaluate(st, inputs)
        b, ob, _, wb = bare_model.evaluate(st, inputs)
        np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(wa, wb, rtol=1e-11, atol=1e-11)
        for k in (core.OUT_FRONT_NORMAL, core.OUT_REAR_NORMAL,
                  core.OUT_REAR_LATERAL, core.OUT_ENERGY):
            assert oa[k] == pytest.approx(ob[k], rel=1e-11, abs=1e-9)


def test_upper_body_lean_leans_the_frame_the_other_way(model):
    """Leaning the upper body right (angular momentum about the roll axis is
    conserved-ish) rolls the bicycle left, at rest and riding."""
    for speed in (0.0, 5.0):
        st = model.state(speed=speed)
        n = 300
        t = np.arange(n) * 1e-3
        # smooth 0 -> 0.3 rad lean in 0.3 s (cosine ramp)
        T = 0.3
        ang = 0.15 * (1 - np.cos(np.pi * t / T))
        rate = 0.15 * np.pi / T * np.sin(np.pi * t / T)
        acc = 0.15 * (np.pi / T) ** 2 * np.cos(np.pi * t / T)
        rows = []
        for a, r, c in zip(ang, rate, acc):
            rows.append(Inputs(upper_lean=a, upper_lean_rate=r,
                               upper_lean_accel=c, speed=speed,
                               speed_mode="imposed").as_array())
        states, outs, done = model.simulate(st, np.array(rows), 1e-3)
        assert done == n
        assert states[-1, core.UPPER_LEAN] > 0.29
        assert states[-1, core.LEAN] < -0.01, speed
        # and the rider needed a hip torque to do it
        assert np.abs(outs[:, core.OUT_HIP_TORQUE]).max() > 1.0
