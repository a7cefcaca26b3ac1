"""The parameter panel of the app (key P): pick a bicycle parameter,
change it, and see the eigenvalues against speed change at once.

While the panel is open the arrow keys belong to it: Up/Down pick a
parameter, Left/Right change it (by a step per parameter). A change that
does not describe a physical bicycle is refused with the reason; an
accepted one rebuilds the model and the drawing and restarts the ride."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from bikesim.physics.closed_form import canonical_matrices
from bikesim.physics.linear import LinearBicycle
from bikesim.physics.parameters import ParameterError

# (field, label, unit, step): additive steps, so every value can be reached back
PARAMETERS = (
    ("w", "wheelbase w", "m", 0.02),
    ("c", "trail c", "m", 0.005),
    ("lam", "steer axis tilt", "deg", math.radians(1.0)),
    ("rR", "rear wheel radius", "m", 0.01),
    ("rF", "front wheel radius", "m", 0.01),
    ("IFyy", "front wheel spin inertia", "kg m^2", 0.02),
    ("xB", "rear frame mass centre x", "m", 0.02),
    ("zB", "rear frame mass centre z", "m", 0.02),
    ("mH", "front frame mass", "kg", 0.5),
    ("xH", "front frame mass centre x", "m", 0.02),
    ("zH", "front frame mass centre z", "m", 0.02),
)
SPEEDS = np.linspace(0.0, 10.0, 51)


def eigen_real_parts(bicycle) -> np.ndarray:
    """The modes against speed, labelled (LinearBicycle.sweep's rows at
    SPEEDS: v, weave real part, weave frequency, capsize, castor, the weave's
    two real roots below its bifurcation, ...), from the closed-form
    matrices (instant, and equal to the model's linearisation: tests check
    that for every shipped bicycle)."""
    lin = LinearBicycle(*canonical_matrices(bicycle), g=bicycle.g)
    return np.asarray(lin.sweep(SPEEDS), dtype=float)


# (column of the sweep, label, colour, dashed)
CURVES = ((1, "weave", (90, 200, 255), False), (5, "weave (real roots)", (90, 200, 255), True),
          (6, None, (90, 200, 255), True), (3, "capsize", (255, 170, 60), False),
          (4, "castor", (230, 90, 230), False))


class ParamPanel:
    def __init__(self, params):
        self.params = params
        self.open = False
        self.selected = 0
        self.message = ""
        self.table = eigen_real_parts(params.bicycle)

    def value_text(self, i):
        name, label, unit, _ = PARAMETERS[i]
        v = getattr(self.params.bicycle, name)
        if unit == "deg":
            v = math.degrees(v)
        return f"{label:26s} {v:9.4f} {unit}"

    def move(self, d):
        self.selected = (self.selected + d) % len(PARAMETERS)

    def change(self, sign):
        """Step the selected parameter; the new ModelParameters, or None if
        refused (message says why)."""
        name, label, unit, step = PARAMETERS[self.selected]
        new = getattr(self.params.bicycle, name) + sign * step
        try:
            params = dataclasses.replace(
                self.params, bicycle=self.params.bicycle.replace(**{name: new}))
        except ParameterError as e:
            self.message = f"refused: {e}"
            return None
        self.params = params
        self.table = eigen_real_parts(params.bicycle)
        self.message = f"{label} changed: the ride restarts"
        return params

    def overlay(self, hud, window_size, speed):
        """The panel as an RGBA overlay (bytes, size, position): on the
        right, between the help hint and the strip chart, its text shrunk
        until it fits there."""
        W, H = window_size
        sc = hud.scale(window_size)
        m = int(10 * sc)
        top = int(50 * sc)
        chart_h = int(min(140 * sc, H * 0.25))
        room_h = H - top - chart_h - 2 * m
        room_w = W * 0.55
        f = sc
        while True:
            w, h = int(470 * f), int(560 * f)
            if (w <= room_w and h <= room_h) or f < 0.3:
                break
            f *= 0.92
        s = hud._panel(w, h, 215)
        title, small = hud.font(21 * f), hud.font(18 * f)
        s.blit(title.render("parameters (Up/Down pick, Left/Right change, P close)",
                            True, (245, 245, 245)), (int(12 * f), int(8 * f)))
        line = small.get_linesize()
        y0 = int(36 * f)
        for i, (name, label, unit, _) in enumerate(PARAMETERS):
            colour = (255, 200, 60) if i == self.selected else (230, 230, 230)
            v = getattr(self.params.bicycle, name)
            value = small.render(f"{math.degrees(v) if unit == 'deg' else v:.4f} {unit}",
                                 True, colour)
            s.blit(small.render(label, True, colour), (int(16 * f), y0 + line * i))
            s.blit(value, (int(w * 0.62), y0 + line * i))
        yy = y0 + line * len(PARAMETERS) + int(4 * f)
        if self.message:
            text = self.message
            while small.size(text)[0] > w - 32 * f and len(text) > 10:
                text = text[:-4] + "..."
            s.blit(small.render(text, True, (255, 110, 90)), (int(16 * f), yy))
        top_chart = yy + line + int(6 * f)
        hud.pygame.draw.line(s, (80, 80, 90), (0, top_chart - 4), (w, top_chart - 4))
        self._chart(hud, s, f, top_chart, speed)
        pos = (W - w - m, top)
        hud.layout["panel"] = (pos[0], pos[1], w, h)
        return (hud.pygame.image.tobytes(s, "RGBA"), (w, h), pos)

    def _chart(self, hud, surface, f, top, speed):
        """Real parts of the modes against speed, with axes, ticks, a
        legend and the self-stable band."""
        pg = hud.pygame
        w, h = surface.get_size()
        font = hud.font(15 * f)
        fh = font.get_linesize()
        left = int(16 * f) + font.size("-10")[0] + int(6 * f)
        rect = pg.Rect(left, top + fh + int(4 * f), w - left - int(16 * f),
                       h - top - 3 * fh - int(14 * f))
        lo, hi = -10.0, 10.0

        def px(v, re):
            x = rect.left + (v - SPEEDS[0]) / (SPEEDS[-1] - SPEEDS[0]) * rect.width
            yy = rect.bottom - (min(max(re, lo), hi) - lo) / (hi - lo) * rect.height
            return x, yy
        real = self.table[:, [1, 3, 4, 5, 6]]
        stable = np.nanmax(real, axis=1) < 0
        for k in range(len(SPEEDS) - 1):
            if stable[k] and stable[k + 1]:
                x0, _ = px(SPEEDS[k], 0)
                x1, _ = px(SPEEDS[k + 1], 0)
                pg.draw.rect(surface, (60, 130, 60, 110),
                             pg.Rect(x0, rect.top, x1 - x0 + 1, rect.height))
        pg.draw.rect(surface, (255, 255, 255, 90), rect, 1)
        for v in range(0, 11, 2):                       # speed ticks
            x, _ = px(v, lo)
            pg.draw.line(surface, (200, 200, 200), (x, rect.bottom), (x, rect.bottom + 4 * f))
            label = font.render(str(v), True, (200, 200, 200))
            surface.blit(label, (x - label.get_width() / 2, rect.bottom + 5 * f))
        for re in (-10, -5, 0, 5, 10):                  # real-part ticks
            _, yy = px(0, re)
            pg.draw.line(surface, (200, 200, 200), (rect.left - 4 * f, yy), (rect.left, yy))
            if re == 0:
                pg.draw.line(surface, (255, 255, 255, 140), (rect.left, yy), (rect.right, yy))
            label = font.render(str(re), True, (200, 200, 200))
            surface.blit(label, (rect.left - label.get_width() - 6 * f, yy - label.get_height() / 2))
        axis = font.render("speed (m/s)", True, (200, 200, 200))
        surface.blit(axis, (rect.centerx - axis.get_width() / 2, rect.bottom + 5 * f + fh))
        surface.blit(font.render("real part of the eigenvalues (1/s); green: self-stable",
                                 True, (230, 230, 230)), (rect.left, top))
        for col, label, colour, dashed in CURVES:
            values = self.table[:, col]
            for k in range(len(SPEEDS) - 1):
                if not (np.isfinite(values[k]) and np.isfinite(values[k + 1])):
                    continue
                if dashed and k % 2:
                    continue
                pg.draw.line(surface, colour, px(SPEEDS[k], values[k]),
                             px(SPEEDS[k + 1], values[k + 1]), max(1, int(2 * f)))
        # the legend, in the plot's top right
        labels = [(label, colour) for _, label, colour, _ in CURVES if label]
        lx = rect.right - max(font.size(t)[0] for t, _ in labels) - int(26 * f)
        for i, (label, colour) in enumerate(labels):
            yy = rect.top + int(4 * f) + i * fh
            pg.draw.line(surface, colour, (lx, yy + fh / 2), (lx + 14 * f, yy + fh / 2),
                         max(1, int(2 * f)))
            surface.blit(font.render(label, True, colour), (lx + 18 * f, yy))
        x, _ = px(min(max(speed, 0), 10) if np.isfinite(speed) else 0, 0)
        pg.draw.line(surface, (255, 255, 255), (x, rect.top), (x, rect.bottom), 1)
