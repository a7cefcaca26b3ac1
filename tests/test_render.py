"""The 3D scene on Mesa llvmpipe: what it must show, offscreen and in a
window, and its errors."""
import dataclasses
import json
import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from bikesim.cli import main
from bikesim.loop.log import read_log
from bikesim.physics.model import Model
from bikesim.physics.parameters import ModelParameters
from bikesim.render import kinematics
from bikesim.render.camera import Camera, side_camera
from bikesim.render.scene import (Renderer, RenderError, create_offscreen_context,
                                  load_program, project, read_pixels)

ROOT = pathlib.Path(__file__).resolve().parents[1]
SIZE = (640, 360)


@pytest.fixture(scope="module")
def gl():
    ctx = create_offscreen_context()
    target = ctx.framebuffer(color_attachments=[ctx.texture(SIZE, 3)])
    return ctx, target


@pytest.fixture(scope="module")
def bike():
    return Model()


def render_mask(gl, model, y, camera, only=None, renderer=None):
    ctx, target = gl
    r = renderer or Renderer(ctx, model.params, SIZE)
    r.render(y, camera, target, mask=True, only=only)
    img = read_pixels(target, SIZE)
    return img.max(axis=2) > 0, r


def near(mask, px, radius=2):
    c, r = int(round(px[0])), int(round(px[1]))
    return mask[max(r - radius, 0):r + radius + 1, max(c - radius, 0):c + radius + 1].any()


def test_upright_bicycle_is_drawn_where_its_parts_project(gl, bike):
    st = bike.state(speed=5.0)
    cam = side_camera(bike.params)
    mask, _ = render_mask(gl, bike, st.vector, cam)
    p = kinematics.poses(st.vector, bike.params)
    b = bike.params.bicycle
    T = lambda M, v: (M @ np.append(v, 1.0))[:3]      # noqa: E731
    must = [T(p.rear_wheel, [b.rR - 0.02, 0, 0]), T(p.rear_wheel, [-b.rR + 0.02, 0, 0]),
            T(p.rear_wheel, [0, 0, -b.rR + 0.02]),              # rear tyre top
            T(p.front_wheel, [b.rF - 0.02, 0, 0]), T(p.front_wheel, [0, 0, b.rF - 0.02]),
            T(p.rear_frame, [0.4 * b.w, 0, -0.9 * b.rR + b.rR]),  # bottom bracket
            T(p.upper_body, [bike.params.rider.x, 0, bike.params.rider.z + b.rR])]
    for point in must:
        assert near(mask, project(point, cam, p, SIZE)), point
    never = [T(p.rear_frame, [0.3, 0, -2.3]),        # well above the head
             T(p.rear_frame, [b.w + 1.0, 0, -0.3]),  # a metre ahead of the bike
             T(p.rear_frame, [-1.0, 0, -0.3]),       # a metre behind it
             T(p.rear_frame, [0.5, 0, 0.5])]         # below the ground
    for point in never:
        assert not near(mask, project(point, cam, p, SIZE), radius=3), point
    # and the bicycle is a sizeable object, not a speck or the whole frame
    assert 0.02 < mask.mean() < 0.5


def centroid_x(mask):
    return np.nonzero(mask)[1].mean()


def test_leaning_moves_the_image_the_right_way_in_the_chase_camera(gl, bike):
    xs = {}
    for lean in (-0.3, 0.0, 0.3):
        cam = Camera(bike.params, "chase")
        mask, _ = render_mask(gl, bike, bike.state(speed=5.0, lean=lean).vector, cam)
        xs[lean] = centroid_x(mask)
    assert xs[-0.3] < xs[0.0] - 5 < xs[0.3] - 10     # left lean left, right right


def test_chase_camera_follows_heading_not_lean(bike):
    views = []
    for lean in (-0.3, 0.3):
        y = bike.state(speed=5.0, lean=lean).vector
        views.append(Camera(bike.params, "chase").matrices(
            kinematics.poses(y, bike.params), 16 / 9)[0])
    np.testing.assert_allclose(views[0], views[1], atol=0.02)  # no roll with lean
    fp = [Camera(bike.params, "first_person").matrices(
        kinematics.poses(bike.state(lean=lean).vector, bike.params), 16 / 9)[0]
        for lean in (-0.3, 0.3)]
    assert np.abs(fp[0] - fp[1]).max() > 0.1           # the rider's eyes lean


def wheel_angle(mask):
    """Orientation of a blob's long axis in the image, from its second
    moments (radians, 0 = vertical on screen, positive clockwise)."""
    r, c = np.nonzero(mask)
    r, c = r - r.mean(), c - c.mean()
    cov = np.cov(np.vstack([c, r]))
    w, v = np.linalg.eigh(cov)
    major = v[:, np.argmax(w)]
    angle = math.atan2(major[0], -major[1])
    return (angle + math.pi / 2) % math.pi - math.pi / 2


def test_a_steered_front_wheel_appears_turned(gl, bike):
    lam = bike.params.bicycle.lam
    angles = {}
    for steer in (0.0, 0.5):
        y = bike.state(speed=5.0, steer=steer).vector
        mask, _ = render_mask(gl, bike, y, Camera(bike.params, "top_down"),
                              only=("front_wheel",))
        angles[steer] = wheel_angle(mask)
    assert abs(angles[0.0]) < 0.03
    # seen from above the wheel turns by about atan(tan(steer) cos(lambda)),
    # to the right (clockwise on the screen, heading up)
    expected = math.atan(math.tan(0.5) * math.cos(lam))
    assert angles[0.5] == pytest.approx(expected, abs=0.08)


def test_larger_wheels_render_larger(gl, bike):
    big = dataclasses.replace(bike.params.bicycle, rR=0.45, rF=0.45)
    heights = {}
    for name, params in (("benchmark", bike.params),
                         ("big", ModelParameters(bicycle=big, rider=bike.params.rider))):
        m = Model(params)
        mask, _ = render_mask(gl, m, m.state().vector, side_camera(params, 5.0),
                              only=("rear_wheel",))
        rows = np.nonzero(mask.any(axis=1))[0]
        heights[name] = rows.max() - rows.min()
    assert heights["big"] / heights["benchmark"] == pytest.approx(0.45 / 0.3, rel=0.08)


def _hud_info(**kw):
    from bikesim.render.info import HudInfo
    info = dict(steer_mode="torque", speed_mode="free", t=1.0, time_scale=1.0, fps=60.0,
                warnings=("rear wheel lifting off!",), camera="chase", assist="balance")
    info.update(kw)
    return HudInfo(**info)


def test_hud_panels_are_drawn_where_the_layout_says(gl, bike):
    from bikesim.render.hud import Hud
    ctx, target = gl
    r = Renderer(ctx, bike.params, SIZE)
    st = bike.state(speed=5.0)
    _, out, _, _ = bike.evaluate(st)
    cam = Camera(bike.params, "chase")
    r.render(st.vector, cam, target, tracks=False)
    plain = read_pixels(target, SIZE).astype(int)
    hud = Hud()
    for k in range(20):
        hud.record(0.1 * k, 0.05 * math.sin(k), 0.02)
    r.render(st.vector, cam, target, hud=hud.overlays(st.vector, out, _hud_info(), SIZE),
             tracks=False)
    with_hud = read_pixels(target, SIZE).astype(int)
    assert {"readout", "hint", "chart", "speedometer", "lean_gauge", "warnings"} <= set(hud.layout)
    covered = np.zeros(SIZE[::-1], bool)
    for name, (x, y, w, h) in hud.layout.items():
        region = (slice(y, y + h), slice(x, x + w))
        covered[region] = True
        assert np.abs(with_hud - plain)[region].mean() > 3, name
    readout = hud.layout["readout"]
    text = with_hud[readout[1]:readout[1] + readout[3], readout[0]:readout[0] + readout[2]]
    assert (text.min(axis=2) > 200).sum() > 100                     # white text
    wx, wy, ww, wh = hud.layout["warnings"]
    warn = with_hud[wy:wy + wh, wx:wx + ww]
    assert ((warn[..., 0] > 200) & (warn[..., 1] < 120)).sum() > 20   # red text
    assert np.array_equal(with_hud[~covered], plain[~covered])      # the rest untouched


def _rects_overlap(a, b):
    ax, ay, aw, ah = a
    bx, by, bw, bh = b
    return ax < bx + bw and bx < ax + aw and ay < by + bh and by < ay + ah


@pytest.mark.parametrize("size", [(800, 600), (960, 540), (1280, 720), (1920, 1080),
                                  (2560, 1440), (3840, 2160), (1024, 768)])
def test_the_hud_fits_every_window_from_800x600_to_4k(bike, size):
    """Every panel (help, parameter panel, banners, warnings, captions
    included) inside the window; warnings, banners, the panel and captions
    never on the chart or the gauges; text sized from the window height."""
    import pygame

    from bikesim.render.hud import Hud
    from bikesim.render.panel import ParamPanel
    pygame.font.init()
    st = bike.state(speed=5.0, lean=0.2)
    _, out, _, _ = bike.evaluate(st)
    hud = Hud()
    for k in range(50):
        hud.record(0.1 * k, 0.4 * math.sin(k / 5), 0.1)
    warnings = ["rear wheel lifting off!", "front wheel: skid risk (0.93)",
                "Logitech G29: device unplugged - paused, keyboard takes over"]
    cases = [(dict(paused=True), True), (dict(paused=True), False)] + [
        (dict(stopped="FALLEN: over the bars: the rear wheel stayed off the ground "
                      "for 20 ms"), open_panel) for open_panel in (True, False)]
    for extra, open_panel in cases:
        hud.show_help = True
        if open_panel:
            panel = ParamPanel(bike.params).overlay(hud, size, 5.0)      # as the app does
            extra = dict(extra, keep_clear=hud.layout["panel"])
        overlays = hud.overlays(st.vector, out, _hud_info(warnings=warnings, **extra), size)
        if open_panel:
            hud.layout["panel"] = extra["keep_clear"]
            overlays.append(panel)
        overlays.append(hud.caption("The bicycle steers into the fall and recovers by "
                                    "itself: self-stability", size))
        layout = dict(hud.layout)
        assert len(overlays) == len(layout)
        for name, (x, y, w, h) in layout.items():
            assert x >= 0 and y >= 0 and x + w <= size[0] and y + h <= size[1], (name, size)
        for top in ("warnings", "banner", "panel", "caption", "readout", "hint"):
            for bottom in ("chart", "speedometer", "lean_gauge"):
                if top in layout:
                    assert not _rects_overlap(layout[top], layout[bottom]), (top, bottom, size)
        assert not _rects_overlap(layout["warnings"], layout["readout"])
        for top in ("warnings", "readout", "hint"):
            assert not _rects_overlap(layout["banner"], layout[top]), (top, size)
        if open_panel:
            assert not _rects_overlap(layout["panel"], layout["hint"])
            assert not _rects_overlap(layout["panel"], layout["banner"]), size
            assert not _rects_overlap(layout["panel"], layout["warnings"]), size
    # sizes follow the window's height
    assert layout["readout"][3] >= 0.08 * size[1]


def test_the_strip_chart_range_grows_with_what_it_shows():
    from bikesim.render.hud import Hud
    hud = Hud()
    hud.record(0.0, math.radians(3), 0.0)
    assert hud.chart_range() == 5.0
    hud.record(0.1, math.radians(25), math.radians(-40))
    assert hud.chart_range() == 45.0


def test_frames_are_pngs_of_the_requested_size_and_count(tmp_path, capsys):
    trace = tmp_path / "short.csv"
    trace.write_text("time,lateral_force:hold\n0,0\n0.5,50\n0.7,0\n2.0,0\n")
    frames = tmp_path / "frames"
    gif = tmp_path / "ride.gif"
    rc = main(["run", str(trace), "--out", str(tmp_path / "log.csv"), "--frames",
               str(frames), "--fps", "10", "--size", "320x180", "--video", str(gif),
               "--no-progress"])
    assert rc == 0
    files = sorted(frames.glob("*.png"))
    assert len(files) == 20                       # 2 s at 10 frames per second
    for f in files:
        head = f.read_bytes()[:24]
        assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
        assert int.from_bytes(head[16:20], "big") == 320
        assert int.from_bytes(head[20:24], "big") == 180
    from PIL import Image
    with Image.open(gif) as im:
        assert im.n_frames == 20 and im.size == (320, 180)


def test_snapshot_writes_one_png(tmp_path):
    out = tmp_path / "snap.png"
    assert main(["snapshot", "--out", str(out), "--size", "200x120",
                 "--set", "initial.lean=0.2"]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


WINDOW_SCRIPT = r"""
import json, os, sys
sys.path.insert(0, sys.argv[1])
import numpy as np
import pygame
import person as P
from bikesim.loop import config
from bikesim.physics import core
from bikesim.physics.model import Model
from bikesim.render.app import App
clock = P.FrameClock()             # every frame 1/60 s, however busy the machine
app = App(Model(), config.load(), size=(480, 270), assist="off", clock=clock)
key = lambda t, k: pygame.event.Event(t, key=k, mod=0, unicode="", scancode=0)
script = [(20, key(pygame.KEYDOWN, pygame.K_RIGHT)), (60, key(pygame.KEYUP, pygame.K_RIGHT)),
          (80, key(pygame.KEYDOWN, pygame.K_c)), (90, key(pygame.KEYDOWN, pygame.K_h))]
torques = []
orig = app.engine.advance
def advance(n, force=False):
    ev = orig(n, force)
    torques.append(float(app.latest.out[core.OUT_STEER_TORQUE]))
    return ev
app.engine.advance = advance
app.run(script, max_frames=180, each_frame=lambda a: clock.tick())
img = app.screenshot()
if len(sys.argv) > 2:
    from bikesim.render.offscreen import save_png
    save_png(img, sys.argv[2])
print(json.dumps(dict(driver=pygame.display.get_driver(), frames=app.frames,
                      t=app.engine.t, max_torque=max(torques), camera=app.camera.mode,
                      help=app.hud.show_help, yaw=app.engine.state.yaw,
                      layout=sorted(app.hud.layout),
                      std=float(img.std()), colours=int(len(np.unique(img.reshape(-1, 3), axis=0))))))
app.close()
"""


def test_window_ride_with_scripted_keys():
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen", SDL_AUDIODRIVER="dummy",
               PYGAME_HIDE_SUPPORT_PROMPT="1", PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-c", WINDOW_SCRIPT, str(ROOT / "tests")],
                       capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res["driver"] == "offscreen"
    assert res["frames"] == 180 and res["t"] == pytest.approx(3.0, abs=0.002)  # by the frames
    assert res["max_torque"] > 1.0                        # Right steered
    assert res["camera"] == "first_person" and res["help"]
    assert res["yaw"] < -0.05                             # countersteer: turned left
    assert res["std"] > 20 and res["colours"] > 50        # the scene, not a blank
    assert {"readout", "chart", "speedometer", "help"} <= set(res["layout"])


def _key(kind, code):
    import pygame
    return pygame.event.Event(kind, key=code, mod=0, unicode="", scancode=0)


def test_the_ride_controller_rides_scripted_keys_without_a_window(bike):
    """The same keys as the window's ride, on the controller alone: nothing
    is drawn, no display is opened."""
    import pygame

    import person as P
    from bikesim.loop import config
    from bikesim.physics import core
    from bikesim.ride import RideController
    clock = P.FrameClock()
    ride = RideController(pygame, bike, config.load(), assist="off", clock=clock)
    torques = []
    script = [(20, _key(pygame.KEYDOWN, pygame.K_RIGHT)),
              (60, _key(pygame.KEYUP, pygame.K_RIGHT)),
              (100, _key(pygame.KEYDOWN, pygame.K_SPACE)),     # pause
              (110, _key(pygame.KEYDOWN, pygame.K_n)),         # one step
              (120, _key(pygame.KEYDOWN, pygame.K_SPACE)),     # go on
              (130, _key(pygame.KEYDOWN, pygame.K_RIGHTBRACKET))]   # 2x
    seen = {}

    def each(r):
        clock.tick()
        torques.append(float(r.latest.out[core.OUT_STEER_TORQUE]))
        seen[r.frames] = (r.engine.t, r.pacer.paused, r.pacer.time_scale)
    ride.run(script, max_frames=180, each_frame=each)
    assert not pygame.display.get_init()
    assert max(torques) > 1.0 and ride.engine.state.yaw < -0.05
    assert seen[105][1] and seen[108][0] == seen[102][0]             # paused: time stands
    assert seen[115][0] == pytest.approx(seen[108][0] + ride.engine.dt)   # N: one step
    assert not seen[125][1] and seen[140][2] == 2.0
    assert seen[150][0] - seen[140][0] == pytest.approx(10 / 60 * 2.0, abs=2e-3)
    ride.handle(_key(pygame.KEYDOWN, pygame.K_b))                    # B: the next assist
    assert ride.assist == "balance" and ride.engine.rider is not None
    ride.handle(_key(pygame.KEYDOWN, pygame.K_r))                    # R: the start again
    assert ride.engine.state.yaw == 0.0 and ride.kb.torque == 0.0
    ride.handle(_key(pygame.KEYDOWN, pygame.K_ESCAPE))
    assert not ride.running


def test_frames_warnings_follow_the_configured_friction_and_fall_lean(tmp_path,
                                                                    monkeypatch):
    """--set events.friction / events.fall_lean reach the HUD on frames."""
    from bikesim.render.hud import Hud
    shown = []
    overlays = Hud.overlays

    def spy(self, y, out, info, size):
        shown.append(info if isinstance(info, dict) else dataclasses.asdict(info))
        return overlays(self, y, out, info, size)
    monkeypatch.setattr(Hud, "overlays", spy)
    trace = ROOT / "config" / "traces" / "coast_push.csv"
    assert main(["run", str(trace), "--out", str(tmp_path / "a.csv"), "--duration", "2",
                 "--frames", str(tmp_path / "a"), "--fps", "5", "--size", "160x90",
                 "--hud", "--set", "initial.lean=0.05", "--no-progress"]) == 0
    default = [w for info in shown for w in info["warnings"]]
    shown.clear()
    assert main(["run", str(trace), "--out", str(tmp_path / "b.csv"), "--duration", "2",
                 "--frames", str(tmp_path / "b"), "--fps", "5", "--size", "160x90", "--hud",
                 "--set", "initial.lean=0.05", "--set", "events.friction=0.01",
                 "--set", "events.fall_lean=0.06", "--no-progress"]) == 1   # falls at 0.24 s
    tight = [w for info in shown for w in info["warnings"]]
    assert not any("skid" in w or "leaning" in w for w in default)
    assert any("skid risk" in w for w in tight) and "leaning too far!" in tight


def test_the_hud_info_is_built_from_the_step_and_the_configuration(bike):
    from bikesim.loop import config
    from bikesim.physics import core
    from bikesim.physics.model import Inputs
    from bikesim.render.info import hud_info
    st = bike.state(speed=5.0, lean=0.3)
    u = Inputs(steer_mode="angle").as_array()
    _, out, _, _ = bike.evaluate(st, Inputs())
    events = config.load(sets=["events.fall_lean=0.3"])["events"]
    info = hud_info(st.vector, out, u, 2.5, events, camera="first_person", fps=30.0,
                    warnings=["pad unplugged"])
    assert (info.steer_mode, info.speed_mode, info.camera) == ("angle", "free",
                                                                "first person")
    assert info.warnings == ("leaning too far!", "pad unplugged") and info.t == 2.5
    assert "leaning too far!" not in hud_info(st.vector, out, u, 0.0, events,
                                              fallen=True).warnings
    assert hud_info(st.vector, out, u, 0.0).warnings == ()     # no events: a replay's
    assert u[core.IN_SPEED_MODE] == 0.0


def test_the_hud_shows_the_wheels_torque_and_its_limit_while_force_feedback_is_on(bike):
    from types import SimpleNamespace

    from bikesim.physics.model import Inputs
    from bikesim.render.info import hud_info, readout_lines
    from bikesim.render.view import feedback_shown
    st = bike.state(speed=5.0, lean=0.1)
    u = Inputs(steer_mode="angle").as_array()
    _, out, _, _ = bike.evaluate(st, Inputs())
    off = hud_info(st.vector, out, u, 1.0)
    assert (off.feedback_torque, off.feedback_limit) == (None, None)
    assert not any(line.startswith("wheel") for line in readout_lines(st.vector, out, off))
    on = hud_info(st.vector, out, u, 1.0, feedback=(-1.3, 2.2))
    assert (on.feedback_torque, on.feedback_limit) == (-1.3, 2.2)     # signed: to the left
    lines = readout_lines(st.vector, out, on)
    assert "wheel  -1.30 / 2.20 N m" in lines
    assert lines.index("wheel  -1.30 / 2.20 N m") == 2     # under the steer torque
    assert lines[:2] + lines[3:] == readout_lines(st.vector, out, off)
    # the window reads the controller's force feedback, where it reports both
    assert feedback_shown(None) is None
    assert feedback_shown(SimpleNamespace(sent=0.5)) is None     # the rumble of old: no limit
    assert feedback_shown(SimpleNamespace(sent=0.5, limit=3.9)) == (0.5, 3.9)


def test_the_wheels_torque_line_is_drawn_in_the_readout(bike):
    from bikesim.physics.model import Inputs
    from bikesim.render.hud import Hud
    st = bike.state(speed=5.0)
    _, out, _, _ = bike.evaluate(st, Inputs())
    heights = {}
    for sent, limit in ((None, None), (1.3, 2.2)):
        hud = Hud()
        info = _hud_info(warnings=(), feedback_torque=sent, feedback_limit=limit)
        hud.overlays(st.vector, out, info, SIZE)
        heights[sent] = hud.layout["readout"][3]
    assert heights[1.3] > heights[None]           # one more line drawn


def test_ride_without_a_display_says_so(tmp_path):
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")}
    env.update(PYTHONPATH=str(ROOT), PYGAME_HIDE_SUPPORT_PROMPT="1")
    # 8 s: the benchmark bicycle coasts against air and rolling resistance,
    # so its weave dies out more slowly than the frictionless one's did in 3 s
    r = subprocess.run([sys.executable, "-m", "bikesim", "ride", "--fast",
                        "--seconds", "8"], capture_output=True, text=True, env=env,
                       timeout=120)
    assert "no display" in r.stderr and "bikesim ride --headless" in r.stderr
    assert "Traceback" not in r.stderr
    assert r.returncode == 0 and "recovered hands-free" in r.stdout  # rode headless


@pytest.mark.parametrize("fall", [False, True])
def test_window_ride_ends_after_its_seconds(tmp_path, fall):
    """`ride --seconds` in a window (a kiosk, a scripted demo) ends the ride:
    at that simulated time (however slow the frames: a busy machine's ride
    lags the clock), or by the clock after a fall (which otherwise waits
    for a reset for ever)."""
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen", SDL_AUDIODRIVER="dummy",
               PYTHONPATH=str(ROOT), PYGAME_HIDE_SUPPORT_PROMPT="1")
    log = tmp_path / "ride.csv"
    extra = ["--assist", "off", "--speed", "1", "--set", "initial.lean=0.5"] if fall else \
        ["--force-feedback"]         # with no device: said, and the ride goes on
    r = subprocess.run([sys.executable, "-m", "bikesim", "ride", "--seconds", "1.5",
                        "--log", str(log), *extra], capture_output=True, text=True,
                       env=env, timeout=120)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    if "no display" in r.stderr:
        pytest.skip("no OpenGL for SDL's offscreen window here")
    times = read_log(log).times
    assert fall or "--force-feedback: the keyboard has no motor" in r.stderr
    if fall:
        assert times[-1] < 1.0          # fell, then the clock ended the wait
    else:
        assert 1.5 <= times[-1] <= 1.5 + 0.25    # run.max_catch_up: one late frame


def test_missing_gl_is_a_clear_error(monkeypatch):
    import moderngl

    from bikesim.render import scene
    monkeypatch.setattr(scene, "_SHARED_CONTEXT", None)
    def fail(**kw):
        raise Exception("libEGL.so.1: cannot open shared object file")
    monkeypatch.setattr(moderngl, "create_standalone_context", fail)
    with pytest.raises(RenderError, match="libegl1 libgl1 libgl1-mesa-dri"):
        create_offscreen_context()


def test_failing_shader_compile_is_a_clear_error(gl):
    ctx, _ = gl
    with pytest.raises(RenderError, match="shader .*broken.vert/.frag failed") as e:
        load_program(ctx, "broken", vertex="#version 330\nvoid main() { oops; }",
                     fragment="#version 330\nout vec4 c; void main() { c = vec4(1); }")
    assert "oops" in str(e.value) or "error" in str(e.value).lower()


def test_video_without_an_encoder_says_which_is_needed(monkeypatch, tmp_path):
    from bikesim.render import offscreen
    monkeypatch.setattr(offscreen.shutil, "which", lambda name: None)
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)    # nor the video extra's
    with pytest.raises(offscreen.VideoError, match="needs ffmpeg"):
        offscreen.check_video_encoder(tmp_path / "ride.mp4")
    with pytest.raises(offscreen.VideoError, match="unknown video type"):
        offscreen.check_video_encoder(tmp_path / "ride.avi")


def test_course_cones_are_drawn(gl, bike):
    ctx, target = gl
    r = Renderer(ctx, bike.params, SIZE, markers=[(6.0, 1.5)])   # beside the rider
    cam = Camera(bike.params, "chase")
    y = bike.state(speed=5.0).vector
    r.render(y, cam, target, tracks=False)
    img = read_pixels(target, SIZE).astype(int)
    r_, g_, b_ = img[..., 0], img[..., 1], img[..., 2]
    orange = (r_ > 100) & (r_ > 1.6 * g_) & (b_ < 0.3 * r_)   # lit or shaded
    assert not orange[:, :200].any()          # none where no cone stands
    p = kinematics.poses(y, bike.params)
    col, row = project([6.0, 0.2, 1.5], cam, p, SIZE)       # world X, Y up, Z
    assert orange[int(row) - 4:int(row) + 5, int(col) - 4:int(col) + 5].any()


PANEL_SCRIPT = r"""
import json
import numpy as np
import pygame
from bikesim.loop import config
from bikesim.physics.model import Model
from bikesim.render.app import App
# no assist: its gains are not what this checks, and each bicycle retunes them
app = App(Model(), config.load(), size=(640, 360), assist="off")
key = lambda k: pygame.event.Event(pygame.KEYDOWN, key=k, mod=0, unicode="", scancode=0)
before = app.panel.table.copy()
script = [(3, key(pygame.K_p)), (5, key(pygame.K_DOWN)), (7, key(pygame.K_RIGHT)),
          (9, key(pygame.K_RIGHT)), (11, key(pygame.K_DOWN)),
          (13, key(pygame.K_LEFT))] + [(15 + i, key(pygame.K_LEFT)) for i in range(120)]
app.run(script, max_frames=150)
print(json.dumps(dict(c=app.model.params.bicycle.c, lam=app.model.params.bicycle.lam,
                      same=app.engine.model is app.model,
                      change=float(np.nanmax(np.abs(app.panel.table - before))),
                      message=app.panel.message, open=app.panel.open)))
"""


def test_parameter_panel_changes_the_bicycle_and_its_eigenvalues():
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen", SDL_AUDIODRIVER="dummy",
               PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-c", PANEL_SCRIPT], capture_output=True,
                       text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res["c"] == pytest.approx(0.09)            # two steps of 5 mm up
    assert res["same"] and res["change"] > 0.05       # model and eigenvalues changed
    # stepping the steer tilt down and down ends refused, not in a crash
    assert res["message"].startswith("refused: lambda") and res["open"]
    assert res["lam"] > -math.pi / 2


def test_the_render_benchmark_measures_frames_and_the_first_frame():
    from bikesim.bench.render import first_frame_benchmark, render_benchmark
    renderer, rows = render_benchmark(size=(320, 180), frames=2)
    assert "llvmpipe" in renderer or renderer
    assert [r[0] for r in rows][-1] == 0 and len(rows) == 2       # with and without MSAA
    assert all(phys > 0 and draw > 0 and math.isfinite(draw) for _, phys, draw in rows)
    first = first_frame_benchmark(repeats=1)
    assert first is not None and len(first) == 3 and all(p > 0 for p in first)


def test_run_frames_carry_the_hud_when_asked(tmp_path):
    import pygame
    imgs = {}
    for hud in ("--hud", "--no-hud"):
        frames = tmp_path / hud
        assert main(["run", str(ROOT / "config" / "traces" / "coast_push.csv"),
                     "--out", str(tmp_path / f"log{hud}.csv"), "--duration", "1",
                     "--frames", str(frames), "--fps", "4", "--size", "480x270", hud,
                     "--no-progress"]) == 0
        files = sorted(frames.glob("*.png"))
        assert len(files) == 4
        imgs[hud] = pygame.surfarray.array3d(pygame.image.load(str(files[2]))).swapaxes(0, 1)
    differ = np.abs(imgs["--hud"].astype(int) - imgs["--no-hud"]).max(axis=2) > 30
    assert differ[10:50, 10:110].mean() > 0.5          # the readout
    assert differ[-60:, -150:].mean() > 0.3            # the strip chart
    assert differ[100:160, 200:280].mean() < 0.05      # the bicycle, untouched


def test_the_lean_gauge_magnifies_small_leans():
    from bikesim.render.hud import Hud
    hud = Hud()
    for k in range(50):
        hud.record(0.1 * k, math.radians(2.0) * math.sin(k / 3), 0.0)
    assert hud.lean_scale(math.radians(3.0)) == 6.0    # a wobble of a few degrees
    assert hud.lean_scale(math.radians(12.0)) == 1.0   # a real lean
    hud.record(5.1, math.radians(25.0), 0.0)
    assert hud.lean_scale(0.0) == 1.0                  # while a big one is on the chart


def test_force_arrows_are_to_scale_and_point_the_right_way(bike):
    from bikesim.physics.model import Inputs
    from bikesim.render import arrows
    st = bike.state(speed=4.0)
    plain = Inputs()
    _, out, _, _ = bike.evaluate(st, plain)
    p = kinematics.poses(st.vector, bike.params)
    arr = arrows.arrows(st.vector, out, plain.as_array(), p, bike.params)
    assert len(arr) == 2                                   # two wheels, nothing else
    b = bike.params.bicycle
    weight = (b.mR + b.mB + b.mH + b.mF) * b.g             # the rider is in mB
    lift = sum(head[1] - tail[1] for tail, head, _ in arr) / arrows.FORCE_SCALE
    assert lift == pytest.approx(weight, rel=1e-3)
    for tail, head, _ in arr:                              # from the contact, upward
        assert abs(tail[1]) < 1e-9 and np.linalg.norm((head - tail)[[0, 2]]) < 1e-3
    pushed = Inputs(lateral_force=80.0, steer_torque=2.8)
    _, out, _, _ = bike.evaluate(st, pushed)
    arr = arrows.arrows(st.vector, out, pushed.as_array(), p, bike.params)
    push = [a for a in arr if a[2] == arrows.PUSH]
    assert len(push) == 1
    tail, head, _ = push[0]
    assert head[2] - tail[2] == pytest.approx(80.0 * arrows.PUSH_SCALE)   # to the right
    hands = [a for a in arr if a[2] == arrows.HANDS]
    (rt, rh, _), (lt, lh, _) = hands
    assert rt[2] > lt[2]                                   # right grip first
    assert rh[0] - rt[0] == pytest.approx(-2.8 / arrows.GRIP_SPAN * arrows.GRIP_SCALE,
                                          rel=0.02)        # pulled back
    assert lh[0] - lt[0] == pytest.approx(-(rh[0] - rt[0]))


def test_arrows_are_drawn_in_the_scene_and_on_run_frames(gl, bike, tmp_path):
    from bikesim.physics.model import Inputs
    from bikesim.render import arrows
    ctx, target = gl
    r = Renderer(ctx, bike.params, SIZE)
    cam = side_camera(bike.params, 3.5)
    st = bike.state(speed=4.0)
    inputs = Inputs(steer_torque=3.0)
    _, out, _, _ = bike.evaluate(st, inputs)
    p = kinematics.poses(st.vector, bike.params)
    arr = arrows.arrows(st.vector, out, inputs.as_array(), p, bike.params)
    r.render(st.vector, cam, target, tracks=False)
    without = read_pixels(target, SIZE).astype(int)
    r.render(st.vector, cam, target, tracks=False, arrows=arr)
    with_arrows = read_pixels(target, SIZE).astype(int)
    for tail, head, colour in arr:
        mid = 0.5 * (tail + head)
        c, row = (int(round(v)) for v in project(mid, cam, p, SIZE))
        patch = np.abs(with_arrows - without)[row - 3:row + 4, c - 3:c + 4].max()
        assert patch > 40, (colour, mid)
    frames = tmp_path / "f"
    assert main(["run", str(ROOT / "config" / "traces" / "countersteer.csv"), "--out",
                 str(tmp_path / "l.csv"), "--duration", "1", "--frames", str(frames),
                 "--fps", "2", "--size", "320x180", "--arrows", "--no-progress"]) == 0
    assert len(list(frames.glob("*.png"))) == 2


def test_part_labels_name_each_body_where_it_is(bike):
    import pygame

    from bikesim.render.hud import Hud
    from bikesim.render.labels import part_points
    pygame.font.init()
    st = bike.state(speed=4.0, steer=0.3)
    p = kinematics.poses(st.vector, bike.params)
    points = dict(part_points(p, bike.params))
    assert set(points) == {"rear wheel", "front wheel", "rear contact", "front contact",
                           "rear frame", "front frame (fork, bar)", "steer axis",
                           "upper body"}
    assert np.allclose(points["front contact"], p.front_contact)
    assert points["upper body"][1] > points["rear frame"][1] > points["rear wheel"][1] - 0.2
    cam = side_camera(bike.params, 3.5)
    pixels = [(n, project(q, cam, p, SIZE)) for n, q in points.items()]
    pixels.append(("off the picture", (-50.0, 10.0)))
    tags = Hud().labels(pixels, SIZE)
    assert len(tags) == len(points)                       # the one off the picture left out
    for (_, px), (_, (w, h), (x, y)) in zip(pixels, tags):
        assert x <= px[0] + 1 and abs(y + h / 2 - px[1]) <= h   # beside its point
        assert 0 <= x and x + w <= SIZE[0] and 0 <= y and y + h <= SIZE[1]


def test_the_mouse_turns_and_zooms_the_orbit_camera(bike):
    import types

    from bikesim.render.camera import MouseOrbit
    pg = types.SimpleNamespace(MOUSEBUTTONDOWN=1, MOUSEBUTTONUP=2, MOUSEMOTION=3,
                               MOUSEWHEEL=4, KEYDOWN=5)
    ev = types.SimpleNamespace
    cam, mouse = Camera(bike.params, "orbit"), MouseOrbit()
    az, el, dist = cam.azimuth, cam.elevation, cam.distance
    assert not mouse.handle(pg, ev(type=pg.MOUSEMOTION, pos=(10, 10)), cam)  # no button
    assert cam.azimuth == az
    assert mouse.handle(pg, ev(type=pg.MOUSEBUTTONDOWN, button=1, pos=(10, 10)), cam)
    mouse.handle(pg, ev(type=pg.MOUSEMOTION, pos=(60, 30)), cam)
    assert cam.azimuth == pytest.approx(az + 0.5) and cam.elevation == pytest.approx(el + 0.2)
    mouse.handle(pg, ev(type=pg.MOUSEBUTTONUP, button=1, pos=(60, 30)), cam)
    mouse.handle(pg, ev(type=pg.MOUSEMOTION, pos=(90, 30)), cam)
    assert cam.azimuth == pytest.approx(az + 0.5)           # let go: no more turning
    mouse.handle(pg, ev(type=pg.MOUSEWHEEL, y=1), cam)
    assert cam.distance == pytest.approx(0.9 * dist)
    assert not mouse.handle(pg, ev(type=pg.KEYDOWN), cam)   # not the mouse's
