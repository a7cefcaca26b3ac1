"""Benchmarks of the renderer: the scene's frame time offscreen and a
fresh process's first frame of a keyboard ride."""

from __future__ import annotations

import time

from bikesim.physics import core
from bikesim.physics.model import Model


FIRST_FRAME = r"""
import json, time
t0 = time.perf_counter()
import numba, numpy, pygame, moderngl  # noqa: F401
from bikesim.loop import config
from bikesim.physics.model import Model
from bikesim.render.app import App
t1 = time.perf_counter()
cfg = config.load()
model = Model()
t2 = time.perf_counter()
app = App(model, cfg, (1280, 720))
app.run(max_frames=1)
app.ctx.finish()
t3 = time.perf_counter()
app.close()
print(json.dumps([t1 - t0, t2 - t1, t3 - t2]))
"""


def first_frame_benchmark(repeats=3):
    """Seconds from a fresh process's start to the window's first frame
    (the default keyboard ride, warm numba cache), best of repeats, split
    into (imports, the model from the cache, window + scene + assist + the
    frame). Under SDL's offscreen driver when there is no display."""
    import json
    import os
    import subprocess
    import sys
    env = dict(os.environ, SDL_AUDIODRIVER="dummy", PYGAME_HIDE_SUPPORT_PROMPT="1")
    # a warm cache includes Python's own bytecode, as an installed bikesim has
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        env["SDL_VIDEODRIVER"] = "offscreen"
    best = None
    for _ in range(repeats):
        r = subprocess.run([sys.executable, "-c", FIRST_FRAME], env=env,
                           capture_output=True, text=True, timeout=300)
        if r.returncode != 0:
            return None
        parts = json.loads(r.stdout.strip().splitlines()[-1])
        if best is None or sum(parts) < sum(best):
            best = parts
    return best


def render_benchmark(size=(1280, 720), frames=60, course=None):
    """Per-frame cost of the default scene drawn offscreen (chase camera,
    HUD, tracks) with and without 4x MSAA, and the physics of one 60 Hz
    frame (17 steps through the engine)."""
    import statistics

    from bikesim.loop import config
    from bikesim.loop.engine import Engine, ZeroSource
    from bikesim.render.camera import Camera
    from bikesim.render.hud import Hud
    from bikesim.render.info import hud_info
    from bikesim.render.scene import Renderer, create_offscreen_context
    ctx = create_offscreen_context()
    target = ctx.framebuffer(color_attachments=[ctx.texture(size, 3)])
    start = {}
    if course is not None:           # at the course's start, as a ride begins
        x, y, heading = course.start
        start = {"initial.x": x, "initial.y": y, "initial.heading": heading,
                 "initial.speed": course.speed}
    cfg = config.load(overrides=start)
    model = Model()
    rows = []
    for samples in (4, 0):
        eng = Engine(model, cfg, ZeroSource(50.0, 0.2, 0.2))
        renderer = Renderer(ctx, model.params, size, samples)
        renderer.set_course(course)
        cam, hud = Camera(model.params), Hud()
        physics, render = [], []
        for k in range(frames + 5):
            t0 = time.perf_counter()
            eng.advance(17)
            t1 = time.perf_counter()
            y = eng.state.vector
            _, out, _, _ = model.evaluate(eng.state)
            hud.record(eng.t, y[core.LEAN], y[core.STEER])
            shown = {}
            if course is not None:            # as the app shows a course
                shown = dict(course_lines=(f"{course.name}: cones 0", f"time {eng.t:.1f} s"),
                             minimap=(course, y[core.X], y[core.Y], y[core.YAW]))
            info = hud_info(y, out, None, eng.t, None, steer_mode="torque",
                            speed_mode="free", fps=60.0, camera="chase",
                            assist="balance", **shown)
            renderer.render(y, cam, target, hud=hud.overlays(y, out, info, size))
            ctx.finish()
            t2 = time.perf_counter()
            if k >= 5:
                physics.append(t1 - t0)
                render.append(t2 - t1)
        rows.append((renderer.samples, statistics.median(physics) * 1e3,
                     statistics.median(render) * 1e3))
    return ctx.info["GL_RENDERER"], rows
