"""A person at the keyboard, for tests that ride the ride controller (no
window) or the window's app: a frame clock (a minute's ride in seconds,
every frame 1/60 s of ride) and key presses that act on what was seen a
reaction time ago, as a person's do."""
from __future__ import annotations

import math

import numpy as np

FRAME = 1.0 / 60.0


class FrameClock:
    """Pacer clock that moves one frame per tick()."""

    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t

    def tick(self):
        self.t += FRAME


class Person:
    """each_frame(ride) for RideController.run or App.run: ticks the clock,
    watches the bicycle and presses keys (posted to the ride). policy(person, t, seen) -> a key to tap ("left"/"right"),
    a key to hold, or None; seen is the (lean, yaw) of ``delay`` s ago.
    A tap lasts ``tap`` s."""

    def __init__(self, clock, policy, delay=0.2, tap=0.2):
        import pygame
        self.pg = pygame
        self.clock, self.policy, self.delay, self.tap = clock, policy, delay, tap
        self.history = []            # (t, lean, yaw)
        self.down = {}               # key name -> release time
        self.taps = 0
        self.max_lean = 0.0
        self.fell = False

    def key(self, app, kind, name):
        pg = self.pg
        code = {"left": pg.K_LEFT, "right": pg.K_RIGHT, "b": pg.K_b}[name]
        app.post(pg.event.Event(kind, key=code, mod=0, unicode="", scancode=0))

    def __call__(self, app):
        self.clock.tick()
        t = app.engine.t
        st = app.engine.state
        self.history.append((t, st.lean, st.yaw))
        self.max_lean = max(self.max_lean, abs(st.lean))
        self.fell = self.fell or app.latest.fallen
        for name, until in list(self.down.items()):
            if t >= until:
                self.key(app, self.pg.KEYUP, name)
                del self.down[name]
        seen = next(((lean, yaw) for (ts, lean, yaw) in reversed(self.history)
                     if ts <= t - self.delay), None)
        if seen is None or self.down:
            return
        what = self.policy(self, t, seen)
        if what:
            name, hold = what if isinstance(what, tuple) else (what, self.tap)
            self.key(app, self.pg.KEYDOWN, name)
            self.down[name] = t + hold
            self.taps += 1


def hands_off(person, t, seen):
    return None


def random_taps(seed=1, every=(0.8, 2.0), length=(0.15, 0.3)):
    """Taps either way at random moments, like fidgeting or a nervous rider."""
    rng = np.random.default_rng(seed)
    state = {"next": rng.uniform(*every)}

    def policy(person, t, seen):
        if t < state["next"]:
            return None
        state["next"] = t + rng.uniform(*every)
        return (("left", "right")[rng.integers(2)], float(rng.uniform(*length)))
    return policy


def correcting(threshold=math.radians(2.0)):
    """Steer into the lean seen: a right lean gets a Right tap."""
    def policy(person, t, seen):
        lean, _ = seen
        if abs(lean) < threshold:
            return None
        return "right" if lean > 0 else "left"
    return policy


def hold(key, start, seconds):
    """Hold one key from start for seconds, once."""
    def policy(person, t, seen):
        if t >= start and not person.taps:
            return (key, seconds)
        return None
    return policy
