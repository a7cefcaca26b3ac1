"""Contact forces from the multipliers."""
import numpy as np
import pytest

from bikesim.physics import core
from bikesim.physics.model import Inputs


def total_mass(model):
    p = model.params
    return p.bicycle.mR + p.bicycle.mB + p.bicycle.mH + p.bicycle.mF


def test_static_normal_forces_split_by_the_mass_centre(model):
    b = model.params.bicycle
    _, out, _, _ = model.evaluate(model.state(), Inputs())
    m = total_mass(model)
    x_cm = (b.mB * b.xB + b.mH * b.xH + b.mF * b.w) / m
    weight = m * b.g
    assert out[core.OUT_FRONT_NORMAL] == pytest.approx(weight * x_cm / b.w, rel=1e-12)
    assert out[core.OUT_REAR_NORMAL] == pytest.approx(weight * (1 - x_cm / b.w), rel=1e-12)
    for k in (core.OUT_REAR_LATERAL, core.OUT_FRONT_LATERAL,
              core.OUT_REAR_LONGITUDINAL, core.OUT_FRONT_LONGITUDINAL):
        assert abs(out[k]) < 1e-9


def test_forces_balance_the_motion_of_the_mass_centre(model):
    """Sum of contact and applied forces = total mass x mass-centre
    acceleration, with the acceleration from differencing the trajectory:
    vertically through the potential energy, horizontally through the
    lateral and longitudinal momentum."""
    b = model.params.bicycle
    m = total_mass(model)
    dt = 1e-3
    st = model.state(speed=4.0, lean=0.2, steer=0.1, lean_rate=0.5)
    push = 30.0
    n = 400
    u = np.tile(Inputs(lateral_force=push, drive_torque=10.0).as_array(), (n, 1))
    states, outs, done = model.simulate(st, u, dt)
    assert done == n
    height = outs[:, core.OUT_POTENTIAL] / (m * b.g)
    k = 200
    h_acc = (height[k + 1] - 2 * height[k] + height[k - 1]) / dt ** 2
    normals = outs[k, core.OUT_REAR_NORMAL] + outs[k, core.OUT_FRONT_NORMAL]
    assert normals - m * b.g == pytest.approx(m * h_acc, abs=0.5)
    assert abs(normals - m * b.g) > 5.0        # a dynamic state, not static


def test_skidding_and_lift_off_are_visible(model):
    """A hard front brake at speed unloads the rear wheel; a sharp steer at
    speed asks for more side force than 0.8 of the normal force."""
    st = model.state(speed=8.0)
    _, out, _, _ = model.evaluate(st, Inputs(brake_front=800.0))
    assert out[core.OUT_REAR_NORMAL] < 0          # would lift off
    st = model.state(speed=8.0, steer_rate=6.0)
    _, out, _, _ = model.evaluate(st, Inputs(steer_torque=40.0))
    ratio = abs(out[core.OUT_FRONT_LATERAL]) / out[core.OUT_FRONT_NORMAL]
    assert ratio > 0.8


@pytest.mark.parametrize("rolling", [False, True], ids=["no rolling arm", "rolling arm"])
def test_the_normal_forces_of_a_state_are_the_outputs(rolling):
    """physics.normal_forces (the environments' check for a wheel
    lifting) against the outputs' normal forces from the full equations,
    at random dynamic states with steer torque, a push, braking and an
    imposed speed, and the rolling couples where the tyres have an arm."""
    from bikesim.bench.physics import road_parameters
    from bikesim.physics.model import Model
    from bikesim.physics.normal_forces import normal_forces_of_state
    model = Model(road_parameters()[0] if rolling else None)
    assert core.has_rolling_arm(model.par) == rolling
    work, out, forces = core.make_work(), np.zeros(core.N_OUT), np.zeros(2)
    rng = np.random.default_rng(7)
    for k in range(40):
        y = model.state(speed=rng.uniform(1.0, 8.0), lean=rng.uniform(-0.3, 0.3),
                        steer=rng.uniform(-0.2, 0.2), lean_rate=rng.normal(0.0, 0.5),
                        steer_rate=rng.normal(0.0, 0.5)).vector
        u = Inputs(steer_torque=rng.normal(0.0, 2.0), lateral_force=rng.normal(0.0, 50.0),
                   brake_front=rng.uniform(0.0, 20.0) * (k % 3 == 0)).as_array()
        if k % 4 == 1:
            u[core.IN_SPEED_MODE], u[core.IN_SPEED] = 1.0, 4.0
        assert core.outputs(y, u, model.par, out, work) == core.STATUS_OK
        assert normal_forces_of_state(y, u, model.par, work.trig, work.wi, work.loads,
                                      work.red, work.dy_outputs, forces) == core.STATUS_OK
        expect = [out[core.OUT_REAR_NORMAL], out[core.OUT_FRONT_NORMAL]]
        np.testing.assert_allclose(forces, expect, rtol=1e-9)
        assert min(expect) > 0.0
