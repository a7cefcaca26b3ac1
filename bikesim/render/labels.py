"""Part labels for a class: where each body of the model is, named.

World points (kinematics.py's frame) of the parts the model is made of:
the two wheels and their contact points, the rear frame (with the rider's
lower body), the front frame (fork and bar), the steer axis and the rider's
upper body; the HUD writes each name beside the point it projects to.
"""

from __future__ import annotations

import numpy as np

from bikesim.render import meshes


def _world(T, p):
    return (T @ np.append(np.asarray(p, float), 1.0))[:3]


def part_points(poses, params) -> list:
    """[(name, world point)] for the state whose poses are given."""
    b, r = params.bicycle, params.rider
    L = meshes._layout(params)
    out = [("rear wheel", poses.rear_wheel[:3, 3]), ("front wheel", poses.front_wheel[:3, 3]),
           ("rear contact", poses.rear_contact), ("front contact", poses.front_contact),
           ("rear frame", _world(poses.rear_frame, L["bb"] + 0.5 * (L["hip"] - L["bb"]))),
           ("front frame (fork, bar)", _world(poses.front_frame, L["bar_point"])),
           ("steer axis", _world(poses.front_frame, L["head_top"]))]
    if r.mass > 0:
        out.append(("upper body", _world(poses.upper_body, (r.x, 0.0, r.z + b.rR))))
    return out


def label_overlays(hud, poses, params, camera, size) -> list:
    """The HUD's name tags for the parts, placed where the camera sees them."""
    from bikesim.render.scene import project
    return hud.labels([(name, project(p, camera, poses, size))
                       for name, p in part_points(poses, params)], size)
