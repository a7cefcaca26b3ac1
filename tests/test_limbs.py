"""The rider drawn right: hands on the grips at any steer the stop allows,
feet on pedals that turn with the rear wheel, a first-person view that shows
the bar, the hands and the road, a chase camera at a steady distance and a
shadow that follows the lean."""
import dataclasses
import math

import numpy as np
import pytest

from bikesim.physics import core
from bikesim.physics.model import Model
from bikesim.render import kinematics, meshes
from bikesim.render.camera import Camera
from bikesim.render.limbs import GEAR_RATIO, CRANK, RiderRig
from bikesim.render.scene import Renderer, create_offscreen_context, project, read_pixels

SIZE = (480, 320)


@pytest.fixture(scope="module")
def bike():
    return Model()


@pytest.fixture(scope="module")
def rig(bike):
    return RiderRig(bike.params)


@pytest.fixture(scope="module")
def gl():
    ctx = create_offscreen_context()
    return ctx, ctx.framebuffer(color_attachments=[ctx.texture(SIZE, 3)])


def world(T, p):
    return (T @ np.append(p, 1.0))[:3]


def lengths(limb):
    return (np.linalg.norm(limb.joint - limb.root), np.linalg.norm(limb.end - limb.joint))


@pytest.mark.parametrize("lean", [0.0, 0.35])
def test_hands_hold_the_grips_at_any_steer_and_upper_body_lean(bike, rig, lean):
    stop = bike.params.steer_stop.angle
    for steer in np.linspace(-stop, stop, 7):
        for upper in (-0.4, 0.0, 0.4):
            y = bike.state(speed=4.0, lean=lean, steer=steer, upper_lean=upper).vector
            p = kinematics.poses(y, bike.params)
            arms = [limb for limb in rig.limbs(y, p) if limb.colour == meshes.TORSO]
            assert len(arms) == 2
            for limb, name in zip(arms, ("right", "left")):
                grip = world(p.front_frame, rig.points[f"grip_{name}"])
                shoulder = world(p.upper_body, rig.points[f"shoulder_{name}"])
                assert np.linalg.norm(limb.end - grip) < 1e-3
                assert np.linalg.norm(limb.root - shoulder) < 1e-3
                # the arm is its own length: the hand reaches the grip
                # rather than the chain pointing at it and falling short
                upper_arm, forearm = lengths(limb)
                assert abs(upper_arm - rig.upper_arm) < 1e-3, (steer, upper)
                assert abs(forearm - rig.forearm) < 1e-3, (steer, upper)
                # elbows below the shoulders, never through the chest
                up = -p.rear_frame[:3, 2]
                assert np.dot(limb.joint - limb.root, up) < 0


def test_the_hands_turn_with_the_bar(bike, rig):
    ends = {}
    for steer in (-0.5, 0.5):
        y = bike.state(speed=4.0, steer=steer).vector
        arms = [m for m in rig.limbs(y, kinematics.poses(y, bike.params))
                if m.colour == meshes.TORSO]
        ends[steer] = arms[0].end                      # right hand
    # steering right (positive, Meijaard) pulls the right grip back
    forward = np.array([1.0, 0.0, 0.0])                # heading 0: world +X
    assert np.dot(ends[0.5] - ends[-0.5], forward) < -0.05


def test_pedals_turn_with_the_rear_wheel_through_the_gear(bike, rig):
    base = bike.state(speed=4.0).vector
    for wheel in np.linspace(0.0, 2 * math.pi * GEAR_RATIO, 37):
        y = base.copy()
        y[core.REAR_WHEEL] = wheel
        p = kinematics.poses(y, bike.params)
        (_, right), (_, left) = rig.cranks(y, p)
        bb = world(p.rear_frame, rig.points["bottom_bracket"])
        # the crank's angle in the rear frame is the wheel's over the gear
        local = np.linalg.inv(p.rear_frame) @ np.append(right, 1.0)
        rel = local[:3] - rig.points["bottom_bracket"]
        assert abs(math.hypot(rel[0], rel[2]) - CRANK) < 1e-9
        expected = wheel / GEAR_RATIO
        got = math.atan2(rel[2], rel[0])
        assert abs((got - expected + math.pi) % (2 * math.pi) - math.pi) < 1e-9
        # the two cranks are opposite
        mid = 0.5 * (right + left)
        assert np.linalg.norm(mid - bb) < 1e-9
        legs = [m for m in rig.limbs(y, p) if m.colour == meshes.LEGS]
        for leg, pedal in zip(legs, (right, left)):
            assert np.linalg.norm(leg.end - pedal) < 1e-9          # foot on it
            thigh, shin = lengths(leg)
            assert abs(thigh - rig.thigh) < 1e-3 and abs(shin - rig.shin) < 1e-3
            fwd = p.rear_frame[:3, 0]
            assert np.dot(leg.joint - leg.root, fwd) > 0          # knees forward


def test_the_cranks_turn_forward_as_the_bicycle_rolls_forward(bike, rig):
    """At the top of its circle a pedal moves forward as the wheel turns
    forward, like the top of the tyre (relative to the axle)."""
    def top_motion(point_of):
        a, b = [point_of(w) for w in (0.0, 1e-4)]
        return np.dot(b - a, np.array([1.0, 0.0, 0.0]))

    def wheel_top(w):
        y = bike.state(speed=4.0).vector
        y[core.REAR_WHEEL] = w
        p = kinematics.poses(y, bike.params)
        return world(p.rear_wheel, np.array([0.0, 0.0, -bike.params.bicycle.rR]))

    def pedal_top(w):
        y = bike.state(speed=4.0).vector
        # the rear wheel angle that puts the right crank straight up
        y[core.REAR_WHEEL] = GEAR_RATIO * (-math.pi / 2) + w
        p = kinematics.poses(y, bike.params)
        return rig.cranks(y, p)[0][1]

    assert top_motion(wheel_top) > 0
    assert top_motion(pedal_top) > 0


def test_the_head_sits_on_a_neck_not_above_the_torso(bike):
    params = bike.params
    L = meshes._layout(params)
    head = meshes.head_centre(params)
    # the torso capsule (radius 0.13) ends 0.13 past the shoulder point; the
    # head sphere (radius 0.11) overlaps it by no more than a centimetre
    gap = np.dot(head - L["shoulder"], L["up"]) - 0.13 - 0.11
    assert -0.02 < gap <= 0.0
    assert meshes.bicycle_meshes(params)["upper_body"].shape[0] > 0


def test_a_riderless_bicycle_has_no_limbs(bike):
    params = dataclasses.replace(bike.params,
                                 rider=dataclasses.replace(bike.params.rider, mass=0.0))
    rig = RiderRig(params)
    y = bike.state(speed=3.0).vector
    assert rig.limbs(y, kinematics.poses(y, params)) == []


def colour_mask(img, colour):
    target = np.round(np.array(colour) * 255)
    return (np.abs(img.astype(int) - target).max(axis=2) <= 2)


def test_the_limbs_are_drawn_where_they_are(gl, bike, rig):
    ctx, target = gl
    r = Renderer(ctx, bike.params, SIZE)
    cam = Camera(bike.params, "orbit")
    y = bike.state(speed=4.0, steer=0.4).vector
    p = r.render(y, cam, target, mask=True, only=("limbs",))
    img = read_pixels(target, SIZE)
    drawn = img.max(axis=2) > 0
    assert 0.002 < drawn.mean() < 0.2
    for limb in rig.limbs(y, p):
        for point in (limb.joint, limb.end):
            c, row = (int(round(v)) for v in project(point, cam, p, SIZE))
            assert drawn[max(row - 3, 0):row + 4, max(c - 3, 0):c + 4].any()


def test_first_person_shows_the_bar_the_hands_and_the_road(gl, bike):
    ctx, target = gl
    r = Renderer(ctx, bike.params, SIZE)
    cam = Camera(bike.params, "first_person")
    y = bike.state(speed=5.0).vector
    p = r.render(y, cam, target, mask=True)
    img = read_pixels(target, SIZE)
    lower = img[SIZE[1] // 2:]
    assert colour_mask(lower, meshes.SKIN).sum() > 50          # the hands
    assert colour_mask(lower, meshes.BAR).sum() > 50           # the bar
    # the road ahead: ground points 5 and 30 m ahead are in the picture,
    # above the bar (rows grow downward)
    for ahead in (5.0, 30.0):
        col, row = project(np.array([ahead, 0.0, 0.0]), cam, p, SIZE)
        assert 0 < col < SIZE[0] and 0 < row < SIZE[1] * 0.6, ahead
    assert not img[: SIZE[1] // 4].any(axis=2).mean() > 0.2    # sky, not body


def test_the_chase_camera_keeps_its_distance_at_speed(bike):
    cam = Camera(bike.params, "chase")
    distances = {}
    for speed in (1.0, 5.0, 10.0):
        cam.heading = None
        for k in range(120):                                   # 2 s at 60 fps
            x = speed * k / 60.0
            y = bike.state(speed=speed, x=x).vector
            p = kinematics.poses(y, bike.params)
            cam.update(p, 1 / 60)
        _, _, eye = cam.matrices(p, 16 / 9)
        centre = 0.5 * (p.rear_contact + p.front_contact)
        distances[speed] = np.linalg.norm(np.asarray(eye) - centre)
    assert max(distances.values()) - min(distances.values()) < 0.01, distances


def test_the_shadow_moves_with_the_lean(bike):
    r = Renderer.__new__(Renderer)            # shadow_centre needs params only
    r.params = bike.params
    side = {}
    for lean in (-0.4, 0.0, 0.4):
        p = kinematics.poses(bike.state(lean=lean).vector, bike.params)
        c = r.shadow_centre(p)
        contact_line = 0.5 * (p.rear_contact + p.front_contact)
        side[lean] = c[2] - contact_line[2]                    # world Z = right
        assert abs(c[1]) < 1e-12                               # on the ground
    assert abs(side[0.0]) < 0.01
    # leaning right (positive) moves the shadow right, as far as left
    assert side[0.4] > 0.2 and side[-0.4] < -0.2
    assert abs(side[0.4] + side[-0.4]) < 0.02
