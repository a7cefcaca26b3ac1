"""The drawing kinematics agree with the model's own generated kinematics."""
import numpy as np
import pytest

from bikesim.physics import core
from bikesim.render.kinematics import NED_TO_WORLD, poses
from bikesim._data.generated_eom.whipple import points


@pytest.mark.parametrize("kw", [dict(), dict(lean=0.4, steer=-0.3, yaw=1.0, x=2, y=-1),
                                dict(lean=-0.7, steer=0.9, upper_lean=0.3)])
def test_poses_match_the_generated_points(model, kw):
    st = model.state(speed=3.0, **kw)
    y = st.vector.copy()
    y[core.REAR_WHEEL] = 1.3
    y[core.FRONT_WHEEL] = -0.4
    p = poses(y, model.params)
    q = np.array([y[core.LEAN], y[core.PITCH], y[core.STEER], y[core.XI],
                  y[core.UPPER_LEAN]])
    pts = np.zeros((6, 3))
    points(q, model.par, pts)       # relative to C, heading-frame comps
    c, s = np.cos(y[core.YAW]), np.sin(y[core.YAW])
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    C = np.array([y[core.X], y[core.Y], 0.0])
    world = lambda v: NED_TO_WORLD[:3, :3] @ (C + R @ v)  # noqa: E731
    b, r = model.params.bicycle, model.params.rider
    local = lambda T, v: (T @ np.append(v, 1.0))[:3]       # noqa: E731
    np.testing.assert_allclose(local(p.rear_wheel, np.zeros(3)), world(pts[0]), atol=1e-12)
    np.testing.assert_allclose(local(p.front_wheel, np.zeros(3)), world(pts[4]), atol=1e-12)
    np.testing.assert_allclose(p.front_contact, world(pts[5]), atol=1e-12)
    # the front contact is on the ground, the rear contact too
    assert abs(p.front_contact[1]) < 1e-12 and abs(p.rear_contact[1]) < 1e-12
    rf = model.par[9:12]    # m_rf, x_rf, z_rf of the carved rear frame
    np.testing.assert_allclose(local(p.rear_frame, [rf[1], 0, rf[2] + b.rR]),
                               world(pts[1]), atol=1e-12)
    np.testing.assert_allclose(local(p.upper_body, [r.x, 0, r.z + b.rR]),
                               world(pts[2]), atol=1e-12)
    np.testing.assert_allclose(local(p.front_frame, [b.xH, 0, b.zH + b.rR]),
                               world(pts[3]), atol=1e-12)
    # world Y is up: the upper body is above the ground
    assert local(p.upper_body, [r.x, 0, r.z + b.rR])[1] > 0.5


def test_wheel_spin_turns_a_rim_point_forward(model):
    y = model.state().vector.copy()
    top = np.array([0.0, 0.0, -model.params.bicycle.rR, 1.0])   # top of the rim
    p0 = poses(y, model.params).rear_wheel @ top
    y[core.REAR_WHEEL] = 0.1                                     # rolled forward
    p1 = poses(y, model.params).rear_wheel @ top
    assert p1[0] > p0[0]            # the top of a forward-rolling wheel moves forward
