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


def bump_spans(surface) -> np.ndarray:
    """(at, half_length, height) rows of a PROFILE's speed bumps (m), none
    for other kinds."""
    if is_flat(surface) or surface[0] != ss.PROFILE:
        return np.zeros((0, 3))
    return surface[ss.PROFILE_HEADER + int(surface[7]) + 1:].reshape(-1, 3)


def bump_strips(course) -> np.ndarray:
    """Rows (position, normal, colour; world axes) of the paint over each
    speed bump of a PROFILE course, across the road, on the surface (the
    shading of its faces shows the bump's shape)."""
    from bikesim.render.meshes import _strip
    surface = course.surface
    if not len(bump_spans(surface)):
        return np.zeros((0, 9))
    x0, y0, heading = surface[1], surface[2], surface[3]
    half = course.width / 2
    rows = []
    for at, half_length, _ in bump_spans(surface):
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


NEAR = 12.0               # m beyond the road where the ground mesh keeps its fine cells
GROWTH = 1.5              # each cell beyond that this much larger than the one before


def _axis(lo, hi, fine_lo, fine_hi, cell):
    """Sample positions from lo to hi (m): every ``cell`` from fine_lo to
    fine_hi, growing by ``GROWTH`` beyond them (far ground needs few
    triangles, and llvmpipe pays for each)."""
    inner = np.arange(fine_lo, fine_hi + 0.5 * cell, cell)
    outer_hi, outer_lo, step, x = [], [], cell, 0.0
    while inner[-1] + x < hi or inner[0] - x > lo:
        step *= GROWTH
        x += step
        outer_hi.append(min(inner[-1] + x, hi))
        outer_lo.append(max(inner[0] - x, lo))
    return np.unique(np.concatenate([outer_lo, inner, outer_hi]))


def _profile_samples(course):
    """(s, r) sample lines of a PROFILE's ground mesh, m along and right of
    its line: every ``CELL`` m near the road, and every 0.1 m over each
    speed bump (a coarse cell's chord would cut through a bump's top or
    poke out of its feet), coarser further out."""
    road, half = course.road, course.width / 2 + NEAR
    s = [_axis(-MESH_MARGIN, road.length + MESH_MARGIN, -NEAR, road.length + NEAR, CELL)]
    for at, half_length, _ in bump_spans(course.surface):
        s.append(np.arange(at - half_length, at + half_length + 0.1, 0.1))
    r = _axis(-MESH_MARGIN, MESH_MARGIN, -half, half, CELL)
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
    road = course.road
    x0, x1, y0, y1 = _extent(course)
    cell = max(CELL, math.sqrt((x1 - x0) * (y1 - y0) / MESH_CELLS))
    near = course.width / 2 + NEAR
    xs = _axis(x0, x1, road.x.min() - near, road.x.max() + near, cell)
    ys = _axis(y0, y1, road.y.min() - near, road.y.max() + near, cell)
    return np.meshgrid(xs, ys, indexing="ij")


def ground_mesh(course):
    """The ground round the course on its surface, as an indexed mesh:
    (vertices, float32 rows of world position and normal; indices, int32,
    three a triangle, counter-clockwise seen from above). A PROFILE's in
    cells along and across its line (fine over its bumps), any other's in
    cells of ``CELL`` m (coarser if more than ``MESH_CELLS``); the normals
    are the surface's. Shared vertices: llvmpipe lights each once, not six
    times."""
    gx, gy = _grid_points(course)
    nx, ny = gx.shape
    j = jets(course.surface, gx.ravel(), gy.ravel())
    vertices = np.hstack([np.stack([gx.ravel(), j[:, 0], gy.ravel()], axis=1),
                          world_normals(j)])
    node = np.arange(nx * ny).reshape(nx, ny)
    a, b = node[:-1, :-1].ravel(), node[1:, :-1].ravel()
    c, d = node[1:, 1:].ravel(), node[:-1, 1:].ravel()
    tris = np.stack([np.stack([a, b, c], axis=1), np.stack([a, c, d], axis=1)],
                    axis=1).reshape(-1, 3)
    p = vertices[:, :3]
    up = np.cross(p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]])[:, 1]
    tris[up < 0] = tris[up < 0][:, [0, 2, 1]]
    return (np.ascontiguousarray(vertices, dtype=np.float32),
            np.ascontiguousarray(tris.ravel(), dtype=np.int32))


CONTOUR = 0.1             # m of height between the terrain's contour lines (1.7 m apart at 6 %)


def ground_vao(ctx, program, course):
    """A vertex array of the course's ground mesh for the terrain shader."""
    vertices, indices = ground_mesh(course)
    return ctx.vertex_array(program, [(ctx.buffer(vertices.tobytes()), "3f 3f", "in_pos",
                                       "in_normal")], index_buffer=ctx.buffer(indices.tobytes()),
                            index_element_size=4)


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
