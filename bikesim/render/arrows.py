"""Arrows for a class: the contact forces on each wheel, the rider's steer
torque as the force couple of the hands on the grips, and a push.

World frame of kinematics.py (Y up). Each arrow is (tail, head, colour);
lengths are to scale: FORCE_SCALE metres per newton (a wheel's load is half
a metre or so), the push at PUSH_SCALE, the grips' forces at GRIP_SCALE.
"""

from __future__ import annotations

import numpy as np

from bikesim.physics import core

FORCE_SCALE = 1.0 / 1000.0        # m per N: contact forces
PUSH_SCALE = 1.0 / 200.0          # m per N: a push
GRIP_SCALE = 1.0 / 10.0           # m per N: the hands' force couple
GRIP_SPAN = 0.56                  # m between the grips (meshes._layout)
CONTACT = (1.0, 0.85, 0.1)
PUSH = (0.95, 0.15, 0.15)
HANDS = (0.2, 0.55, 1.0)
UP = np.array([0.0, 1.0, 0.0])


def _unit(v):
    n = np.linalg.norm(v)
    return v / n if n > 1e-12 else v


def contact_force(wheel_pose, contact, longitudinal, lateral, normal):
    """(tail, head) of a wheel's contact force, given in its ground frame
    (longitudinal forward, lateral right, normal up), drawn from the
    contact point."""
    axle = wheel_pose[:3, 1]                   # the wheel's local y, to its right
    forward = _unit(np.cross(UP, axle))
    right = np.cross(forward, UP)
    force = longitudinal * forward + lateral * right + normal * UP
    return contact, contact + FORCE_SCALE * force


def arrows(y, out, u, poses, params) -> list:
    """The arrows for state y with its outputs out and inputs u."""
    result = []
    if np.all(np.isfinite(out[core.OUT_REAR_LONGITUDINAL:core.OUT_FRONT_NORMAL + 1])):
        for pose, contact, first in ((poses.rear_wheel, poses.rear_contact,
                                      core.OUT_REAR_LONGITUDINAL),
                                     (poses.front_wheel, poses.front_contact,
                                      core.OUT_FRONT_LONGITUDINAL)):
            tail, head = contact_force(pose, contact, *out[first:first + 3])
            result.append((tail, head, CONTACT))
    push = u[core.IN_LATERAL_FORCE]
    if abs(push) > 1e-9:
        b = params.bicycle
        point = (poses.rear_frame @ np.array([params.push_x, 0.0, params.push_z + b.rR,
                                              1.0]))[:3]
        yaw = y[core.YAW]
        right = np.array([-np.sin(yaw), 0.0, np.cos(yaw)])
        # the arrow ends at the point it pushes, coming from where it pushes from
        result.append((point - PUSH_SCALE * push * right, point, PUSH))
    torque = out[core.OUT_STEER_TORQUE]
    if np.isfinite(torque) and abs(torque) > 1e-6:
        from bikesim.render import meshes
        pts = meshes.rider_points(params)
        forward = poses.front_frame[:3, 0]
        # a torque steering right (positive) pulls the right grip back and
        # pushes the left one forward
        grip_force = torque / GRIP_SPAN
        for name, sign in (("grip_right", -1.0), ("grip_left", 1.0)):
            grip = (poses.front_frame @ np.append(pts[name], 1.0))[:3]
            result.append((grip, grip + sign * GRIP_SCALE * grip_force * forward, HANDS))
    return result
