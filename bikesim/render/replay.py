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
from bikesim.ride.frames import run_frames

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
    """A logged ride in the window, played back at a speed, paused and
    scrubbed (no physics runs).

    Parameters
    ----------
    log : bikesim.loop.log.LoadedLog
        The ride.
    params : bikesim.physics.parameters.ModelParameters
        The bicycle it was ridden on.
    size, samples, camera, fullscreen
        The window's (width, height) px, MSAA samples, first camera, fullscreen.
    clock : callable
        The playback clock (s).
    course : bikesim.world.course.Course, optional
        The course the ride was on (``log.course``, loaded): its road,
        scenery and terrain are drawn and the HUD shows the grade. None:
        flat ground.
    """

    def __init__(self, log, params, size=(1280, 720), samples=None, camera="chase",
                 fullscreen=False, clock=time.monotonic, course=None):
        import pygame

        from bikesim.render.view import View
        from bikesim.render.window import open_window
        self.pg = pygame
        self.log, self.params = log, params
        self.times = log.times
        self.states = log.states()
        self.outputs = log.outputs()
        self.inputs = log.inputs()
        self.ctx, self.vsync = open_window(size, fullscreen)
        self.course = course
        self.view = View(self.ctx, params, pygame.display.get_window_size(), samples,
                         camera, course=course, keys=REPLAY_KEYS)
        self.clock = clock
        self.t = float(self.times[0])
        self.speed = 1.0
        self.paused = False
        self.running = True
        self.frames = 0
        self.fps = 60.0
        self._last = None

    @property
    def camera(self):
        return self.view.camera

    @property
    def hud(self):
        return self.view.hud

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
        elif ev.type == pg.KEYDOWN and self._key(ev):
            pass
        else:
            self.view.handle(pg, ev)

    def _key(self, ev) -> bool:
        pg = self.pg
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
        else:
            return False
        return True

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
        from bikesim.render.info import hud_info
        y = self.state()
        k = self.row()
        out, u = self.outputs[k], self.inputs[k]
        self.view.look(y, real_dt)
        self.hud.record(self.t, y[core.LEAN], y[core.STEER])
        info = hud_info(y, out, u, self.t, camera=self.camera.mode, time_scale=self.speed,
                        fps=self.fps, paused=self.paused,
                        pause_hint="Space to play, comma/period one row", assist="(replay)",
                        surface=None if self.course is None else self.course.surface,
                        warnings=[f"{kind} at {t:.2f} s" for t, kind in self.events_near()])
        size = self.view.size
        overlays = self.hud.overlays(y, out, info, size)
        overlays.append(self.hud.progress(self.t, float(self.times[0]), self.end,
                                          f"replay {self.log.path.name}", size))
        self.view.draw(y, self.ctx.screen, overlays)

    def frame(self, _dt):
        """One frame at the playback clock's time, drawn and shown."""
        self.draw(self.advance())
        self.pg.display.flip()

    def run(self, script=(), max_frames=None, each_frame=None):
        """Play until Esc or max_frames; script and each_frame as for App.run."""
        self.advance()
        tick = self.pg.time.Clock()
        return run_frames(self, self.pg.event, script, max_frames, each_frame=each_frame,
                          clock=self.clock,
                          pace=None if self.vsync else lambda: tick.tick(120))

    def screenshot(self):
        from bikesim.render.scene import read_pixels
        self.draw(0.0)
        self.ctx.finish()
        return read_pixels(self.ctx.screen, self.view.size)

    def close(self):
        self.pg.display.quit()
