"""The interactive ride: a pygame OpenGL window, keyboard riding, the
engine paced to the clock, the scene drawn with interpolation between
physics steps.

Per frame: events -> keyboard state -> Pacer says how many fixed physics
steps are due -> engine.advance (physics) -> draw the state interpolated
between the last two steps -> HUD -> flip. Physics cost per frame is tens of
microseconds, so it never slows the frame; a slow frame makes the physics
catch up (bounded), so drawing never slows the physics.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from bikesim.devices.keyboard import KeyboardSource
from bikesim.loop.engine import Engine, Listener, Pacer
from bikesim.physics import core
from bikesim.resources import asset

TIME_SCALES = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0)


class NoDisplayError(RuntimeError):
    pass


class _Latest(Listener):
    """Keeps the last two published states (for interpolation), the last
    outputs and the events."""

    def __init__(self, y0):
        self.prev = y0.copy()
        self.cur = y0.copy()
        self.out = np.zeros(core.N_OUT)
        self.inputs = np.zeros(core.N_INPUT)
        self.fallen = False
        self.events = []

    def on_batch(self, batch):
        if len(batch.times) >= 2:
            self.prev = batch.states[-2].copy()
        else:
            self.prev = self.cur
        self.cur = batch.states[-1].copy()
        if len(batch.outputs):          # every few steps (engine.output_every)
            self.out = batch.outputs[-1].copy()
        self.inputs = batch.inputs[-1].copy()

    def on_event(self, event):
        self.events.append(event)
        if event.kind == "fall":
            self.fallen = True
        elif event.kind == "reset":
            self.fallen = False


def held_key_name(pg, key):
    """The keys whose holding matters (KeyboardSource.held names)."""
    return {pg.K_LEFT: "left", pg.K_RIGHT: "right", pg.K_UP: "up",
            pg.K_DOWN: "down", pg.K_a: "a", pg.K_d: "d"}.get(key)


def open_window(size, fullscreen=False):
    """A pygame OpenGL window (vsync where available) and its moderngl
    context; NoDisplayError with the reason when there is none."""
    import os

    import moderngl
    import pygame
    requested = os.environ.get("SDL_VIDEODRIVER")
    if (not requested and sys.platform.startswith("linux")
            and not os.environ.get("DISPLAY")
            and not os.environ.get("WAYLAND_DISPLAY")):
        raise NoDisplayError("neither DISPLAY nor WAYLAND_DISPLAY is set")
    try:
        pygame.display.init()
    except pygame.error as e:
        raise NoDisplayError(str(e)) from None
    driver = pygame.display.get_driver()
    if driver in ("offscreen", "dummy") and requested != driver:
        pygame.display.quit()
        raise NoDisplayError(f"SDL found no screen (video driver {driver!r})")
    pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MAJOR_VERSION, 3)
    pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MINOR_VERSION, 3)
    pygame.display.gl_set_attribute(pygame.GL_CONTEXT_PROFILE_MASK,
                                    pygame.GL_CONTEXT_PROFILE_CORE)
    pygame.display.set_icon(pygame.image.load(str(asset("icon.png"))))   # before set_mode
    flags = pygame.OPENGL | pygame.DOUBLEBUF | pygame.RESIZABLE
    if fullscreen:
        flags |= pygame.FULLSCREEN
    vsync = True
    try:
        pygame.display.set_mode(size, flags, vsync=1)
    except pygame.error:
        vsync = False           # refused (Xvfb, some drivers): pace ourselves
        try:
            pygame.display.set_mode(size, flags)
        except pygame.error as e:
            raise NoDisplayError(f"no OpenGL window: {e}") from None
    pygame.display.set_caption("bikesim")
    try:
        ctx = moderngl.create_context()
    except Exception as e:
        raise NoDisplayError(f"no OpenGL 3.3 context for the window: {e}") from None
    return ctx, vsync


class App:
    """The ride. ``script`` (for tests) is a list of (frame, pygame event)
    posted at those frames; ``max_frames`` ends the ride."""

    def __init__(self, model, cfg, size=(1280, 720), samples=None,
                 camera="chase", fullscreen=False, markers=(), source=None,
                 captions=None, device=None, profile=None, imu=None,
                 force_feedback=False, rider=None, assist=None, clock=time.monotonic,
                 course=None, arrows=False, slow_motion=False, labels=False):
        """source: an input source to ride from instead of the keyboard (a
        demo's trace); captions: a bikesim.teach.demos.Demo whose captions show;
        device (index or name) and profile (file): a wheel/joystick/pad in
        front of the keyboard; imu: a game controller whose motion sensors
        lean the upper body; force_feedback: rumble the steer torque;
        rider: a bikesim.rider Rider in the loop (what the keys give adds to
        what it gives); assist: off, balance or heading (B cycles them; None:
        balance riding the keyboard alone, else off; no assist with a
        rider); clock: what paces the physics (a test passes a frame clock,
        so that a minute's ride takes less); course: a
        bikesim.world.course.Course drawn, scored and shown on a minimap
        (the configuration should start the ride at its start); arrows: show
        the force arrows (F toggles them); slow_motion: the captions'
        demo's key moment at a quarter speed; labels: name the parts (L
        toggles them)."""
        import pygame

        from bikesim.render.camera import Camera, MouseOrbit
        from bikesim.render.hud import Hud
        from bikesim.render.scene import Renderer
        self.pg = pygame
        self.model, self.cfg = model, cfg
        self.ctx, self.vsync = open_window(size, fullscreen)
        self.size = pygame.display.get_window_size()
        self.renderer = Renderer(self.ctx, model.params, self.size, samples, markers)
        self.camera = Camera(model.params, camera)
        self.hud = Hud()
        init = cfg["initial"]
        self.keyboard = source is None
        self.kb = KeyboardSource(cfg["modes"]["steer"], cfg["modes"]["speed"],
                                 init["speed"]) if source is None else None
        self.device = None          # DeviceSource in use
        self.calibration = None     # an in-app Calibration while it runs
        self.ff = None
        self.device_message = ""
        self.source = source if source is not None else self.kb
        if source is None:
            pygame.joystick.init()
            self._setup_devices(device, profile, imu, force_feedback)
        self.captions = captions
        if getattr(source, "markers", None):
            self.renderer.markers = [np.asarray(m, float) for m in source.markers]
        self.engine = Engine(model, cfg, self.source, rider=rider)
        self.fixed_rider = rider is not None
        self._assists = {}              # name -> its controller (built once)
        if assist is None:
            assist = "balance" if self.keyboard and device is None and not self.fixed_rider \
                else "off"
        self.assist = "off"
        if not self.fixed_rider:
            self.set_assist(assist)
        self.latest = _Latest(self.engine.state.vector)
        self.engine.listeners.append(self.latest)
        self.show_arrows = arrows
        self.show_labels = labels
        self.slow_motion = slow_motion and captions is not None
        self._slowed = 1.0          # the slow motion's share of the time scale
        self.course, self.scorer, self.finish_text = course, None, None
        if course is not None:
            from bikesim.world.score import Scorer, best_of
            self.renderer.set_course(course)
            self.scorer = Scorer(course, model)
            self.engine.listeners.append(self.scorer)
            self.best = best_of(course.name)
        self.pacer = Pacer(self.engine.dt, clock,
                           cfg["run"]["time_scale"], cfg["run"]["max_catch_up"])
        self.clock = pygame.time.Clock()
        self.fps = 0.0
        self.frames = 0
        self.running = True
        self.timing = {"physics": 0.0, "render": 0.0, "frame": 0.0}
        self.mouse = MouseOrbit()
        from bikesim.render.panel import ParamPanel
        self.panel = ParamPanel(model.params)
        self._samples, self._markers = samples, markers

    # --- devices
    def _setup_devices(self, device, profile, imu, force_feedback):
        from bikesim import devices
        pg = self.pg
        pg.event.pump()
        self._profile_path = profile
        self._force_feedback = force_feedback
        sources = []
        if imu is not None:
            js, prof = devices.open_device(pg, imu)
            # raw gyro/accelerometer axes if the profile says so, else the
            # game controller's own motion sensors
            sensors = (devices.JoystickSensors(js, prof) if prof.imu_axes
                       else devices.ControllerSensors(js.get_id()))
            est = devices.TiltEstimator(calibration=prof.imu or None)
            if not prof.imu:       # not calibrated: take the start as upright
                samples = [sensors.read() for _ in range(50)]
                est.calibrate_rest(*zip(*samples))
            sources.append(devices.ImuSource(sensors, est))
        if device is not None:
            js, prof = devices.open_device(pg, device, profile)
            self._use_device(js, prof)
            sources.append(self.device)
        sources.append(self.kb)
        if len(sources) > 1:
            self.source = devices.CombinedSource(sources)

    def _use_device(self, js, prof):
        from bikesim import devices
        actions = {"pause": self._toggle_pause, "reset": self.reset,
                   "camera": self.camera.cycle, "steer_mode": self._toggle_steer_mode}
        self.device = devices.DeviceSource(js, prof, actions)
        self.device_message = f"{js.get_name()}: profile {prof.name}"
        if self._force_feedback:
            self.ff = devices.ForceFeedback(js)

    def _device_event(self, ev):
        """Hot-plug: pause and fall back to the keyboard when the device goes,
        go on when it returns; pick up a device connected while riding."""
        from bikesim import devices
        pg = self.pg
        if self.device is not None:
            what = self.device.handle_event(ev, pg)
            if what == "removed":
                self.pacer.paused = True
                self.engine.pause()
                self.device_message = self.device.message
            elif what == "returned":
                self.pacer.paused = False
                self.engine.resume()
                self.device_message = self.device.message
            return
        if ev.type == pg.JOYDEVICEADDED and self.kb is not None:
            js = pg.joystick.Joystick(ev.device_index)
            prof = devices.choose_profile(js.get_name(), js.get_numaxes(), guid=js.get_guid())
            if prof is not None:
                self._use_device(js, prof)
                self.source = devices.CombinedSource([self.device, self.kb])
                self.engine.source = self.source

    def _calibration_key(self, cancel):
        """Enter: capture this step of the in-app calibration; at the end
        the calibrated profile is written and used. Esc cancels."""
        from bikesim import devices
        cal = self.calibration
        if cancel:
            self.calibration = None
            self.device_message = "calibration cancelled"
        else:
            self.pg.event.pump()
            cal.capture()
            if cal.done:
                self.calibration = None
                try:
                    prof = cal.profile()
                except ValueError as e:
                    self.device_message = f"calibration failed: {e}"
                    return
                name = "".join(c if c.isalnum() else "_"
                               for c in self.device.js.get_name().lower())
                path = devices.user_profile_dir() / f"{name}.toml"
                devices.write_profile(path, prof)
                self._use_device(self.device.js, devices.load_profile(path))
                self.source = devices.CombinedSource([self.device, self.kb])
                self.engine.source = self.source
                self.device_message = f"calibrated: {path}"
        if self.calibration is None:
            self.pacer.paused = False
            self.engine.resume()

    # --- assists
    def set_assist(self, name):
        """Put an assist's controller in the loop (bikesim.rider.rider.assist),
        starting from the bicycle as it is now."""
        from bikesim.rider.rider import assist
        if self.fixed_rider:
            return
        if name not in self._assists:
            self._assists[name] = assist(self.model, self.cfg, name)
        controller = self._assists[name]
        if controller is not None:
            controller.reset()
        self.engine.rider = controller
        self.assist = name
        state = self.engine.state
        for src in self._input_sources():
            src.assist = name
            src.observe(state.rear_wheel_rate * self.model.rR, state.yaw)

    def cycle_assist(self):
        from bikesim.rider.rider import ASSISTS
        self.set_assist(ASSISTS[(ASSISTS.index(self.assist) + 1) % len(ASSISTS)])

    def _input_sources(self):
        return [s for s in (self.kb, self.device) if s is not None]

    def _toggle_pause(self):
        self.pacer.paused = not self.pacer.paused
        (self.engine.pause if self.pacer.paused else self.engine.resume)()

    def _toggle_steer_mode(self):
        if self.kb is None:
            return
        if self.kb.steer_mode == "torque":
            self.kb.catch_steer(self.engine.state)
        else:
            self.kb.steer_mode = "torque"
            self.kb.torque = 0.0

    # --- controls
    def handle(self, ev):
        pg = self.pg
        if ev.type in (pg.JOYDEVICEADDED, pg.JOYDEVICEREMOVED):
            self._device_event(ev)
        elif ev.type == pg.QUIT:
            self.running = False
        elif ev.type in (pg.WINDOWSIZECHANGED, pg.VIDEORESIZE):
            self.size = pg.display.get_window_size()
            self.renderer.resize(self.size)
        elif ev.type == pg.KEYDOWN and self.calibration is not None and ev.key in (
                pg.K_RETURN, pg.K_KP_ENTER, pg.K_ESCAPE):
            self._calibration_key(ev.key == pg.K_ESCAPE)
        elif ev.type == pg.KEYDOWN and self.panel.open and ev.key in (
                pg.K_UP, pg.K_DOWN, pg.K_LEFT, pg.K_RIGHT, pg.K_p):
            if ev.key == pg.K_p:
                self.panel.open = False
            elif ev.key in (pg.K_UP, pg.K_DOWN):
                self.panel.move(-1 if ev.key == pg.K_UP else 1)
            else:
                params = self.panel.change(-1 if ev.key == pg.K_LEFT else 1)
                if params is not None:
                    self.set_params(params)
        elif ev.type == pg.KEYDOWN:
            held = held_key_name(pg, ev.key) if self.kb else None
            if held:
                self.kb.held.add(held)
            elif ev.key == pg.K_p:
                self.panel.open = True
                self.kb.held.clear() if self.kb else None
            elif ev.key == pg.K_k and self.device is not None:
                from bikesim.devices import Calibration
                self.calibration = Calibration(self.device.js, steer=self.device.profile.steer_mode)
                self.pacer.paused = True
                self.engine.pause()
            elif ev.key == pg.K_ESCAPE:
                self.running = False
            elif ev.key == pg.K_SPACE:
                self._toggle_pause()
            elif ev.key == pg.K_n and self.pacer.paused:
                self.engine.single_step()
            elif ev.key == pg.K_r:
                self.reset()
            elif ev.key == pg.K_m and self.kb:
                self._toggle_steer_mode()
            elif ev.key == pg.K_v and self.kb:
                if self.kb.speed_mode == "free":
                    self.kb.catch_speed(self.engine.state, self.model.rR)
                else:
                    self.kb.speed_mode = "free"
            elif ev.key == pg.K_c:
                self.camera.cycle()
            elif ev.key == pg.K_f:
                self.show_arrows = not self.show_arrows
            elif ev.key == pg.K_l:
                self.show_labels = not self.show_labels
            elif ev.key == pg.K_b:
                self.cycle_assist()
            elif ev.key in (pg.K_LEFTBRACKET, pg.K_RIGHTBRACKET):
                i = min(range(len(TIME_SCALES)),
                        key=lambda k: abs(TIME_SCALES[k] - self.pacer.time_scale))
                i = max(0, i - 1) if ev.key == pg.K_LEFTBRACKET else \
                    min(len(TIME_SCALES) - 1, i + 1)
                self.pacer.set_time_scale(TIME_SCALES[i])
                self.engine.cfg["run"]["time_scale"] = TIME_SCALES[i]
            elif ev.key in (pg.K_h, pg.K_F1):
                self.hud.show_help = not self.hud.show_help
            elif ev.key == pg.K_F11:
                try:
                    pg.display.toggle_fullscreen()
                except pg.error:
                    pass
        elif ev.type == pg.KEYUP:
            held = held_key_name(pg, ev.key) if self.kb else None
            if held:
                self.kb.held.discard(held)
        elif self.mouse.handle(pg, ev, self.camera):
            pass

    def set_params(self, params):
        """A new bicycle: model, drawing and ride restart with it."""
        from bikesim.physics.model import Model
        from bikesim.render.scene import Renderer
        self.model = Model(params, integrator=self.model.integrator)
        self.engine.model = self.model
        if self.engine.rider is not None:
            self.engine.rider.retune(self.model)     # gains for the new bicycle
        for controller in self._assists.values():
            if controller is not None and controller is not self.engine.rider:
                controller.retune(self.model)
        self.renderer = Renderer(self.ctx, params, self.size, self._samples,
                                 self._markers or self.renderer.markers)
        self.renderer.set_course(self.course)
        from bikesim.render.camera import Camera
        self.camera = Camera(params, self.camera.mode)
        self.reset()

    def reset(self):
        self.engine.reset()
        if self.kb:
            self.kb.reset(self.cfg["initial"]["speed"], heading=self.cfg["initial"]["heading"])
        for src in self._input_sources():
            src.observe(self.cfg["initial"]["speed"], self.engine.state.yaw)
        self.latest.prev = self.latest.cur = self.engine.state.vector.copy()
        self.renderer.clear_tracks()
        self.finish_text = None                # the scorer restarts on the reset

    # --- the frame
    def frame(self, real_dt):
        t0 = time.perf_counter()
        if hasattr(self.source, "poll"):
            self.source.poll(real_dt)          # devices: read once per frame
        if hasattr(self.source, "observe"):    # the keys' gain follows the speed
            self.source.observe(float(self.latest.cur[core.REAR_WHEEL_RATE]) * self.model.rR)
        if self.slow_motion:                   # a demo's key moment, slowed
            from bikesim.teach.demos import time_scale_at
            scale = time_scale_at(self.captions, self.engine.t)
            if scale != self._slowed:
                self.pacer.time_scale *= scale / self._slowed
                self._slowed = scale
        self.engine.advance(self.pacer.frame())
        if self.ff is not None:      # the torque to feel: angle mode's required one
            angle_mode = self.latest.inputs[core.IN_STEER_MODE] > 0.5
            self.ff.send(float(self.latest.out[core.OUT_STEER_TORQUE]) if angle_mode else 0.0)
        t1 = time.perf_counter()
        self.draw(real_dt)
        self.pg.display.flip()
        t2 = time.perf_counter()
        self.timing = {"physics": t1 - t0, "render": t2 - t1, "frame": t2 - t0}

    def draw(self, real_dt):
        """Draw the current state (interpolated) with the HUD, no flip."""
        from bikesim.render import kinematics
        from bikesim.render.hud import warnings_for
        y = kinematics.interpolate(self.latest.prev, self.latest.cur, self.pacer.alpha)
        poses = kinematics.poses(y, self.model.params)
        self.camera.update(poses, real_dt)
        self.hud.record(self.engine.t, y[core.LEAN], y[core.STEER])
        ev = self.cfg["events"]
        u_mode = self.latest.inputs
        info = dict(steer_mode="angle" if u_mode[core.IN_STEER_MODE] > 0.5 else "torque",
                    speed_mode="imposed" if u_mode[core.IN_SPEED_MODE] > 0.5 else "free",
                    t=self.engine.t, time_scale=self.pacer.time_scale, fps=self.fps,
                    paused=self.pacer.paused, camera=self.camera.mode.replace("_", " "),
                    assist=("rider " + self.engine.rider.mode) if self.fixed_rider
                    else self.assist,
                    warnings=warnings_for(self.latest.out, ev["friction"], ev["fall_lean"],
                                          y, self.latest.fallen),
                    stopped=self.stop_text())
        if self.device is not None and self.device.paused:
            info["warnings"] = info["warnings"] + [self.device.message]
        if self.scorer is not None:
            info.update(self.course_info(y))
        panel = None
        if self.panel.open:       # laid out first: the banner keeps clear of it
            panel = self.panel.overlay(self.hud, self.size,
                                       float(self.latest.out[core.OUT_SPEED]))
            info["keep_clear"] = self.hud.layout["panel"]
        overlays = self.hud.overlays(y, self.latest.out, info, self.size)
        if panel is not None:
            self.hud.layout["panel"] = info["keep_clear"]
        if self.device_message and not (self.device and self.device.paused):
            overlays.append(self.hud.caption(self.device_message, self.size)
                            if self.frames < 180 else None)
            overlays = [o for o in overlays if o is not None]
        if self.calibration is not None:
            overlays.append(self.hud.caption(
                f"calibration {self.calibration.step + 1}/{len(self.calibration.steps)}: "
                f"{self.calibration.prompt} (Esc cancels)", self.size))
        if panel is not None:
            overlays.append(panel)
        if self.captions is not None:
            from bikesim.teach.demos import caption_at
            text = caption_at(self.captions, self.engine.t)
            if text:
                overlays.append(self.hud.caption(text, self.size))
        if self.show_labels:
            overlays += self.part_labels(poses)
        arrows = None
        if self.show_arrows:
            from bikesim.render.arrows import arrows as force_arrows
            arrows = force_arrows(y, self.latest.out, self.latest.inputs, poses,
                                  self.model.params)
        self.renderer.render(y, self.camera, self.ctx.screen, hud=overlays, arrows=arrows)

    def part_labels(self, poses):
        from bikesim.render.labels import label_overlays
        return label_overlays(self.hud, poses, self.model.params, self.camera, self.size)

    def course_info(self, y):
        """The course's HUD lines, minimap and, once it is over, the result
        banner (the result kept in the user's best results, once)."""
        from bikesim.world.score import keep_best
        sc, c = self.scorer, self.course
        r = sc.result()
        best = self.best
        lines = [f"{c.name}: " + (f"gate {r['gates_passed'] + len(r['gates_missed'])}/"
                                  f"{r['gates_total']}, missed {len(r['gates_missed'])}, "
                                  if c.gates else "")
                 + f"cones {r['cones_hit']}",
                 f"time {r['elapsed_s']:.1f} s" + ("" if best is None else
                                                    f"   best {best:.2f} {r['result_unit']}")]
        info = dict(course_lines=lines, minimap=(c, y[core.X], y[core.Y], y[core.YAW]))
        if sc.ended and self.finish_text is None and not sc.falls:
            previous, new, message = keep_best(r)
            if new:
                self.best = r["result"]
            head = sc.summary().split(",")[0].upper()
            tail = ("a new best!" if new and previous is not None else
                    "your first result here" if new else
                    f"best {previous:.2f} {r['result_unit']}" if previous is not None else "")
            self.finish_text = (head, "; ".join(filter(None, [
                tail, message, f"result {r['result']:.2f} {r['result_unit']}"
                if r["result"] is not None else "", "R to ride again"])))
        if self.finish_text is not None:
            info["finished"] = self.finish_text
        return info

    def stop_text(self):
        """What ended the ride, for the banner (None while it goes on)."""
        if not (self.latest.fallen or self.engine.stopped):
            return None
        last = next((e for e in reversed(self.latest.events)
                     if e.kind in ("fall", "solve_failed")), None)
        if last is None:
            return "STOPPED"
        what = "FALLEN" if last.kind == "fall" else "THE SOLVE FAILED"
        return f"{what}: {last.message}"

    def run(self, script=(), max_frames=None, seconds=None, sim_seconds=None,
            each_frame=None):
        """The ride until Esc or a limit. script: (frame, pygame event) to post;
        each_frame(app), called before each frame's events are read, may post
        more (a scripted rider that looks at the state)."""
        pg = self.pg
        script = sorted(script, key=lambda s: s[0])
        last = time.perf_counter()
        start = last
        self.pacer.frame()
        while self.running:
            while script and script[0][0] <= self.frames:
                pg.event.post(script.pop(0)[1])
            if each_frame is not None:
                each_frame(self)
            for ev in pg.event.get():
                self.handle(ev)
            now = time.perf_counter()
            dt, last = now - last, now
            if dt > 0:
                self.fps = 0.9 * self.fps + 0.1 / dt if self.fps else 1.0 / dt
            self.frame(dt)
            self.frames += 1
            if not self.vsync:
                self.clock.tick(120)
            if max_frames is not None and self.frames >= max_frames:
                break
            if seconds is not None and now - start >= seconds:
                break
            if sim_seconds is not None and self.engine.t >= sim_seconds - 1e-9:
                break
        return self

    def screenshot(self):
        """The window's picture: the current state drawn again and read
        from the back buffer before any flip."""
        from bikesim.render.scene import read_pixels
        self.draw(0.0)
        self.ctx.finish()
        return read_pixels(self.ctx.screen, self.size)

    def close(self):
        self.pg.display.quit()
