"""The front contact and the lowest body part's height on a surface, as the
fall check and the course scorer use them, against an independent
computation: the renderer's rigid-body poses (rotation matrices built from
the state, bikesim.render.kinematics) and the surface's height under each
point. On a slope and on a bump the flat geometry (core.front_contacts,
core.lowest_heights) is centimetres off; the terrain one agrees to
round-off and its front contact lies on the surface."""
import numpy as np
import pytest

from bikesim.physics import core
from bikesim.physics.ground import GroundModel
from bikesim.physics.model import Model
from bikesim.physics.terrain_geometry import front_contacts_of, lowest_heights_of
from bikesim.render import kinematics
from bikesim.world import course as world_course

W = kinematics.NED_TO_WORLD[:3, :3]        # ground frame (z down) to the scene's


def reference(model, y):
    """(front contact (x, y, z) in the ground frame, lowest wheel centre's
    height above the surface below it) from the renderer's poses."""
    poses = kinematics.poses(y, model.params, model.height(y[core.X], y[core.Y]))
    front = W.T @ poses.front_contact
    heights = []
    for T in (poses.rear_wheel, poses.front_wheel):
        centre = W.T @ T[:3, 3]
        heights.append(-centre[2] - model.height(centre[0], centre[1]))
    return front, min(heights)


# (course, rear contact x: on the 6 % climb, at its top's rounding, a rear
# wheel before a bump with the front on it, between two bumps), lean, steer
CASES = [("hill_climb", 200.0, 0.0, 0.0), ("hill_climb", 338.0, 0.3, 0.1),
         ("speed_bumps", 24.0, 0.0, 0.0), ("speed_bumps", 49.5, -0.4, -0.2)]


@pytest.fixture(scope="module")
def models():
    return {name: GroundModel(surface=world_course.load(name).surface)
            for name in ("hill_climb", "speed_bumps")}


@pytest.mark.parametrize("name, x, lean, steer", CASES)
def test_terrain_contacts_and_heights_match_the_poses(models, name, x, lean, steer):
    model = models[name]
    y = model.state(speed=4.0, lean=lean, steer=steer, x=x).vector
    states = y[None, :].copy()
    front, low = np.zeros((1, 2)), np.zeros(1)
    front_contacts_of(model, states, front)
    lowest_heights_of(model, states, low)
    ref_front, ref_low = reference(model, y)
    np.testing.assert_allclose(front[0], ref_front[:2], atol=1e-12)
    assert -ref_front[2] == pytest.approx(model.height(*ref_front[:2]), abs=1e-12)
    # upright to moderately leaned, a wheel's centre is the lowest part
    assert low[0] == pytest.approx(ref_low, abs=1e-12)
    # the flat geometry misses the ground's shape there
    flat_front = np.zeros((1, 2))
    core.front_contacts(states, model.par, flat_front)
    assert np.abs(flat_front[0] - ref_front[:2]).max() > 5e-3


def test_a_flat_model_keeps_the_flat_geometry():
    model = Model()
    y = model.state(speed=4.0, lean=0.2, steer=0.1, x=3.0).vector
    states = y[None, :].copy()
    a, b = np.zeros((1, 2)), np.zeros((1, 2))
    front_contacts_of(model, states, a)
    core.front_contacts(states, model.par, b)
    np.testing.assert_array_equal(a, b)
    lo, ref = np.zeros(1), np.zeros(1)
    lowest_heights_of(model, states, lo)
    core.lowest_heights(states, model.par, ref)
    np.testing.assert_array_equal(lo, ref)
