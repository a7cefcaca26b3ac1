"""Meshes of the bicycle and rider, built from the parameters.

Each body gets one triangle list in its local coordinates (see
kinematics.py: benchmark axes x forward, y right, z down; rear frame, front
frame and upper body relative to the nominal rear axle, wheels relative to
their centre), with per-vertex normal and colour: float32 rows of
(x, y, z, nx, ny, nz, r, g, b). The benchmark parameters say where the
axles, the steer axis and the mass centres are; tube layout, rider limbs and
sizes are plausible shapes placed from those.
"""

from __future__ import annotations

import math

import numpy as np

from bikesim.render import terrain

FRAME = (0.78, 0.10, 0.09)
FORK = (0.55, 0.06, 0.06)
TYRE = (0.08, 0.08, 0.09)
RIM = (0.75, 0.76, 0.78)
SPOKE = (0.55, 0.56, 0.58)
MARK = (1.0, 0.80, 0.05)
BAR = (0.15, 0.15, 0.16)
TORSO = (0.13, 0.36, 0.75)
LEGS = (0.10, 0.17, 0.35)
SKIN = (0.93, 0.75, 0.62)
SADDLE = (0.1, 0.1, 0.1)

# the colours a bicycle or rider pixel can have (before lighting), for tests
BODY_COLOURS = (FRAME, FORK, TYRE, RIM, SPOKE, MARK, BAR, TORSO, LEGS, SKIN, SADDLE)


def _frame_for(axis):
    """Two unit vectors perpendicular to axis."""
    axis = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(axis, u)


def _tris(quads_pos, quads_nrm, colour):
    """Triangles from quads (k, 4, 3) -> rows."""
    idx = [0, 1, 2, 0, 2, 3]
    p = quads_pos[:, idx].reshape(-1, 3)
    n = quads_nrm[:, idx].reshape(-1, 3)
    c = np.broadcast_to(np.asarray(colour, float), p.shape)
    return np.hstack([p, n, c])


def tube(p0, p1, radius, colour, segments=10):
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    u, v = _frame_for(p1 - p0)
    a = np.linspace(0, 2 * np.pi, segments + 1)
    ring = np.cos(a)[:, None] * u + np.sin(a)[:, None] * v      # (s+1, 3)
    quads_p, quads_n = [], []
    for i in range(segments):
        n0, n1 = ring[i], ring[i + 1]
        quads_p.append([p0 + radius * n0, p1 + radius * n0, p1 + radius * n1,
                        p0 + radius * n1])
        quads_n.append([n0, n0, n1, n1])
    return _tris(np.array(quads_p), np.array(quads_n), colour)


def sphere(centre, radius, colour, rings=8, segments=12):
    c = np.asarray(centre, float)
    th = np.linspace(0, np.pi, rings + 1)
    ph = np.linspace(0, 2 * np.pi, segments + 1)

    def n(t, p):
        return np.array([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)])
    qp, qn = [], []
    for i in range(rings):
        for j in range(segments):
            ns = [n(th[i], ph[j]), n(th[i + 1], ph[j]), n(th[i + 1], ph[j + 1]),
                  n(th[i], ph[j + 1])]
            qp.append([c + radius * x for x in ns])
            qn.append(ns)
    return _tris(np.array(qp), np.array(qn), colour)


def capsule(p0, p1, radius, colour):
    return np.vstack([tube(p0, p1, radius, colour), sphere(p0, radius, colour),
                      sphere(p1, radius, colour)])


def box(centre, half, colour):
    c, h = np.asarray(centre, float), np.asarray(half, float)
    qp, qn = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            nrm = np.zeros(3)
            nrm[axis] = sign
            a, b = [(axis + 1) % 3, (axis + 2) % 3]
            corners = []
            for da, db in ((-1, -1), (1, -1), (1, 1), (-1, 1)) if sign > 0 else \
                    ((-1, -1), (-1, 1), (1, 1), (1, -1)):
                p = c.copy()
                p[axis] += sign * h[axis]
                p[a] += da * h[a]
                p[b] += db * h[b]
                corners.append(p)
            qp.append(corners)
            qn.append([nrm] * 4)
    return _tris(np.array(qp), np.array(qn), colour)


def wheel(radius, tyre=0.022, spokes=16):
    """A wheel in the x-z plane (axle along y), centre at the origin: tyre
    (torus) with a coloured sector so rotation shows, rim, spokes, hub."""
    major, minor = 48, 8
    a = 2 * np.pi * np.arange(major + 1) / major
    b = 2 * np.pi * np.arange(minor + 1) / minor
    radial = np.stack([np.cos(a), np.zeros_like(a), np.sin(a)], axis=1)      # (major+1, 3)
    nrm = (np.cos(b)[None, :, None] * radial[:, None, :]
           + np.sin(b)[None, :, None] * np.array([0.0, 1.0, 0.0]))         # (major+1, minor+1, 3)
    pos = (radius - tyre) * radial[:, None, :] + tyre * nrm
    i, j = np.meshgrid(np.arange(major), np.arange(minor), indexing="ij")
    corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
    qp = np.stack([pos[ci, cj] for ci, cj in corners], axis=2).reshape(-1, 4, 3)
    qn = np.stack([nrm[ci, cj] for ci, cj in corners], axis=2).reshape(-1, 4, 3)
    marked = (i < 3).reshape(-1)          # a coloured sector, so rotation shows
    rows = [_tris(qp[marked], qn[marked], MARK), _tris(qp[~marked], qn[~marked], TYRE)]
    rim_r = radius - 2 * tyre
    for k in range(spokes):
        a = 2 * np.pi * k / spokes
        side = 0.03 if k % 2 else -0.03
        rows.append(tube([0, side, 0], [rim_r * np.cos(a), 0, rim_r * np.sin(a)],
                         0.0025, SPOKE, segments=4))
    for k in range(major):
        a0, a1 = 2 * np.pi * k / major, 2 * np.pi * (k + 1) / major
        rows.append(tube([rim_r * np.cos(a0), 0, rim_r * np.sin(a0)],
                         [rim_r * np.cos(a1), 0, rim_r * np.sin(a1)], 0.008, RIM,
                         segments=5))
    rows.append(tube([0, -0.05, 0], [0, 0.05, 0], 0.02, RIM))
    return np.vstack(rows)


def _layout(params):
    """Where the frame's tubes and the rider's joints go (local coordinates
    of the body each belongs to, see kinematics.py)."""
    b, r = params.bicycle, params.rider
    rR, rF, lam = b.rR, b.rF, b.lam

    def P(x, z, y=0.0):          # benchmark point -> local (rel. rear axle)
        return np.array([x, y, z + rR])

    def on_axis(h):               # steer-axis point at height h above ground
        return P(b.w + b.c - h * math.tan(lam), -h)

    crown_h = 2 * rF + 0.04
    L = dict(P=P, head_bottom=on_axis(crown_h), head_top=on_axis(crown_h + 0.16),
             bar_point=on_axis(crown_h + 0.26), bb=P(0.4 * b.w, -0.9 * rR),
             front_axle=P(b.w, -rF))
    L["hip"] = P(r.hip_x, r.hip_z) if r.mass > 0 else P(0.3 * b.w, -0.9)
    L["grips"] = [L["bar_point"] + np.array([-0.05, s, 0.0]) for s in (-0.28, 0.28)]
    if r.mass > 0:
        up = P(r.x, r.z) - L["hip"]
        L["shoulder"] = L["hip"] + 2.0 * up
        L["up"] = up / np.linalg.norm(up)
    return L


def rider_points(params) -> dict:
    """The rider's joints where the limbs attach (limbs.py): shoulders
    (upper-body local), grips (front-frame local), hips and the bottom
    bracket (rear-frame local)."""
    L = _layout(params)
    pts = {"grip_left": L["grips"][0], "grip_right": L["grips"][1],
           "bottom_bracket": L["bb"],
           "hip_left": L["hip"] + np.array([0.0, -0.10, 0.0]),
           "hip_right": L["hip"] + np.array([0.0, 0.10, 0.0])}
    if "shoulder" in L:
        for name, side in (("left", -0.19), ("right", 0.19)):
            pts[f"shoulder_{name}"] = L["shoulder"] + np.array([0.0, side, 0.0])
    return pts


def bicycle_meshes(params) -> dict:
    """Body name -> vertex rows (float32), for rear_frame, upper_body,
    front_frame, rear_wheel, front_wheel. The arms and legs, which join
    two bodies, are posed every frame (limbs.py)."""
    b, r = params.bicycle, params.rider
    L = _layout(params)
    bb, hip, head_bottom, head_top = L["bb"], L["hip"], L["head_bottom"], L["head_top"]
    saddle = hip + np.array([0.0, 0.0, 0.04])
    seat_join = bb + 0.8 * (saddle - bb)
    axle = np.zeros(3)
    frame = [
        tube(bb, saddle, 0.017, FRAME), tube(seat_join, head_top, 0.016, FRAME),
        tube(bb, head_bottom, 0.02, FRAME), tube(head_bottom, head_top, 0.022, FRAME),
        box(saddle + np.array([-0.02, 0, -0.015]), [0.12, 0.07, 0.02], SADDLE),
        tube(bb + [0, -0.06, 0], bb + [0, 0.06, 0], 0.022, FRAME),      # bottom bracket
    ]
    for side in (-0.06, 0.06):
        frame.append(tube(bb + [0, side / 2, 0], axle + [0, side, 0], 0.011, FRAME))
        frame.append(tube(seat_join + [0, side / 3, 0], axle + [0, side, 0], 0.010, FRAME))
    meshes = {"rear_frame": np.vstack(frame)}

    bar_point, front_axle, grips = L["bar_point"], L["front_axle"], L["grips"]
    fork = [tube(head_bottom, bar_point, 0.014, FORK)]
    for side in (-0.055, 0.055):
        fork.append(tube(head_bottom + [0, side, 0], front_axle + [0, side, 0], 0.012, FORK))
    fork.append(tube(head_bottom + [0, -0.06, 0], head_bottom + [0, 0.06, 0], 0.015, FORK))
    fork.append(tube(grips[0], grips[1], 0.012, BAR))
    meshes["front_frame"] = np.vstack(fork)

    if r.mass > 0:
        shoulder, up = L["shoulder"], L["up"]
        head = head_centre(params)
        upper = [capsule(hip, shoulder, 0.13, TORSO),
                 capsule(shoulder + 0.06 * up, head - 0.05 * up, 0.05, SKIN),     # neck
                 sphere(head, 0.11, SKIN)]
        for s in (-0.19, 0.19):                  # shoulder joints, under the sleeves
            upper.append(sphere(shoulder + np.array([0.0, s, 0.0]), 0.05, TORSO))
        meshes["upper_body"] = np.vstack(upper)
    else:
        meshes["upper_body"] = np.zeros((0, 9))
    meshes["rear_wheel"] = wheel(b.rR)
    meshes["front_wheel"] = wheel(b.rF)
    return {k: np.ascontiguousarray(v, dtype=np.float32) for k, v in meshes.items()}


def head_centre(params) -> np.ndarray:
    """The centre of the rider's head, upper-body local: on the neck, its
    sphere (0.11 m) just touching the torso's top (0.13 m past the
    shoulders)."""
    L = _layout(params)
    return L["shoulder"] + (0.13 + 0.11 - 0.01) * L["up"]


def head_position(params) -> np.ndarray:
    """The rider's eyes in upper-body local coordinates (first person)."""
    b, r = params.bicycle, params.rider
    if r.mass <= 0:
        hip = np.array([r.hip_x, 0.0, r.hip_z + b.rR])
        return hip + np.array([0.1, 0.0, -0.75])
    return head_centre(params) + np.array([0.09, 0.0, -0.02])


def cone(height=0.45, radius=0.14, segments=16):
    """A traffic cone standing on the ground, world axes (Y up), at origin."""
    rows = []
    for i in range(segments):
        a0, a1 = 2 * np.pi * i / segments, 2 * np.pi * (i + 1) / segments
        p0 = np.array([radius * np.cos(a0), 0.0, radius * np.sin(a0)])
        p1 = np.array([radius * np.cos(a1), 0.0, radius * np.sin(a1)])
        tip = np.array([0.0, height, 0.0])
        n0 = np.array([np.cos(a0), radius / height, np.sin(a0)])
        n1 = np.array([np.cos(a1), radius / height, np.sin(a1)])
        n0 /= np.linalg.norm(n0)
        n1 /= np.linalg.norm(n1)
        for p, n in ((p0, n0), (tip, (n0 + n1) / 2), (p1, n1)):
            rows.append(np.concatenate([p, n, (1.0, 0.45, 0.05)]))
    return np.array(rows, dtype=np.float32)


ROAD = (0.33, 0.34, 0.36)
ROAD_EDGE = (0.92, 0.92, 0.88)
PLANK = (0.62, 0.45, 0.26)
TRUNK = (0.40, 0.28, 0.17)
LEAVES = (0.20, 0.45, 0.18)
POST = (0.95, 0.95, 0.95)
POST_TOP = (0.85, 0.12, 0.10)
WALL = (0.82, 0.74, 0.62)
ROOF = (0.55, 0.22, 0.18)


def _ground(x, y, h=0.0):
    """A ground-frame point (x forward, y right) at height h, world axes."""
    return np.array([x, h, y])


def _strip(xs, ys, headings, left, right, height, colour):
    """A flat ribbon along a polyline between offsets left..right (m, right
    positive), facing up."""
    rx, ry = -np.sin(headings), np.cos(headings)
    a = np.stack([xs + left * rx, np.full_like(xs, height), ys + left * ry], axis=1)
    b = np.stack([xs + right * rx, np.full_like(xs, height), ys + right * ry], axis=1)
    quads = np.stack([a[:-1], b[:-1], b[1:], a[1:]], axis=1)
    up = np.broadcast_to([0.0, 1.0, 0.0], quads.shape)
    return _tris(quads, up, colour)


def course_meshes(course) -> np.ndarray:
    """The course's static scenery in world axes (Y up): the road (a plank
    when narrow), edge lines, the cones of gates and single cones, trees,
    distance posts (a red top every 10 m) and buildings."""
    road = course.road
    surface = getattr(course, "surface", None)
    k = max(1, int(round(0.5 / (road.s[1] - road.s[0]))))          # every 0.5 m
    idx = np.arange(0, len(road.s), k)
    # over a speed bump every 0.1 m, so the road follows its shape
    for at, half, _ in terrain.bump_spans(surface):
        fine = np.flatnonzero(np.abs(road.s - at) <= half + 0.1)
        idx = np.union1d(idx, fine[::max(1, k // 5)])
    if road.closed:
        idx = np.append(idx, 0)
    elif idx[-1] != len(road.s) - 1:
        idx = np.append(idx, len(road.s) - 1)
    xs, ys, hs = road.x[idx], road.y[idx], road.heading[idx]
    half = course.width / 2
    rows = []
    # the road and its lines lie on the terrain (vertices raised, normals
    # the surface's); what stands on it is raised by the height at its foot
    if course.width < 0.5:                   # a plank: raised a little, wooden
        rows.append(terrain.drape(_strip(xs, ys, hs, -half, half, 0.02, PLANK), surface))
    else:
        rows.append(terrain.drape(_strip(xs, ys, hs, -half, half, 0.01, ROAD), surface))
        line = min(0.12, 0.1 * course.width)
        for edge in (-half, half - line):
            rows.append(terrain.drape(_strip(xs, ys, hs, edge, edge + line, 0.012,
                                             ROAD_EDGE), surface))
    rows.append(terrain.bump_strips(course))
    cones = list(course.all_cones())
    feet = [(x, y) for x, y in cones] + [(x, y) for x, y in course.trees] + \
        [(x, y) for x, y, _ in course.posts] + [(b.x, b.y) for b in course.buildings]
    lift = iter(terrain.jets(surface, [f[0] for f in feet], [f[1] for f in feet])[:, 0]
                if feet else [])

    def at(x, y, moved=True):
        """The shift of a piece made at the origin (moved) or in place to
        stand on the ground at (x, y)."""
        return np.concatenate([[x if moved else 0.0, next(lift), y if moved else 0.0],
                               [0.0] * 6])
    traffic_cone = cone().astype(float)
    for x, y in cones:
        rows.append(traffic_cone + at(x, y))
    # one tree and one post made at the origin and moved (the same numbers
    # as made in place): thousands of them load in a moment
    tree = np.vstack([tube(_ground(0, 0), _ground(0, 0, 1.6), 0.12, TRUNK, segments=6),
                      sphere(_ground(0, 0, 2.4), 1.1, LEAVES, rings=5, segments=7)])
    post = box(_ground(0, 0, 0.5), [0.05, 0.5, 0.05], POST)
    top = box(_ground(0, 0, 1.08), [0.06, 0.08, 0.06], POST_TOP)
    for x, y in course.trees:
        rows.append(tree + at(x, y))
    for x, y, s in course.posts:
        foot = at(x, y)
        rows.append(post + foot)
        if round(s) % 10 == 0:
            rows.append(top + foot)
    for b in course.buildings:
        foot = at(b.x, b.y, moved=False)
        rows.append(box(_ground(b.x, b.y, b.height / 2), [b.width / 2, b.height / 2,
                                                          b.depth / 2], WALL) + foot)
        rows.append(box(_ground(b.x, b.y, b.height + 0.3), [b.width / 2 + 0.3, 0.3,
                                                            b.depth / 2 + 0.3], ROOF) + foot)
    return np.vstack(rows).astype(np.float32)


def fix_winding(rows: np.ndarray) -> np.ndarray:
    """Order each triangle counter-clockwise seen from where its normals
    point, so that back-face culling keeps the outside."""
    if len(rows) == 0:
        return rows
    t = rows.reshape(-1, 3, rows.shape[1]).copy()
    p = t[:, :, :3]
    geo = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    flip = np.einsum("ij,ij->i", geo, t[:, :, 3:6].sum(axis=1)) < 0
    t[flip, 1], t[flip, 2] = t[flip, 2].copy(), t[flip, 1].copy()
    return t.reshape(-1, rows.shape[1])
