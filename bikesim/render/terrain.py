"""The terrain as the scene sees it: heights, normals and grades of a
course's surface (bikesim.physics.surface_splines and
bikesim.physics.surface), and the ground mesh that follows them.

World axes as kinematics.py: X = x forward, Y = height (= h = -z), Z = y
right. The surface's normal, up, is (-h_x, 1, -h_y) normalised.
"""

from __future__ import annotations

import math

import numpy as np

from bikesim.physics import surface_splines as ss

FLAT = 0
MESH_CELLS = 60_000       # cells of the ground mesh (two triangles each; 13 MB at most)
MESH_MARGIN = 120.0       # m of ground beyond the road either side
CELL = 2.0                # m: the ground mesh's cell, coarser on large courses


def is_flat(surface) -> bool:
    """No surface, or kind FLAT: the scene is drawn as it always was."""
    return surface is None or surface[0] == FLAT


def jets(surface, xs, ys) -> np.ndarray:
    """(n, 10) jets (h, h_x, h_y, ...) of surface at ground points (xs, ys),
    m: FLAT is zero; PROFILE and GRID are evaluated here
    (surface_splines); other kinds by bikesim.physics.surface.height_jet."""
    xs, ys = np.atleast_1d(np.asarray(xs, float)), np.atleast_1d(np.asarray(ys, float))
    if is_flat(surface):
        return np.zeros((len(xs), ss.JET_SIZE))
    if surface[0] in (ss.PROFILE, ss.GRID):
        return ss.jets(surface, xs, ys)
    from bikesim.physics.surface import height_jet      # the terrain part's kinds
    out = np.zeros((len(xs), ss.JET_SIZE))
    for k in range(len(xs)):
        height_jet(surface, xs[k], ys[k], out[k])
    return out


def height(surface, x, y) -> float:
    """h (m, up) at ground point (x, y)."""
    return 0.0 if is_flat(surface) else float(jets(surface, [x], [y])[0, 0])


def grade(surface, x, y, heading) -> float:
    """The slope along heading (rad, as yaw) at (x, y): dh/ds, m per m
    (0.06: climbing 6 %)."""
    if is_flat(surface):
        return 0.0
    j = jets(surface, [x], [y])[0]
    return float(j[1] * math.cos(heading) + j[2] * math.sin(heading))


def world_normals(j) -> np.ndarray:
    """Unit up normals in world axes from jets (n, 10)."""
    n = np.stack([-j[:, 1], np.ones(len(j)), -j[:, 2]], axis=1)
    return n / np.linalg.norm(n, axis=1)[:, None]


def drape(rows, surface, lift=True) -> np.ndarray:
    """Mesh rows (world axes: position, normal, colour) laid on the
    surface: each vertex raised by h where it stands and its normal the
    surface's (for ground-hugging strips: roads, lines)."""
    if is_flat(surface) or len(rows) == 0:
        return rows
    out = np.array(rows, float)
    j = jets(surface, out[:, 0], out[:, 2])
    if lift:
        out[:, 1] += j[:, 0]
    out[:, 3:6] = world_normals(j)
    return out


BUMP_COLOUR = (0.90, 0.74, 0.16)   # a speed bump's paint


def bump_strips(course) -> np.ndarray:
    """Rows (position, normal, colour; world axes) of the paint over each
    speed bump of a PROFILE course, across the road, on the surface (the
    shading of its faces shows the bump's shape)."""
    from bikesim.render.meshes import _strip
    surface = course.surface
    if is_flat(surface) or surface[0] != ss.PROFILE:
        return np.zeros((0, 9))
    n = int(surface[7])
    x0, y0, heading = surface[1], surface[2], surface[3]
    half = course.width / 2
    rows = []
    for at, half_length, _ in surface[ss.PROFILE_HEADER + n + 1:].reshape(-1, 3):
        s = np.arange(at - half_length, at + half_length + 0.05, 0.1)
        xs, ys = x0 + s * math.cos(heading), y0 + s * math.sin(heading)
        rows.append(drape(_strip(xs, ys, np.full_like(s, heading), -half, half, 0.014,
                                 BUMP_COLOUR), surface))
    return np.vstack(rows) if rows else np.zeros((0, 9))


def _extent(course):
    """(x0, x1, y0, y1), m: the ground the mesh covers."""
    road = course.road
    return (road.x.min() - MESH_MARGIN, road.x.max() + MESH_MARGIN,
            road.y.min() - MESH_MARGIN, road.y.max() + MESH_MARGIN)


def _profile_samples(course):
    """(s, r) sample lines of a PROFILE's ground mesh, m along and right of
    its line: every ``CELL`` m, and every 0.1 m over each speed bump (a
    coarse cell's chord would cut through a bump's top or poke out of its
    feet)."""
    surface, road = course.surface, course.road
    n = int(surface[7])
    bumps = surface[ss.PROFILE_HEADER + n + 1:].reshape(-1, 3)
    s = [np.arange(-MESH_MARGIN, road.length + MESH_MARGIN + CELL, CELL)]
    for at, half, _ in bumps:
        s.append(np.arange(at - half, at + half + 0.1, 0.1))
    r = np.arange(-MESH_MARGIN, MESH_MARGIN + CELL, 2 * CELL)
    s = np.unique(np.concatenate(s))
    return s[np.concatenate([[True], np.diff(s) > 0.05])], r    # no sliver cells


def _grid_points(course):
    """(gx, gy) of the ground mesh's vertices, m, frame N, each (n, m)."""
    surface = course.surface
    if surface[0] == ss.PROFILE:
        s, r = _profile_samples(course)
        x0, y0, heading = surface[1], surface[2], surface[3]
        gs, gr = np.meshgrid(s, r, indexing="ij")
        c, sn = math.cos(heading), math.sin(heading)
        return x0 + c * gs - sn * gr, y0 + sn * gs + c * gr
    x0, x1, y0, y1 = _extent(course)
    cell = max(CELL, math.sqrt((x1 - x0) * (y1 - y0) / MESH_CELLS))
    xs = np.linspace(x0, x1, int(math.ceil((x1 - x0) / cell)) + 1)
    ys = np.linspace(y0, y1, int(math.ceil((y1 - y0) / cell)) + 1)
    return np.meshgrid(xs, ys, indexing="ij")


def ground_mesh(course) -> np.ndarray:
    """Triangles (rows of position and normal, world axes, float32) of
    the ground round the course, on its surface: a PROFILE's in cells
    along and across its line (fine over its bumps), any other's in
    cells of ``CELL`` m (coarser if more than ``MESH_CELLS``); normals
    from the surface."""
    gx, gy = _grid_points(course)
    shape = gx.shape
    j = jets(course.surface, gx.ravel(), gy.ravel())
    pos = np.stack([gx.ravel(), j[:, 0], gy.ravel()], axis=1).reshape(*shape, 3)
    nrm = world_normals(j).reshape(*shape, 3)
    a, b = pos[:-1, :-1], pos[1:, :-1]
    c, d = pos[1:, 1:], pos[:-1, 1:]
    na, nb, nc, nd = nrm[:-1, :-1], nrm[1:, :-1], nrm[1:, 1:], nrm[:-1, 1:]
    p = np.stack([a, b, c, a, c, d], axis=2).reshape(-1, 3)
    n = np.stack([na, nb, nc, na, nc, nd], axis=2).reshape(-1, 3)
    rows = np.hstack([p, n])
    # counter-clockwise seen from above (the side the normals face)
    t = rows.reshape(-1, 3, 6)
    geo = np.cross(t[:, 1, :3] - t[:, 0, :3], t[:, 2, :3] - t[:, 0, :3])
    flip = geo[:, 1] < 0
    t[flip, 1], t[flip, 2] = t[flip, 2].copy(), t[flip, 1].copy()
    return np.ascontiguousarray(t.reshape(-1, 6), dtype=np.float32)


CONTOUR = 0.1             # m of height between the terrain's contour lines (1.7 m apart at 6 %)


def ground_vao(ctx, program, course):
    """A vertex array of the course's ground mesh for the terrain shader."""
    rows = ground_mesh(course)
    return ctx.vertex_array(program, [(ctx.buffer(rows.tobytes()), "3f 3f", "in_pos",
                                       "in_normal")])


def draw_ground(program, vao, texture, mvp_bytes, light, eye, fog_colour):
    """Draw the ground mesh (shaders/terrain.*): the flat ground's texture,
    lit by the surface's normals, with contour lines every ``CONTOUR`` m."""
    import moderngl
    program["mvp"].write(mvp_bytes)
    program["light_dir"].value = tuple(light)
    program["eye"].value = tuple(eye)
    program["fog_colour"].value = tuple(fog_colour)
    program["contour"].value = CONTOUR
    texture.use(0)
    program["tex"].value = 0
    vao.render(moderngl.TRIANGLES)
