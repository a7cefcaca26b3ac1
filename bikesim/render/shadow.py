"""The shadow blob's quad: under the bicycle's mass centre, along the
wheelbase, wider as the bicycle leans, each corner on the ground."""

from __future__ import annotations

import numpy as np

from bikesim.render import terrain

LIFT = 0.025          # m above the ground (a road or a plank)


def blob_rows(centre, poses, surface=None) -> np.ndarray:
    """Two triangles (rows of position and rgba, float32: the blob shader
    takes each corner's (u, v) from rgba.xy) round centre (world), along
    the wheels' contacts of poses, on surface (None: flat)."""
    fwd = poses.front_contact - poses.rear_contact
    length = np.linalg.norm(fwd)
    fwd = fwd / length if length > 0 else np.array([1.0, 0, 0])
    side = np.cross(fwd, [0.0, 1.0, 0.0])
    # wider as the bicycle leans over (its shadow lies across the ground)
    lean_out = abs(np.dot(centre - 0.5 * (poses.rear_contact + poses.front_contact), side))
    a, b = 0.5 * length + 0.35, 0.35 + lean_out
    corners = [centre - a * fwd - b * side, centre + a * fwd - b * side,
               centre + a * fwd + b * side, centre - a * fwd + b * side]
    if not terrain.is_flat(surface):               # each corner on the terrain
        under = terrain.jets(surface, [p[0] for p in corners], [p[2] for p in corners])[:, 0]
        corners = [np.array([p[0], h, p[2]]) for p, h in zip(corners, under)]
    lift = np.array([0.0, LIFT, 0.0])
    # counter-clockwise seen from above; fading out from the centre
    uv = {0: (-1, -1), 1: (1, -1), 2: (1, 1), 3: (-1, 1)}
    return np.array([np.concatenate([corners[i] + lift, uv[i], (0.0, 0.0)])
                     for i in (0, 2, 1, 0, 3, 2)], "f4")
