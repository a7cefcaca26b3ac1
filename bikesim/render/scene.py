"""The 3D scene with moderngl: bicycle and rider, ground, sky, shadow,
tyre tracks, course markers; one directional light plus ambient, depth test,
back-face culling, MSAA where available, gamma-correct output.

The renderer only reads states: ``render(y, camera, target)`` draws the state
vector y. It works on a window's context or a standalone EGL one.
"""

from __future__ import annotations

import numpy as np

from bikesim.errors import SetupError
from bikesim.physics import core
from bikesim.render import kinematics, meshes, shadow, terrain
from bikesim.render.backdrop import ground_texture, sky_grid  # noqa: F401  (re-exported)
from bikesim.render.meshes import fix_winding  # noqa: F401  (re-exported)
from bikesim.resources import asset

SHADERS = asset("shaders")
SKY_ZENITH = (0.33, 0.55, 0.85)
HORIZON = (0.80, 0.86, 0.93)
MASK_BACKGROUND = (0.0, 0.0, 0.0)


class RenderError(SetupError):
    """OpenGL is missing, or a shader did not compile: the message says
    which and what to do."""


_SHARED_CONTEXT = None


def create_offscreen_context():
    """The process's standalone EGL context (no display needed). One is
    shared: creating a second would make it current and leave calls on the
    first acting on the wrong context."""
    global _SHARED_CONTEXT
    import moderngl
    if _SHARED_CONTEXT is not None:
        _SHARED_CONTEXT.__enter__()     # make it current again
        return _SHARED_CONTEXT
    try:
        _SHARED_CONTEXT = moderngl.create_standalone_context(backend="egl")
        return _SHARED_CONTEXT
    except Exception as e:      # moderngl raises plain Exceptions here
        raise RenderError(
            f"no OpenGL for offscreen rendering ({e}); bikesim needs OpenGL "
            "3.3 through EGL: on Debian/Ubuntu install libegl1 libgl1 "
            "libgl1-mesa-dri (Mesa's software renderer is enough)") from None


def is_software(ctx) -> bool:
    renderer = ctx.info.get("GL_RENDERER", "").lower()
    return any(k in renderer for k in ("llvmpipe", "softpipe", "swrast"))


def load_program(ctx, name, vertex=None, fragment=None):
    """Compile shaders/NAME.vert and .frag (or the given sources); a
    compile error names the file and gives the GLSL log."""
    vs = vertex if vertex is not None else (SHADERS / f"{name}.vert").read_text()
    fs = fragment if fragment is not None else (SHADERS / f"{name}.frag").read_text()
    try:
        return ctx.program(vertex_shader=vs, fragment_shader=fs)
    except Exception as e:
        raise RenderError(f"shader {SHADERS / name}.vert/.frag failed to "
                          f"compile or link:\n{e}") from None


def _mat(a) -> bytes:
    """numpy 4x4 (row-major maths) -> OpenGL column-major float32 bytes."""
    return np.ascontiguousarray(np.asarray(a, dtype=np.float32).T).tobytes()


class Renderer:
    """Draws states of one bicycle into a framebuffer of a given size."""

    TRACK_POINTS = 4000

    def __init__(self, ctx, params, size=(1280, 720), samples=None, markers=()):
        """samples: MSAA samples; None chooses 4 on a GPU and none on a
        software renderer (llvmpipe spends 11 ms a frame at 1280x720 just
        clearing and resolving 4x MSAA)."""
        import moderngl
        self.mgl = moderngl
        self.ctx = ctx
        self.params = params
        if ctx.version_code < 330:
            raise RenderError(f"OpenGL {ctx.version_code / 100:.1f} found; "
                              "bikesim needs 3.3")
        if samples is None:
            samples = 0 if is_software(ctx) else 4
        self.samples = min(samples, ctx.max_samples) if samples > 1 else 0
        self.prog = load_program(ctx, "body")
        self.ground_prog = load_program(ctx, "ground")
        self.sky_prog = load_program(ctx, "sky")
        self.flat_prog = load_program(ctx, "flat")
        self.hud_prog = load_program(ctx, "hud")
        self._make_bicycle(params)
        self.markers = [np.asarray(m, float) for m in markers]
        self._make_backdrop()
        self._hud_textures = {}
        self.course, self.world_vao, self.world_prog = None, None, None
        self.surface, self.terrain_vao, self.terrain_prog = None, None, None
        self.size = None
        self.resize(size)

    def _make_bicycle(self, params):
        """The bicycle's meshes, and the buffers the limbs and arrows are
        placed into every frame."""
        ctx = self.ctx
        self.bodies = {}
        for name, rows in meshes.bicycle_meshes(params).items():
            rows = fix_winding(rows)
            if len(rows) == 0:
                continue
            vbo = ctx.buffer(rows.astype("f4").tobytes())
            vao = ctx.vertex_array(self.prog, [(vbo, "3f 3f 3f", "in_pos",
                                                "in_normal", "in_colour")])
            self.bodies[name] = (vao, len(rows))
        # the limbs (limbs.py): a unit cylinder and sphere, placed on the CPU
        # every frame into one buffer drawn at once (a draw call per piece
        # cost llvmpipe 3 to 4 ms a frame)
        from bikesim.render.limbs import RiderRig
        self.rig = RiderRig(params)
        tube = fix_winding(meshes.tube([0, 0, 0], [1, 0, 0], 1.0, meshes.RIM, segments=12))
        ball = fix_winding(meshes.sphere([0, 0, 0], 1.0, meshes.RIM, rings=6, segments=10))
        self.unit_tube, self.unit_ball = tube[:, :6].copy(), ball[:, :6].copy()
        most = 12 * len(tube) + 10 * len(ball)     # 12 tubes, 10 balls: limb_pieces
        self.limb_vbo = ctx.buffer(reserve=most * 9 * 4)
        # arrows (arrows.py): a shaft and a cone, placed the same way; the
        # unit cone along x (meshes.cone stands along y)
        cone = meshes.cone(height=1.0, radius=1.0).astype(float)
        cone[:, [0, 1, 3, 4]] = cone[:, [1, 0, 4, 3]]
        self.unit_cone = fix_winding(cone)[:, :6].copy()
        self.arrow_vbo = ctx.buffer(reserve=self.MAX_ARROWS * (len(tube) + len(cone)) * 9 * 4)
        self.arrow_vao = ctx.vertex_array(self.prog, [(self.arrow_vbo, "3f 3f 3f", "in_pos",
                                                       "in_normal", "in_colour")])
        self.limb_vao = ctx.vertex_array(self.prog, [(self.limb_vbo, "3f 3f 3f", "in_pos",
                                                      "in_normal", "in_colour")])
        cone_rows = fix_winding(meshes.cone())
        self.cone_vao = ctx.vertex_array(self.prog, [(ctx.buffer(cone_rows.tobytes()),
                                                      "3f 3f 3f", "in_pos",
                                                      "in_normal", "in_colour")])

    def _make_backdrop(self):
        """Ground, sky, shadow, tyre tracks and the HUD's quad."""
        ctx, moderngl = self.ctx, self.mgl
        # ground: a 600 m square that follows the bicycle in 10 m steps
        half = 300.0
        quad = np.array([[-half, 0, -half], [half, 0, -half], [half, 0, half],
                         [-half, 0, -half], [half, 0, half], [-half, 0, half]], "f4")
        quad = quad[[0, 2, 1, 3, 5, 4]]          # counter-clockwise from above
        self.ground_vao = ctx.vertex_array(
            self.ground_prog, [(ctx.buffer(quad.tobytes()), "3f", "in_pos")])
        tex = ground_texture()
        self.ground_tex = ctx.texture(tex.shape[:2], 3, tex.tobytes())
        self.ground_tex.build_mipmaps()
        # trilinear mipmaps; no anisotropic filtering: llvmpipe does it in
        # software at a cost of seconds per frame
        self.ground_tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        self.ground_tex.repeat_x = self.ground_tex.repeat_y = True
        self.sky_vao = ctx.vertex_array(self.sky_prog, [(ctx.buffer(sky_grid().tobytes()),
                                                         "2f", "in_pos")])
        # shadow blob and tyre tracks (flat shader: position + rgba)
        self.shadow_vbo = ctx.buffer(reserve=6 * 7 * 4)
        self.shadow_vao = ctx.vertex_array(self.flat_prog, [(self.shadow_vbo, "3f 4f",
                                                             "in_pos", "in_rgba")])
        self.track_vbo = [ctx.buffer(reserve=self.TRACK_POINTS * 7 * 4) for _ in range(2)]
        self.track_vao = [ctx.vertex_array(self.flat_prog, [(b, "3f 4f", "in_pos", "in_rgba")])
                          for b in self.track_vbo]
        self.tracks = [[], []]          # rear, front contact points (world)
        self.hud_vbo = ctx.buffer(reserve=6 * 4 * 4)
        self.hud_vao = ctx.vertex_array(self.hud_prog, [(self.hud_vbo, "2f 2f",
                                                         "in_pos", "in_uv")])

    def set_course(self, course):
        """Draw a course (bikesim.world.course.Course), or none: its road,
        cones and scenery are one static buffer, drawn in one call."""
        self.course = course
        self.world_vao = self.terrain_vao = None
        self.surface = None if course is None else course.surface
        if course is None:
            return
        if not terrain.is_flat(self.surface):
            self._make_terrain(course)
        rows = fix_winding(meshes.course_meshes(course))
        if self.world_prog is None:
            self.world_prog = load_program(self.ctx, "world")
        self.world_vao = self.ctx.vertex_array(self.world_prog, [(
            self.ctx.buffer(rows.tobytes()), "3f 3f 3f", "in_pos", "in_normal", "in_colour")])

    def _make_terrain(self, course):
        """The ground mesh on the course's surface (instead of the flat one)."""
        if self.terrain_prog is None:
            self.terrain_prog = load_program(self.ctx, "terrain")
        self.terrain_vao = terrain.ground_vao(self.ctx, self.terrain_prog, course)

    def height_under(self, y) -> float:
        """The terrain's height (m, up) under the rear contact of state y:
        the bicycle, solved on flat ground, is drawn raised by it."""
        return terrain.height(self.surface, y[core.X], y[core.Y])

    def resize(self, size):
        size = (max(1, int(size[0])), max(1, int(size[1])))
        if size == self.size:
            return
        self.size = size
        ctx = self.ctx
        self.msaa = ctx.framebuffer(
            color_attachments=[ctx.renderbuffer(size, 4, samples=self.samples)],
            depth_attachment=ctx.depth_renderbuffer(size, samples=self.samples))
        # colour only: a window's default framebuffer refuses a blit from a
        # framebuffer with depth (GL_INVALID_OPERATION), so resolve here first
        self.resolve = ctx.framebuffer(color_attachments=[ctx.renderbuffer(size, 4)])

    # --- tracks
    def add_track_points(self, poses):
        for i, p in enumerate((poses.rear_contact, poses.front_contact)):
            pts = self.tracks[i]
            if not pts or np.linalg.norm(pts[-1] - p) > 0.03:
                pts.append(p.copy())
                if len(pts) > self.TRACK_POINTS:
                    del pts[: len(pts) - self.TRACK_POINTS]

    def clear_tracks(self):
        self.tracks = [[], []]

    # --- drawing
    MAX_ARROWS = 8

    def render(self, y, camera, target, hud=None, mask=False, only=None,
               tracks=True, arrows=None):
        """Draw state y with camera (see camera.py) into target (a moderngl
        framebuffer of self.size). mask: flat colours on black, bicycle only
        (for tests); only: names of the bodies to draw; arrows: (tail, head,
        colour) world points (arrows.py)."""
        ctx, mgl = self.ctx, self.mgl
        poses = kinematics.poses(y, self.params, self.height_under(y))
        if tracks and not mask:
            self.add_track_points(poses)
        aspect = self.size[0] / self.size[1]
        view, proj, eye = camera.matrices(poses, aspect)
        vp = proj @ view
        fbo = self.msaa
        fbo.use()
        ctx.viewport = (0, 0) + self.size
        bg = MASK_BACKGROUND if mask else HORIZON
        fbo.clear(*bg, 1.0)
        ctx.enable(mgl.DEPTH_TEST | mgl.CULL_FACE)
        ctx.disable(mgl.BLEND)
        light = np.array([-0.4, -1.0, -0.3])
        light /= np.linalg.norm(light)
        self.prog["light_dir"].value = tuple(light)
        self.prog["flat_mode"].value = 1.0 if mask else 0.0
        self.prog["eye"].value = tuple(eye)
        self.prog["fog_colour"].value = HORIZON
        for name, T in poses.items():
            if name not in self.bodies or (only is not None and name not in only):
                continue
            vao, _ = self.bodies[name]
            self.prog["model"].write(_mat(T))
            self.prog["mvp"].write(_mat(vp @ T))
            vao.render(mgl.TRIANGLES)
        if only is None or "limbs" in only:
            self._limbs(vp, y, poses)
        if arrows:
            self._arrows(vp, arrows)
        if not mask and self.world_vao is not None:
            wp = self.world_prog
            wp["mvp"].write(_mat(vp))
            wp["light_dir"].value = tuple(light)
            wp["eye"].value = tuple(eye)
            wp["fog_colour"].value = HORIZON
            self.world_vao.render(mgl.TRIANGLES)
        if not mask:
            for m in self.markers:
                T = np.eye(4)
                T[0, 3], T[2, 3] = m[0], m[1]     # ground (x, y) -> world X, Z
                T[1, 3] = terrain.height(self.surface, m[0], m[1])
                self.prog["model"].write(_mat(T))
                self.prog["mvp"].write(_mat(vp @ T))
                self.cone_vao.render(mgl.TRIANGLES)
        if not mask:
            # the ground after what stands on it: the pixels they cover fail
            # the depth test before its textured shader runs
            self._ground(vp, poses, eye, light)
            # the sky last, at the far plane: covered pixels fail the depth
            # test and skip its shader; then what blends over the ground
            ctx.depth_func = "<="
            self.sky_prog["inv_vp"].write(_mat(np.linalg.inv(vp)))
            self.sky_prog["zenith"].value = SKY_ZENITH
            self.sky_prog["horizon"].value = HORIZON
            ctx.disable(mgl.CULL_FACE)
            self.sky_vao.render(mgl.TRIANGLES)
            ctx.enable(mgl.CULL_FACE)
            ctx.depth_func = "<"
            self._shadow(vp, poses)
            if tracks:
                self._tracks(vp)
        if hud is not None and not mask:
            self._hud(hud)
        if target.glo == 0:          # the window
            ctx.copy_framebuffer(self.resolve, fbo)
            ctx.copy_framebuffer(target, self.resolve)
        else:
            ctx.copy_framebuffer(target, fbo)
        return poses

    def limb_pieces(self, y, poses):
        """The arms, legs, cranks and pedals as pieces: ("tube", colour, p0,
        p1, radius) and ("ball", colour, centre, radius), world coordinates."""
        pieces = []
        if not self.rig.present:
            return pieces
        for bb, pedal in self.rig.cranks(y, poses):
            pieces.append(("tube", meshes.RIM, bb, pedal, 0.012))
            side = poses.rear_frame[:3, :3] @ np.array([0.0, 0.05, 0.0]) * np.sign(
                np.dot(pedal - bb, poses.rear_frame[:3, 1]) + 1e-9)
            pieces.append(("tube", meshes.BAR, pedal - side, pedal + side, 0.016))
        for limb in self.rig.limbs(y, poses):
            r0, r1 = limb.radii
            pieces += [("tube", limb.colour, limb.root, limb.joint, r0),
                       ("tube", limb.colour, limb.joint, limb.end, r1),
                       ("ball", limb.colour, limb.joint, max(r0, r1) * 1.02)]
            if limb.colour == meshes.TORSO:          # a hand round the grip
                pieces.append(("ball", meshes.SKIN, limb.end, 0.042))
            else:                                    # a shoe on the pedal
                pieces += [("ball", meshes.LEGS, limb.end, 0.05),
                           ("ball", limb.colour, limb.root, r0)]
        return pieces

    def _limb_rows(self, pieces):
        """Vertex rows (position, normal, colour) of the pieces, placed all
        at once (numpy per piece cost 2 ms a frame)."""
        balls = [q for q in pieces if q[0] == "ball"]
        parts = []
        for kind, unit in (("tube", self.unit_tube), ("cone", self.unit_cone)):
            tubes = [q for q in pieces if q[0] == kind and np.linalg.norm(q[3] - q[2]) > 1e-6]
            if not tubes:
                continue
            p0 = np.array([q[2] for q in tubes])
            d = np.array([q[3] for q in tubes]) - p0
            radius = np.array([q[4] for q in tubes])
            axis = d / np.linalg.norm(d, axis=1)[:, None]
            helper = np.where(np.abs(axis[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
            e1 = np.cross(axis, helper)
            e1 /= np.linalg.norm(e1, axis=1)[:, None]
            e2 = np.cross(axis, e1)
            # local x along the tube (or cone), y and z across
            pos = (p0[:, None] + unit[None, :, 0:1] * d[:, None]
                   + radius[:, None, None] * (unit[None, :, 1:2] * e1[:, None]
                                              + unit[None, :, 2:3] * e2[:, None]))
            nrm = (unit[None, :, 3:4] * axis[:, None] + unit[None, :, 4:5] * e1[:, None]
                   + unit[None, :, 5:6] * e2[:, None])
            colour = np.broadcast_to(np.array([q[1] for q in tubes])[:, None], pos.shape)
            parts.append(np.concatenate([pos, nrm, colour], axis=2).reshape(-1, 9))
        if balls:
            centre = np.array([q[2] for q in balls])
            radius = np.array([q[3] for q in balls])
            unit = self.unit_ball
            pos = centre[:, None] + radius[:, None, None] * unit[None, :, :3]
            nrm = np.broadcast_to(unit[None, :, 3:6], pos.shape)
            colour = np.broadcast_to(np.array([q[1] for q in balls])[:, None], pos.shape)
            parts.append(np.concatenate([pos, nrm, colour], axis=2).reshape(-1, 9))
        return np.vstack(parts).astype("f4") if parts else np.zeros((0, 9), "f4")

    def _arrows(self, vp, arrows):
        pieces = []
        for tail, head, colour in arrows[:self.MAX_ARROWS]:
            d = np.asarray(head, float) - np.asarray(tail, float)
            length = float(np.linalg.norm(d))
            if length < 1e-3:
                continue
            tip = min(0.12, 0.4 * length)
            neck = head - tip * d / length
            pieces += [("tube", colour, np.asarray(tail, float), neck, 0.014),
                       ("cone", colour, neck, np.asarray(head, float), 0.04)]
        rows = self._limb_rows(pieces)
        if len(rows) == 0:
            return
        self.arrow_vbo.write(rows.tobytes())
        self.prog["model"].write(_mat(np.eye(4)))
        self.prog["mvp"].write(_mat(vp))
        self.arrow_vao.render(self.mgl.TRIANGLES, vertices=len(rows))

    def _limbs(self, vp, y, poses):
        """Arms to the grips, legs to the pedals, cranks and pedals: one draw."""
        rows = self._limb_rows(self.limb_pieces(y, poses))
        if len(rows) == 0:
            return
        self.limb_vbo.write(rows.tobytes())
        self.prog["model"].write(_mat(np.eye(4)))
        self.prog["mvp"].write(_mat(vp))
        self.limb_vao.render(self.mgl.TRIANGLES, vertices=len(rows))

    def _ground(self, vp, poses, eye, light):
        mgl = self.mgl
        if self.terrain_vao is not None:
            terrain.draw_ground(self.terrain_prog, self.terrain_vao, self.ground_tex,
                                _mat(vp), light, eye, HORIZON)
            return
        T = np.eye(4)
        T[0, 3] = 10.0 * round(poses.rear_contact[0] / 10.0)
        T[2, 3] = 10.0 * round(poses.rear_contact[2] / 10.0)
        self.ground_prog["mvp"].write(_mat(vp @ T))
        self.ground_prog["model"].write(_mat(T))
        self.ground_prog["eye"].value = tuple(eye)
        self.ground_prog["fog_colour"].value = HORIZON
        self.ground_tex.use(0)
        self.ground_prog["tex"].value = 0
        self.ground_vao.render(mgl.TRIANGLES)

    def shadow_centre(self, poses):
        """Where the shadow blob sits: under the bicycle and rider's mass
        centre (rear frame with the whole rider, front frame, wheels),
        which moves sideways as they lean."""
        b = self.params.bicycle
        parts = ((b.mB, poses.rear_frame, (b.xB, 0.0, b.zB + b.rR)),
                 (b.mH, poses.front_frame, (b.xH, 0.0, b.zH + b.rR)))
        total = b.mB + b.mH + b.mR + b.mF
        c = (b.mR * poses.rear_wheel[:3, 3] + b.mF * poses.front_wheel[:3, 3])
        for m, T, p in parts:
            c = c + m * (T @ np.array([*p, 1.0]))[:3]
        c = c / total
        return np.array([c[0], terrain.height(getattr(self, "surface", None), c[0], c[2]),
                         c[2]])

    def _shadow(self, vp, poses):
        mgl, ctx = self.mgl, self.ctx
        c = self.shadow_centre(poses)
        data = shadow.blob_rows(c, poses, self.surface)
        self.shadow_vbo.write(data.tobytes())
        self.flat_prog["mvp"].write(_mat(vp))
        self.flat_prog["blob"].value = 1.0
        ctx.enable(mgl.BLEND)
        ctx.blend_func = mgl.SRC_ALPHA, mgl.ONE_MINUS_SRC_ALPHA
        ctx.depth_mask = False
        self.shadow_vao.render(mgl.TRIANGLES)
        ctx.depth_mask = True
        ctx.disable(mgl.BLEND)

    def _tracks(self, vp):
        mgl, ctx = self.mgl, self.ctx
        self.flat_prog["mvp"].write(_mat(vp))
        self.flat_prog["blob"].value = 0.0
        ctx.enable(mgl.BLEND)
        ctx.blend_func = mgl.SRC_ALPHA, mgl.ONE_MINUS_SRC_ALPHA
        for i, pts in enumerate(self.tracks):
            if len(pts) < 2:
                continue
            p = np.array(pts, "f4") + np.array([0.0, 0.026, 0.0], "f4")
            n = len(p)
            alpha = np.linspace(0.0, 0.75, n, dtype="f4")[:, None]
            colour = (0.15, 0.12, 0.1) if i == 0 else (0.25, 0.18, 0.12)
            rows = np.hstack([p, np.tile(np.array(colour, "f4"), (n, 1)), alpha])
            self.track_vbo[i].write(np.ascontiguousarray(rows, "f4").tobytes())
            self.track_vao[i].render(mgl.LINE_STRIP, vertices=n)
        ctx.disable(mgl.BLEND)

    def _hud(self, overlays):
        """Blend RGBA overlays [(bytes, (w, h), (x, y) from the top-left)]."""
        mgl, ctx = self.mgl, self.ctx
        ctx.disable(mgl.DEPTH_TEST | mgl.CULL_FACE)
        ctx.enable(mgl.BLEND)
        ctx.blend_func = mgl.SRC_ALPHA, mgl.ONE_MINUS_SRC_ALPHA
        W, H = self.size
        for data, (w, h), (x, y) in overlays:
            tex = self._hud_textures.get((w, h))
            if tex is None:
                tex = self._hud_textures[(w, h)] = ctx.texture((w, h), 4)
                tex.filter = (mgl.NEAREST, mgl.NEAREST)
            tex.write(data)
            x0, x1 = 2 * x / W - 1, 2 * (x + w) / W - 1
            y0, y1 = 1 - 2 * (y + h) / H, 1 - 2 * y / H
            quad = np.array([[x0, y0, 0, 1], [x1, y0, 1, 1], [x1, y1, 1, 0],
                             [x0, y0, 0, 1], [x1, y1, 1, 0], [x0, y1, 0, 0]], "f4")
            self.hud_vbo.write(quad.tobytes())
            tex.use(0)
            self.hud_prog["tex"].value = 0
            self.hud_vao.render(mgl.TRIANGLES)
        ctx.disable(mgl.BLEND)
        ctx.enable(mgl.DEPTH_TEST | mgl.CULL_FACE)


def project(point, camera, poses, size):
    """Pixel (column, row from the top) of a world point, as the renderer
    would draw it; None if behind the camera."""
    view, proj, _ = camera.matrices(poses, size[0] / size[1])
    p = proj @ view @ np.append(np.asarray(point, float), 1.0)
    if p[3] <= 0:
        return None
    ndc = p[:3] / p[3]
    return ((ndc[0] + 1) / 2 * size[0], (1 - ndc[1]) / 2 * size[1])


def read_pixels(fbo, size):
    """RGB image (rows from the top) of a framebuffer."""
    data = fbo.read(components=3, alignment=1)
    return np.frombuffer(data, np.uint8).reshape(size[1], size[0], 3)[::-1]
