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
    """Real parts of the four eigenvalues (sorted) at SPEEDS, from the
    closed-form matrices (instant, and equal to the model's linearisation:
    tests check that for every shipped bicycle)."""
    lin = LinearBicycle(*canonical_matrices(bicycle), g=bicycle.g)
    return np.array([np.sort(np.linalg.eigvals(lin.A(v)).real) for v in SPEEDS])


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
        """The panel as an RGBA overlay (bytes, size, position)."""
        pg = hud.pygame
        w, h = 470, 560
        s = pg.Surface((w, h), pg.SRCALPHA)
        s.fill((10, 14, 20, 215))
        s.blit(hud.font.render("parameters (Up/Down pick, Left/Right change, P close)",
                               True, (245, 245, 245)), (12, 8))
        for i in range(len(PARAMETERS)):
            colour = (255, 200, 60) if i == self.selected else (230, 230, 230)
            s.blit(hud.small.render(self.value_text(i), True, colour), (16, 36 + 20 * i))
        if self.message:
            s.blit(hud.small.render(self.message[:70], True, (255, 110, 90)),
                   (16, 36 + 20 * len(PARAMETERS) + 4))
        self._chart(hud, s, pg.Rect(16, 300, w - 32, h - 316), speed)
        pos = (window_size[0] - w - 10, 40)
        return (pg.image.tobytes(s, "RGBA"), (w, h), pos)

    def _chart(self, hud, surface, rect, speed):
        pg = hud.pygame
        pg.draw.rect(surface, (255, 255, 255, 60), rect, 1)
        lo, hi = -10.0, 10.0

        def px(v, re):
            x = rect.left + (v - SPEEDS[0]) / (SPEEDS[-1] - SPEEDS[0]) * rect.width
            y = rect.bottom - (min(max(re, lo), hi) - lo) / (hi - lo) * rect.height
            return x, y
        stable = self.table.max(axis=1) < 0
        for k in range(len(SPEEDS) - 1):
            if stable[k] and stable[k + 1]:
                x0, _ = px(SPEEDS[k], 0)
                x1, _ = px(SPEEDS[k + 1], 0)
                pg.draw.rect(surface, (80, 160, 80, 90),
                             pg.Rect(x0, rect.top, x1 - x0 + 1, rect.height))
        pg.draw.line(surface, (255, 255, 255, 120), px(0, 0), px(10, 0))
        for j, colour in enumerate(((120, 220, 120), (255, 170, 60),
                                    (90, 200, 255), (230, 90, 230))):
            pts = [px(v, r) for v, r in zip(SPEEDS, self.table[:, j])]
            pg.draw.lines(surface, colour, False, pts, 2)
        x, _ = px(min(max(speed, 0), 10), 0)
        pg.draw.line(surface, (255, 255, 255), (x, rect.top), (x, rect.bottom), 1)
        surface.blit(hud.small.render("real parts of the eigenvalues, 0-10 m/s "
                                      "(green band: self-stable)", True,
                                      (230, 230, 230)), (rect.left + 4, rect.top + 4))
