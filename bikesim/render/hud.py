"""The HUD: text from pygame's font module drawn into small RGBA panels
that the renderer blends over the scene.

Panel: speed (km/h and m/s), lean and steer angles, steer torque (applied,
or required in steer-angle mode), input modes, simulated time and time
scale, fps; warnings (skid risk, wheel lift-off, fall) in red; a scrolling
strip chart of lean and steer over the last seconds. Help overlay (H/F1)
with the keys.
"""

from __future__ import annotations

import collections
import math

from bikesim.physics import core

KEYS = (
    ("Left / Right", "steer torque (angle mode: angle; heading assist: turn)"),
    ("B", "assist: off, balance (keeps you up), heading (turns for you)"),
    ("Up / Down", "faster / slower (pedal, brake, or target speed)"),
    ("A / D", "lean the upper body left / right"),
    ("Space", "pause / resume"),
    ("N", "one physics step while paused"),
    ("R", "reset to the start"),
    ("M", "switch steer mode: torque / angle"),
    ("V", "switch speed mode: free / imposed"),
    ("C", "camera: chase, first person, orbit, top-down"),
    ("P", "parameter panel: change the bicycle, see its eigenvalues"),
    ("K", "calibrate the device (wheel, pedals), Enter for each step"),
    ("[ / ]", "slower / faster time (0.1x to 10x)"),
    ("mouse drag, wheel", "orbit camera: turn, zoom"),
    ("F11", "fullscreen"),
    ("H / F1", "this help"),
    ("Esc", "quit"),
)

WHITE = (245, 245, 245)
WARN = (255, 70, 50)
LEAN_COLOUR = (90, 200, 255)
STEER_COLOUR = (255, 200, 60)


class Hud:
    """Builds the overlays for one frame: list of (rgba bytes, (w, h),
    (x, y) from the top-left of the window)."""

    PANEL = (420, 330)

    def __init__(self, chart_seconds=10.0):
        import pygame
        self.pygame = pygame
        pygame.font.init()
        self.font = pygame.font.Font(None, 24)
        self.small = pygame.font.Font(None, 20)
        self.chart_seconds = chart_seconds
        self.history = collections.deque()
        self.show_help = False

    def record(self, t, lean, steer):
        self.history.append((t, lean, steer))
        while self.history and self.history[0][0] < t - self.chart_seconds:
            self.history.popleft()

    def overlays(self, y, out, info, window_size):
        """y: state, out: its outputs; info: dict with steer_mode,
        speed_mode, t, time_scale, fps, paused, warnings (list of str),
        camera."""
        pg = self.pygame
        panel = pg.Surface(self.PANEL, pg.SRCALPHA)
        panel.fill((10, 14, 20, 150))
        speed = out[core.OUT_SPEED]
        torque = out[core.OUT_STEER_TORQUE]
        lines = [
            f"speed  {speed * 3.6:6.1f} km/h  {speed:5.2f} m/s",
            f"lean   {math.degrees(y[core.LEAN]):6.1f} deg   "
            f"steer {math.degrees(y[core.STEER]):6.1f} deg",
            f"steer torque {torque:6.2f} N m "
            f"({'required' if info['steer_mode'] == 'angle' else 'applied'})",
            f"modes  steer {info['steer_mode']}, speed {info['speed_mode']}, "
            f"assist {info.get('assist', 'off')}",
            f"t {info['t']:7.2f} s   time x{info['time_scale']:.1f}"
            f"{'   PAUSED' if info.get('paused') else ''}",
            f"{info.get('fps', 0):4.0f} fps   camera {info.get('camera', '')}",
        ]
        yy = 8
        for text in lines:
            panel.blit(self.font.render(text, True, WHITE), (10, yy))
            yy += 24
        for w in info.get("warnings", ()):
            panel.blit(self.font.render(w, True, WARN), (10, yy))
            yy += 24
        self._chart(panel, pg.Rect(10, 210, self.PANEL[0] - 20, 110))
        result = [(pg.image.tobytes(panel, "RGBA"), self.PANEL, (10, 10))]
        if self.show_help:
            result.append(self._help(window_size))
        else:
            hint = self.small.render("H: help", True, WHITE)
            s = pg.Surface((hint.get_width() + 12, 22), pg.SRCALPHA)
            s.fill((10, 14, 20, 120))
            s.blit(hint, (6, 3))
            result.append((pg.image.tobytes(s, "RGBA"), s.get_size(),
                           (window_size[0] - s.get_width() - 10, 10)))
        return result

    def caption(self, text, window_size):
        """A demo's caption: large text on a band near the bottom."""
        pg = self.pygame
        for points in (34, 28, 23, 19, 16):         # the largest that fits
            img = pg.font.Font(None, points).render(text, True, WHITE)
            if img.get_width() + 40 <= window_size[0]:
                break
        w, h = img.get_width() + 36, img.get_height() + 18
        s = pg.Surface((w, h), pg.SRCALPHA)
        s.fill((10, 14, 20, 170))
        s.blit(img, (18, 9))
        pos = (max(0, (window_size[0] - w) // 2), max(0, window_size[1] - h - 24))
        return (pg.image.tobytes(s, "RGBA"), (w, h), pos)

    def _chart(self, surface, rect):
        pg = self.pygame
        pg.draw.rect(surface, (255, 255, 255, 40), rect, 1)
        mid = rect.centery
        pg.draw.line(surface, (255, 255, 255, 60), (rect.left, mid), (rect.right, mid))
        surface.blit(self.small.render("lean", True, LEAN_COLOUR), (rect.left + 4, rect.top + 2))
        surface.blit(self.small.render("steer", True, STEER_COLOUR), (rect.left + 50, rect.top + 2))
        surface.blit(self.small.render("+-30 deg, last 10 s", True, WHITE),
                     (rect.right - 140, rect.top + 2))
        if len(self.history) < 2:
            return
        t_end = self.history[-1][0]
        scale = (rect.height / 2) / math.radians(30.0)
        for idx, colour in ((1, LEAN_COLOUR), (2, STEER_COLOUR)):
            pts = []
            for h in self.history:
                x = rect.right - (t_end - h[0]) / self.chart_seconds * rect.width
                v = max(-rect.height / 2, min(rect.height / 2, h[idx] * scale))
                pts.append((x, mid - v))
            pg.draw.lines(surface, colour, False, pts, 2)

    def _help(self, window_size):
        pg = self.pygame
        w, h = 560, 40 + 26 * len(KEYS)
        s = pg.Surface((w, h), pg.SRCALPHA)
        s.fill((10, 14, 20, 200))
        s.blit(self.font.render("keys", True, WHITE), (14, 10))
        for i, (key, what) in enumerate(KEYS):
            s.blit(self.font.render(key, True, STEER_COLOUR), (14, 38 + 26 * i))
            s.blit(self.font.render(what, True, WHITE), (180, 38 + 26 * i))
        pos = (max(0, (window_size[0] - w) // 2), max(0, (window_size[1] - h) // 2))
        return (pg.image.tobytes(s, "RGBA"), (w, h), pos)


def warnings_for(out, friction, fall_lean, y, fallen=False):
    """Warning texts for one step's outputs."""
    warn = []
    for wheel, n_idx, l_idx in (("rear", core.OUT_REAR_NORMAL, core.OUT_REAR_LATERAL),
                                ("front", core.OUT_FRONT_NORMAL, core.OUT_FRONT_LATERAL)):
        normal, lateral = out[n_idx], out[l_idx]
        if normal < 0:
            warn.append(f"{wheel} wheel lifting off!")
        elif abs(lateral) > 0.8 * friction * normal:
            warn.append(f"{wheel} wheel: skid risk ({abs(lateral) / normal:.2f})")
    if fallen or abs(y[core.LEAN]) > fall_lean:
        warn.append("FALLEN - press R to reset")
    return warn
