"""Classroom demonstrations: ``bikesim demo NAME`` (``--list``).

Each demo is a short scripted scene (configuration, an input trace,
captions) with a claim that is checked on its own log, so the demo cannot
quietly stop showing what it says. It runs headless (captions printed),
in the window (captions on screen) or to frames/video.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bikesim.loop.engine import Listener
from bikesim.physics import core


@dataclass(frozen=True)
class Demo:
    name: str
    title: str
    sets: tuple                  # configuration overrides (--set syntax)
    trace: str                   # CSV text (see bikesim.loop.trace)
    duration: float
    captions: tuple              # (start s, end s, text)
    check: object = field(repr=False)   # f(times, states, outputs) -> (ok, text)
    rider: str = ""              # a rider controller in the loop (bikesim.rider)
    path: str = ""               # the path it follows (config/paths), started on
    key: tuple = ()              # (start s, end s) of the moment shown in slow motion


def _peaks(t, lean, t0, t1):
    sel = (t >= t0) & (t < t1)
    return np.abs(lean[sel]).max() if sel.any() else 0.0


def _self_stability(t, y, o):
    lean = y[:, core.LEAN]
    peak = _peaks(t, lean, 1.0, 3.0)
    end = _peaks(t, lean, t[-1] - 1.0, t[-1] + 1)
    ok = peak > math.radians(1.0) and end < 0.1 * peak
    return ok, (f"the push leaned it {math.degrees(peak):.1f} degrees; a second "
                f"before the end it leans {math.degrees(end):.2f}: it recovered "
                "hands-free" if ok else "it did not recover")


def _weave(t, y, o):
    lean = y[:, core.LEAN]
    early, late = _peaks(t, lean, 1.0, 2.5), _peaks(t, lean, t[-1] - 1.5, t[-1] + 1)
    crossings = int(np.count_nonzero(np.diff(np.sign(lean[t > 1.2])) != 0))
    ok = late > 3 * early and crossings >= 2
    return ok, (f"lean swings {crossings} times across upright and grows from "
                f"{math.degrees(early):.1f} to {math.degrees(late):.1f} degrees: "
                "the weave is unstable" if ok else "no growing oscillation")


def _capsize(t, y, o):
    lean = y[:, core.LEAN]
    after = lean[t > 4.0]
    same_side = bool(np.all(np.sign(after) == np.sign(after[-1])))
    growing = bool(np.all(np.diff(np.abs(after)) > 0))
    ok = same_side and growing and abs(after[-1]) > 2 * abs(after[0])
    return ok, (f"after the wobble dies out the lean creeps from "
                f"{math.degrees(after[0]):.2f} to {math.degrees(after[-1]):.2f} "
                "degrees, one way, no oscillation: a slow capsize" if ok
                else "no slow capsize")


def _countersteer(t, y, o):
    yaw_rate = o[:, core.OUT_YAW_RATE]
    pulse = (t > 0.5) & (t < 0.8)
    first_right = bool(np.all(yaw_rate[pulse] > 0))
    lean_left = bool(np.all(y[pulse, core.LEAN] < 0))
    turned_left = y[-1, core.YAW] < -0.1
    ok = first_right and lean_left and turned_left
    return ok, (f"steer torque to the right: it first turns right (yaw rate "
                f"{yaw_rate[pulse].max():.2f} rad/s), leans left, and ends up "
                f"heading {math.degrees(y[-1, core.YAW]):.0f} degrees: to the left"
                if ok else "no countersteer")


def _rider_lean(t, y, o):
    upper, lean = y[:, core.UPPER_LEAN], y[:, core.LEAN]
    moving = (t > 0.55) & (t < 0.95)
    opposite = bool(np.all(lean[moving] < 0) and np.all(upper[moving] > 0))
    turned_right = y[-1, core.YAW] > 0.1
    ok = opposite and turned_right
    return ok, (f"leaning the upper body right first rolls the bicycle left, then "
                f"it steers and turns right (heading "
                f"{math.degrees(y[-1, core.YAW]):.0f} degrees): the rider steers "
                "by leaning" if ok else "leaning did not steer it")


def _two_mass_skate(t, y, o):
    lean = y[:, core.LEAN]
    peak = _peaks(t, lean, 0.0, 3.0)
    end = _peaks(t, lean, t[-1] - 1.0, t[-1] + 1)
    ok = peak > math.radians(0.5) and end < 0.1 * peak
    return ok, (f"leaned {math.degrees(peak):.1f} degrees, {math.degrees(end):.2f} at "
                "the end: it recovered without gyroscopic wheels and with "
                "negative trail" if ok else "it did not recover")


def _lane_change(t, y, o):
    from bikesim.world.path import load
    path = load("lane_change")
    off = np.array([abs(path.nearest(x, yy)[1]) for x, yy in
                    zip(y[::10, core.X], y[::10, core.Y])])
    lean = np.degrees(np.abs(y[:, core.LEAN])).max()
    ok = off.max() < 0.25 and abs(y[-1, core.Y] - 3.0) < 0.1
    return ok, (f"the rider changed lane 3 m to the right, never more than "
                f"{100 * off.max():.1f} cm off the path, leaning up to {lean:.1f} "
                "degrees" if ok else f"it left the path by {off.max():.2f} m")


def _balance_slow(t, y, o):
    lean = y[:, core.LEAN]
    peak = _peaks(t, lean, 1.0, 4.0)
    end = _peaks(t, lean, t[-1] - 1.0, t[-1] + 1)
    ok = t[-1] > 9.9 and peak > math.radians(0.5) and end < math.radians(0.2)
    return ok, (f"the push leaned it {math.degrees(peak):.1f} degrees; the rider's "
                f"steering brought it back ({math.degrees(end):.2f} degrees at the "
                "end) at a speed where it cannot balance itself" if ok
                else "the rider did not keep it up")


PUSH = "time,lateral_force:hold\n0,0\n1.0,{f}\n1.2,0\n{end},0\n"

DEMOS = {d.name: d for d in (
    Demo("self_stability", "Self-stability at 5 m/s",
         ("initial.speed=5.0",), PUSH.format(f=50, end=10), 10.0,
         ((0.0, 1.0, "5 m/s, hands off: the benchmark bicycle rolls straight"),
          (1.0, 1.2, "a push to the right at the saddle"),
          (1.2, 5.0, "it steers into the lean, all by itself..."),
          (5.0, 10.0, "...and recovers: self-stable between 4.3 and 6.0 m/s")),
         _self_stability, key=(1.0, 2.5)),
    Demo("weave", "The weave at 3 m/s",
         ("initial.speed=3.0", 'modes.speed="imposed"'), PUSH.format(f=5, end=5.0),
         5.0,
         ((0.0, 1.0, "3 m/s: below the weave speed (4.3 m/s)"),
          (1.0, 1.2, "the same kind of push"),
          (1.2, 5.0, "the bicycle overcorrects: an oscillating, growing weave")),
         _weave, key=(1.0, 2.5)),
    Demo("capsize", "Capsize at 8 m/s",
         ("initial.speed=8.0", 'modes.speed="imposed"'), PUSH.format(f=50, end=14),
         14.0,
         ((0.0, 1.0, "8 m/s: above the capsize speed (6.0 m/s)"),
          (1.0, 4.0, "after a push the wobble dies out quickly..."),
          (4.0, 14.0, "...but the lean creeps on, one way: a slow capsize fall")),
         _capsize, key=(1.0, 3.0)),
    Demo("countersteer", "Countersteering at 4 m/s",
         ("initial.speed=4.0",),
         "time,speed,steer_torque:hold\n0,4,0\n0.5,4,1.0\n1.0,4,0\n4.0,4,0\n", 4.0,
         ((0.0, 0.5, "4 m/s, straight"),
          (0.5, 1.0, "a steer torque to the RIGHT..."),
          (1.0, 4.0, "...leans the bicycle left, and it turns LEFT: countersteering")),
         _countersteer, key=(0.5, 1.5)),
    Demo("rider_lean", "Steering by leaning",
         ("initial.speed=5.0",),
         "time,speed,lean_angle:cubic\n0,5,0\n0.5,5,0\n0.9,5,0.2\n3.0,5,0.2\n", 3.0,
         ((0.0, 0.5, "5 m/s, hands off"),
          (0.5, 0.9, "the rider leans the upper body to the right..."),
          (0.9, 3.0, "...the frame rolls left first, then the bicycle turns right")),
         _rider_lean, key=(0.5, 1.5)),
    Demo("two_mass_skate", "Stable without gyroscopes or trail",
         # (the frictionless skate of Kooijman et al.: its rolling resistance's
         # steer torque in a lean turns its slow mode unstable)
         ('model.bicycle="two_mass_skate"', "initial.speed=3.0",
          'modes.speed="imposed"', "initial.lean_rate=0.15", "physics.resistance=false"),
         PUSH.format(f=0, end=12), 12.0,
         ((0.0, 1.5, "a two-mass skate: wheels with no spin inertia, negative trail"),
          (1.5, 12.0, "started with a lean rate, it recovers anyway (Kooijman et al. 2011)")),
         _two_mass_skate, key=(0.0, 2.0)),
    Demo("balance_slow", "A rider balancing at 2 m/s",
         ("initial.speed=2.0",), PUSH.format(f=100, end=10), 10.0,
         ((0.0, 1.0, "2 m/s: far below the weave speed; hands off it falls in seconds"),
          (1.0, 1.2, "a 100 N push to the right..."),
          (1.2, 10.0, "...the LQR rider steers into the fall and holds it up")),
         _balance_slow, rider="balance", key=(1.0, 2.5)),
    Demo("lane_change", "A lane change at 5 m/s",
         ("initial.speed=5.0",), "time,lateral_force\n0,0\n17,0\n", 17.0,
         ((0.0, 4.0, "5 m/s along a lane; the rider looks 1.5 s ahead"),
          (4.0, 9.0, "a 3 m lane change to the right: it steers left first, then leans in"),
          (9.0, 17.0, "...and settles in the new lane")),
         _lane_change, rider="path", path="lane_change",
         key=(4.0, 7.0)),
)}


SLOW_MOTION = 0.25        # of real time, during a demo's key moment


def time_scale_at(demo: Demo, t: float) -> float:
    """How fast a demo is shown at time t: slowed during its key moment."""
    return SLOW_MOTION if demo.key and demo.key[0] <= t < demo.key[1] else 1.0


def caption_at(demo: Demo, t: float):
    for start, end, text in demo.captions:
        if start <= t < end:
            return text
    return None


class Recorder(Listener):
    """Collects the published steps that have outputs."""

    def __init__(self):
        self.parts = []

    def on_batch(self, batch):
        # the steps that have outputs (every few milliseconds)
        k = batch.output_steps
        self.parts.append((batch.times[k].copy(), batch.states[k].copy(),
                           batch.outputs.copy()))

    def arrays(self):
        if not self.parts:
            return np.zeros(0), np.zeros((0, core.N_STATE)), np.zeros((0, core.N_OUT))
        return tuple(np.concatenate([p[i] for p in self.parts]) for i in range(3))


class CaptionPrinter(Listener):
    def __init__(self, demo):
        self.demo = demo
        self.shown = set()

    def on_batch(self, batch):
        for start, end, text in self.demo.captions:
            if start not in self.shown and batch.times[0] - 1e-9 <= start <= batch.times[-1] + 1e-9:
                self.shown.add(start)
                print(f"  t = {start:4.1f} s  {text}", flush=True)


def trace_of(demo: Demo):
    import pathlib
    import tempfile

    from bikesim.loop.trace import Trace
    path = pathlib.Path(tempfile.mkdtemp()) / f"{demo.name}.csv"
    path.write_text(demo.trace)
    return Trace.load(path)


class DemoTimeline(Listener):
    """A demo as the ride goes on: the caption of the moment and, given a
    pacer, its key moment at a quarter speed (SLOW_MOTION).

    Parameters
    ----------
    demo : Demo
        The demo shown.
    pacer : bikesim.loop.engine.Pacer, optional
        The window's pacer, whose time scale is slowed during the key
        moment (None: no slow motion).
    dt : float
        The engine's step (s): a batch's last step ends dt after it starts.

    Attributes
    ----------
    caption : str or None
        The caption at the engine's time.
    """

    def __init__(self, demo, pacer=None, dt=0.0):
        self.demo, self.pacer, self.dt = demo, pacer, dt
        self._slowed = 1.0          # the slow motion's share of the time scale
        self.caption = None
        self._at(0.0)

    def _at(self, t):
        self.caption = caption_at(self.demo, t)
        if self.pacer is not None:
            scale = time_scale_at(self.demo, t)
            if scale != self._slowed:
                self.pacer.time_scale *= scale / self._slowed
                self._slowed = scale

    def on_batch(self, batch):
        if len(batch.times):
            self._at(float(batch.times[-1]) + self.dt)     # the engine's time now
