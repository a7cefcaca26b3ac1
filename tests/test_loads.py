"""The loads the model accepts, each checked against what physics says."""
import math

import numpy as np
import pytest

from bikesim.physics import core
from bikesim.physics.model import Inputs


def accelerations(model, state, **inputs):
    dy, out, _, _ = model.evaluate(state, Inputs(**inputs))
    return dy[core.LEAN_RATE], dy[core.STEER_RATE], dy[core.REAR_WHEEL_RATE], out


@pytest.fixture
def leaning(model):
    return model.state(speed=4.0, lean=0.2, steer=0.1, lean_rate=0.3)


def test_handlebar_torque_acts_through_its_steer_axis_component(model, leaning):
    """Hands twisting the bar about the rear frame's forward axis: by virtual
    power only the component along the steer axis (sin lambda) does work."""
    lam = model.params.bicycle.lam
    a = accelerations(model, leaning, handlebar_torque=2.0)
    b = accelerations(model, leaning, steer_torque=2.0 * math.sin(lam))
    np.testing.assert_allclose(a[:3], b[:3], rtol=1e-12, atol=1e-12)
    c = accelerations(model, leaning)
    assert abs(a[1] - c[1]) > 1e-3       # it does steer


def test_roll_torque_and_lateral_push_lean_the_bicycle(model):
    st = model.state(speed=5.0)
    base = accelerations(model, st)[0]
    assert accelerations(model, st, roll_torque=10.0)[0] > base + 0.05
    # a push to the right above the ground leans the bicycle right
    assert accelerations(model, st, lateral_force=50.0)[0] > base + 0.05


def test_brakes_stop_the_bicycle_without_chatter(model):
    dt, n = 1e-3, 6000
    st = model.state(speed=5.0)
    u = np.tile(Inputs(brake_rear=40.0, brake_front=20.0).as_array(), (n, 1))
    states, outs, done = model.simulate(st, u, dt)
    assert done == n
    speed = outs[:, core.OUT_SPEED]
    assert np.all(np.diff(speed) <= 1e-12)          # only ever slows down
    assert speed[-1] < 0.01 and speed.min() > -1e-9  # stops, never reverses
    stop = np.argmax(speed < 0.05) * dt
    # deceleration from the brake torques: (40 + 20 rR/rF) / (m rR) roughly
    decel = (40.0 + 20.0 * 0.3 / 0.35) / (94.0 * 0.3)
    assert stop == pytest.approx(5.0 / decel, rel=0.1)


def test_negative_brake_is_refused():
    with pytest.raises(ValueError, match="brake"):
        Inputs(brake_front=-1.0)
