"""Playing a logged ride back in the window: ``bikesim replay LOG``.

No physics runs: the log's states are drawn, interpolated between its rows,
at the playback time, which moves at the chosen speed (slow motion to
fast), stands still while paused and jumps when scrubbed. Keys: Space
pause, Left/Right 1 s back/on (Shift: 10 s), comma/period one row while
paused, Home/End, [ and ] speed 0.1x-10x, C camera, H help, Esc quit; the
mouse orbits the orbit camera.
"""

from __future__ import annotations

import time

import numpy as np

from bikesim.physics import core

SPEEDS = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0)
REPLAY_KEYS = (
    ("Space", "pause / play"),
    ("Left / Right", "1 s back / on (Shift: 10 s)"),
    (", / .", "one row back / on while paused"),
    ("Home / End", "start / end"),
    ("[ / ]", "slower / faster (0.1x to 10x)"),
    ("C", "camera: chase, first person, orbit, top-down"),
    ("mouse drag, wheel", "orbit camera: turn, zoom"),
    ("H / F1", "this help"),
    ("Esc", "quit"),
)


class LogPlayer:
    def __init__(self, log, params, size=(1280, 720), samples=None, camera="chase",
                 fullscreen=False, clock=time.monotonic):
        """log: a bikesim.loop.log.LoadedLog; params: the bicycle it was
        ridden on (ModelParameters); clock: the playback clock."""
        import pygame

        from bikesim.render.app import open_window
        from bikesim.render.camera import Camera, MouseOrbit
        from bikesim.render.hud import Hud
        from bikesim.render.scene import Renderer
        self.pg = pygame
        self.log, self.params = log, params
        self.times = log.times
        self.states = log.states()
        self.outputs = log.outputs()
        self.inputs = log.inputs()
        self.ctx, self.vsync = open_window(size, fullscreen)
        self.size = pygame.display.get_window_size()
        self.renderer = Renderer(self.ctx, params, self.size, samples)
        self.camera = Camera(params, camera)
        self.hud = Hud(keys=REPLAY_KEYS)
        self.clock = clock
        self.t = float(self.times[0])
        self.speed = 1.0
        self.paused = False
        self.running = True
        self.frames = 0
        self.fps = 60.0
        self._last = None
        self.mouse = MouseOrbit()

    @property
    def end(self) -> float:
        return float(self.times[-1])

    # --- playback time
    def seek(self, t):
        """Jump to time t (clamped to the log); the chart starts again."""
        self.t = float(min(max(t, self.times[0]), self.end))
        self.hud.history.clear()

    def step_row(self, direction):
        k = self.row()
        k = min(max(k + direction, 0), len(self.times) - 1)
        self.seek(self.times[k])

    def row(self) -> int:
        """The last row at or before the playback time."""
        return int(max(0, np.searchsorted(self.times, self.t + 1e-12, side="right") - 1))

    def state(self) -> np.ndarray:
        """The state at the playback time, interpolated between rows."""
        from bikesim.render import kinematics
        k = self.row()
        if k + 1 >= len(self.times):
            return self.states[k]
        span = self.times[k + 1] - self.times[k]
        alpha = 0.0 if span <= 0 else (self.t - self.times[k]) / span
        return kinematics.interpolate(self.states[k], self.states[k + 1], alpha)

    # --- keys
    def handle(self, ev):
        pg = self.pg
        if ev.type == pg.QUIT:
            self.running = False
        elif ev.type in (pg.WINDOWSIZECHANGED, pg.VIDEORESIZE):
            self.size = pg.display.get_window_size()
            self.renderer.resize(self.size)
        elif ev.type == pg.KEYDOWN:
            shift = bool(getattr(ev, "mod", 0) & pg.KMOD_SHIFT)
            if ev.key == pg.K_ESCAPE:
                self.running = False
            elif ev.key == pg.K_SPACE:
                self.paused = not self.paused
                if not self.paused and self.t >= self.end:
                    self.seek(self.times[0])          # play again from the start
            elif ev.key in (pg.K_LEFT, pg.K_RIGHT):
                jump = (10.0 if shift else 1.0) * (1 if ev.key == pg.K_RIGHT else -1)
                self.seek(self.t + jump)
            elif ev.key in (pg.K_COMMA, pg.K_PERIOD) and self.paused:
                self.step_row(1 if ev.key == pg.K_PERIOD else -1)
            elif ev.key == pg.K_HOME:
                self.seek(self.times[0])
            elif ev.key == pg.K_END:
                self.seek(self.end)
            elif ev.key in (pg.K_LEFTBRACKET, pg.K_RIGHTBRACKET):
                i = min(range(len(SPEEDS)), key=lambda k: abs(SPEEDS[k] - self.speed))
                i = max(0, i - 1) if ev.key == pg.K_LEFTBRACKET else min(len(SPEEDS) - 1, i + 1)
                self.speed = SPEEDS[i]
            elif ev.key == pg.K_c:
                self.camera.cycle()
            elif ev.key in (pg.K_h, pg.K_F1):
                self.hud.show_help = not self.hud.show_help
        elif self.mouse.handle(pg, ev, self.camera):
            pass

    # --- the frame
    def advance(self):
        now = self.clock()
        real_dt = 0.0 if self._last is None else now - self._last
        self._last = now
        if real_dt > 0:                             # frames per second, smoothed
            self.fps += 0.1 * (1.0 / real_dt - self.fps)
        if not self.paused:
            self.t = min(self.t + real_dt * self.speed, self.end)
            if self.t >= self.end:
                self.paused = True                  # the end: hold the last picture
        return real_dt

    def events_near(self, window=1.5):
        """The log's events within the last window seconds of play."""
        return [(t, kind) for t, kind in self.log.events if self.t - window <= t <= self.t]

    def draw(self, real_dt=0.0):
        from bikesim.render import kinematics
        y = self.state()
        k = self.row()
        out, u = self.outputs[k], self.inputs[k]
        self.camera.update(kinematics.poses(y, self.params), real_dt)
        self.hud.record(self.t, y[core.LEAN], y[core.STEER])
        info = dict(steer_mode="angle" if u[core.IN_STEER_MODE] > 0.5 else "torque",
                    speed_mode="imposed" if u[core.IN_SPEED_MODE] > 0.5 else "free",
                    t=self.t, time_scale=self.speed, fps=self.fps, paused=self.paused,
                    pause_hint="Space to play, comma/period one row",
                    camera=self.camera.mode.replace("_", " "), assist="(replay)",
                    warnings=[f"{kind} at {t:.2f} s" for t, kind in self.events_near()])
        overlays = self.hud.overlays(y, out, info, self.size)
        overlays.append(self.hud.progress(self.t, float(self.times[0]), self.end,
                                          f"replay {self.log.path.name}", self.size))
        self.renderer.render(y, self.camera, self.ctx.screen, hud=overlays)

    def run(self, script=(), max_frames=None, each_frame=None):
        pg = self.pg
        script = sorted(script, key=lambda s: s[0])
        self.advance()
        while self.running:
            while script and script[0][0] <= self.frames:
                pg.event.post(script.pop(0)[1])
            if each_frame is not None:
                each_frame(self)
            for ev in pg.event.get():
                self.handle(ev)
            real_dt = self.advance()
            self.draw(real_dt)
            pg.display.flip()
            self.frames += 1
            if not self.vsync:
                pg.time.Clock().tick(120)
            if max_frames is not None and self.frames >= max_frames:
                break
        return self

    def screenshot(self):
        from bikesim.render.scene import read_pixels
        self.draw(0.0)
        self.ctx.finish()
        return read_pixels(self.ctx.screen, self.size)

    def close(self):
        self.pg.display.quit()
