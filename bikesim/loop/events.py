"""What the engine watches for in each batch of steps: a fall (a lean past
events.fall_lean, a body part below the ground, a wheel off the ground for
longer than events.lift_off_time), a wheel lifting off or skidding (each
reported where it starts) and a failed solve.

``EventDetector`` keeps what spans batches (whether a wheel was lifting or
skidding at the end of the last one, since when a wheel is off the ground);
the engine owns one and clears it on a reset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bikesim.physics import core
from bikesim.physics.model import STATUS_TEXT
from bikesim.physics.terrain_geometry import lowest_heights_of

# every kind of Event (a log read back names only these)
EVENT_KINDS = ("fall", "lift_off", "skid", "solve_failed", "reset")
SIDEWAYS_LEAN = 0.5        # rad: a wheel lifting beyond this lean is a fall over
_WHEELS = (("rear", core.OUT_REAR_NORMAL, core.OUT_REAR_LATERAL),
           ("front", core.OUT_FRONT_NORMAL, core.OUT_FRONT_LATERAL))


@dataclass(frozen=True)
class Event:
    """Something the engine detected: fall, lift_off, skid, solve_failed,
    reset.

    Parameters
    ----------
    time : float
        When it happened (s of simulated time).
    kind : str
        ``fall``, ``lift_off``, ``skid``, ``solve_failed`` or ``reset``.
    message : str
        What happened, for a person.
    values : dict
        The numbers behind it (lean in rad, forces in N, ...).
    """
    time: float
    kind: str
    message: str
    values: dict = field(default_factory=dict)

    def __str__(self):
        return f"t = {self.time:.3f} s: {self.kind}: {self.message}"


def hard_torque(model) -> float:
    """A brake or drive torque that can lift a wheel: one decelerating
    (accelerating) the bicycle at a tenth of g or more (N m)."""
    b = model.params.bicycle
    return 0.1 * (b.mR + b.mB + b.mH + b.mF) * b.g * b.rR


class EventDetector:
    """Finds the events in one batch of steps after another."""

    def __init__(self):
        self.conditions = {}     # (kind, wheel) -> lifting/skidding at the last row
        self.lift_since = {}     # wheel -> time (s) its lift-off began
        self._heights = np.zeros(0)

    def clear(self):
        """Forget the batches before (a reset)."""
        self.conditions.clear()
        self.lift_since.clear()

    def detect(self, model, ev_cfg, t, steps, dt, states, outs, done, u, rows,
               finished=False):
        """Events in a simulated batch: (events, steps to keep, stop, the
        steps with outputs to publish).

        model, ev_cfg (the configuration's ``events``), t (s) and steps (the
        engine's time and step count at the batch's start), dt (s); states,
        outs, u the batch's arrays and done the steps completed; rows the
        steps whose outputs were computed: lift-off and skid are checked on
        them, falls on every step (a fall's step gets its outputs computed
        here). finished: the rider reached its end (a failed solve after
        that is no event)."""
        events, keep, stop = [], done, None
        times = dt * (steps + np.arange(done))
        lean = states[:done, core.LEAN]
        fall = self._fall(model, ev_cfg, states, done, lean)
        wheel_fall = self._wheel_off_too_long(model, ev_cfg, outs[rows], times[rows], rows,
                                              u, lean)
        if wheel_fall is not None and (fall is None or wheel_fall[0] < fall[0]):
            fall = wheel_fall
        if fall is not None:
            k, why, values = fall
            events.append(Event(times[k], "fall", why, values))
            keep = k + 1
            stop = "fall"
            if not np.any(rows == k):       # the fall's step gets a log row
                outs[k] = model.outputs_at(states[k], u[k])
                rows = np.union1d(rows[rows < k], [k]).astype(np.int64)
        rows = rows[rows < keep]
        events += self._contact_events(ev_cfg["friction"], outs[rows], t + rows * dt)
        if done < len(u) and stop is None and not finished:
            status = int(outs[done, core.OUT_STATUS])
            events.append(Event(t + done * dt, "solve_failed",
                                STATUS_TEXT.get(status, f"status {status}"),
                                {"status": status}))
            stop = "solve_failed"
        events.sort(key=lambda e: (e.time, e.kind == "fall"))
        return events, keep, stop, rows

    def _fall(self, model, ev_cfg, states, n, lean):
        """(step, why, values) of the first lean past fall_lean or body part
        below the ground, or None."""
        if len(self._heights) < n:
            self._heights = np.zeros(n)
        heights = self._heights[:n]
        # on the model's ground: a terrain state's parts above the surface
        lowest_heights_of(model, states[:n], heights)
        fallen = (np.abs(lean) > ev_cfg["fall_lean"]) | (heights < 0.0)
        if not fallen.any():
            return None
        k = int(np.argmax(fallen))
        why = (f"lean {math.degrees(lean[k]):.1f} degrees passed "
               f"{math.degrees(ev_cfg['fall_lean']):.0f}"
               if abs(lean[k]) > ev_cfg["fall_lean"] else
               f"a part of the bicycle or rider is {-heights[k]:.3f} m "
               "below the ground")
        return k, why, {"lean": float(lean[k]), "lowest_height": float(heights[k])}

    def _wheel_off_too_long(self, model, ev_cfg, o_rows, t_rows, rows, u, lean):
        """(step, why, values) of the first wheel off the ground for longer
        than lift_off_time (the rear one first at the same step), or None.
        The model's contact is two-sided: it would hold the wheel down."""
        found = None
        for wheel, n_idx, _ in _WHEELS:
            j = self._lifted_too_long(wheel, o_rows[:, n_idx] < 0.0, t_rows,
                                      ev_cfg["lift_off_time"])
            if j is None or (found is not None and rows[j] >= found[0]):
                continue
            k = int(rows[j])
            what = self._how_it_lifted(model, wheel, u[k], o_rows[j], lean[k])
            found = (k, f"{what}: the {wheel} wheel stayed off the ground for "
                        f"{1e3 * ev_cfg['lift_off_time']:.0f} ms (normal force "
                        f"{o_rows[j, n_idx]:.0f} N)",
                     {"wheel": wheel, "lean": float(lean[k]),
                      "normal": float(o_rows[j, n_idx])})
        return found

    @staticmethod
    def _how_it_lifted(model, wheel, u_k, out_k, lean_k):
        """Braking lifts the rear wheel (over the bars), driving the front
        one (a wheelie); otherwise a wheel leaves the ground as the bicycle
        falls over."""
        hard = hard_torque(model)
        if wheel == "rear" and u_k[core.IN_BRAKE_FRONT] > hard and abs(lean_k) < SIDEWAYS_LEAN:
            return "over the bars"
        if wheel == "front" and out_k[core.OUT_DRIVE_TORQUE] > hard \
                and abs(lean_k) < SIDEWAYS_LEAN:
            return "a wheelie"
        if abs(lean_k) >= SIDEWAYS_LEAN:
            return f"fell over (lean {math.degrees(lean_k):.0f} degrees)"
        return f"lost a wheel (lean {math.degrees(lean_k):.0f} degrees)"

    def _contact_events(self, mu, o, times):
        """lift_off and skid events where each begins (edges carried over
        from the batch before)."""
        events = []
        for wheel, n_idx, l_idx in _WHEELS:
            normal, lateral = o[:, n_idx], o[:, l_idx]
            lift = normal < 0.0
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(normal > 0, np.abs(lateral) / normal, np.inf)
            skid = ~lift & (ratio > mu)
            for kind, mask, text in (
                    ("lift_off", lift, "normal force {n:.1f} N < 0: the "
                     "{w} wheel would lift off"),
                    ("skid", skid, "lateral/normal force {r:.2f} > {mu}: the "
                     "{w} wheel would skid")):
                key = (kind, wheel)
                prev = self.conditions.get(key, False)
                starts = np.flatnonzero(mask & ~np.concatenate(([prev], mask[:-1])))
                for j in starts:
                    events.append(Event(
                        times[j], kind, text.format(n=normal[j], r=ratio[j], mu=mu, w=wheel),
                        {"wheel": wheel, "normal": float(normal[j]),
                         "lateral": float(lateral[j])}))
                if len(mask):
                    self.conditions[key] = bool(mask[-1])
        return events

    def _lifted_too_long(self, wheel, lifted, times, limit):
        """The first step at which the wheel has been off the ground (for
        this batch and those before it) for at least ``limit`` s, or None;
        remembers a lift still going on at the batch's end."""
        since = self.lift_since.get(wheel)
        found = None
        run_start = since if (len(lifted) and lifted[0]) else None
        for k in range(len(lifted)):
            if not lifted[k]:
                run_start = None
                continue
            if run_start is None:
                run_start = times[k]
            if times[k] - run_start >= limit - 1e-9:
                found = k
                break
        if found is None:
            self.lift_since[wheel] = run_start if len(lifted) and lifted[-1] else None
        return found
