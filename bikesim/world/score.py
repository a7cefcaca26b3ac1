"""Scoring a ride on a course: time, gates, cones, distance from the road's
centre, falls.

A Scorer listens to the engine like a log does. Every few milliseconds of
ride it places both wheels' contact points on the course (progress along
the road and signed distance from its centre, positive right):

* a gate is passed when the rear contact crosses the gate's line between
  its cones (their centres less a cone's radius), missed when it crosses
  elsewhere or the ride ends before it;
* a cone is hit when either contact point comes within a cone's radius
  plus half a tyre of its centre (each cone counts once);
* off the road is either contact further than half the road's width from
  its centre; the ``farthest`` goal ends there;
* the time runs from the first step to the rear contact crossing the
  finish; a fall ends the attempt; a reset (R) starts a new one.

The result: ``fastest`` courses are ranked by time plus 5 s per missed gate
and 2 s per cone hit, ``slowest`` by time less those, ``farthest`` by the
metres ridden on the road. Only a finished attempt has a result.
"""

from __future__ import annotations

import json
import math
import pathlib
import time as _time

import numpy as np

from bikesim import files, userdirs
from bikesim.loop.engine import Listener
from bikesim.physics import core
from bikesim.physics.terrain_geometry import front_contacts_of
from bikesim.world.course import CONE_RADIUS, Course
from bikesim.world.path import DS

SAMPLE = 0.005               # s between the scored samples
TYRE_HALF = 0.02             # m
GATE_PENALTY = 5.0           # s per missed gate
CONE_PENALTY = 2.0           # s per cone hit
SEARCH = 3.0                 # m either side of the last progress searched


def _distinct(road) -> int:
    """How many of the road's points are distinct: a closed road's last
    point (s = length) is its first again, so the seam is searched once.
    Left in, the start found that last point (the first in the search
    order) and scored the start as a lap done: the finish, one lap round,
    was behind the rider from the first sample."""
    return len(road.s) - 1 if road.closed else len(road.s)


class Scorer(Listener):
    """Scores a ride on a course as an engine listener (see the module).

    Parameters
    ----------
    course : Course
    model : bikesim.physics.model.Model
        The model ridden (its parameters place the wheels' contacts).

    Attributes
    ----------
    progress : float
        m along the road, laps included.
    time : float or None
        s from the start to the finish line, once finished.
    passed, missed : list of int
        Gate numbers.
    falls : int
    """

    def __init__(self, course: Course, model):
        self.course = course
        self.model = model
        # as arrays: every cone is measured at every sample (at most
        # course.MAX_CONES of them)
        cones = np.array(course.all_cones(), dtype=float).reshape(-1, 2)
        self.cone_x, self.cone_y = cones[:, 0], cones[:, 1]
        self.every = None
        self.restart()

    def restart(self, t0=None):
        self.t0 = t0
        self.index = 0                  # road point of the last progress
        self.laps = 0
        self.progress = 0.0             # m along the road (with laps)
        self.max_progress = 0.0
        self.next_gate = 0
        self.passed, self.missed = [], []
        self.cones_hit = set()
        self.sum_sq, self.samples = 0.0, 0     # of the offset: its rms, kept
        self.max_offset = 0.0                  # as sums (the HUD asks every frame)
        self.off_road_time = 0.0
        self.on_road_distance = None    # where it first left the road
        self.falls = 0
        self.finished = False
        self.ended = False              # finished, fell or closed
        self.time = None
        self.t = t0 or 0.0
        self._last = None               # (t, progress, rear x, rear y)

    # --- the engine's side
    def on_batch(self, batch):
        if self.ended or len(batch.times) == 0:
            return
        if self.every is None:
            dt = float(batch.times[1] - batch.times[0]) if len(batch.times) > 1 else 1e-3
            self.every = max(1, int(round(SAMPLE / dt)))
        pick = np.arange(0, len(batch.times), self.every)
        if pick[-1] != len(batch.times) - 1:
            pick = np.append(pick, len(batch.times) - 1)
        states = np.ascontiguousarray(batch.states[pick])
        fronts = np.zeros((len(pick), 2))
        front_contacts_of(self.model, states, fronts)     # on the course's ground
        for k, t in enumerate(batch.times[pick]):
            self._sample(float(t), states[k, core.X], states[k, core.Y], fronts[k])
            if self.ended:
                break

    def on_event(self, event):
        if event.kind == "reset":
            self.restart()
        elif event.kind == "fall" and not self.ended:
            self.falls += 1
            self._end()

    def close(self):
        if not self.ended:
            self._end()

    # --- scoring
    def _nearest(self, x, y):
        """(road index, metres along past it, signed offset) of the road
        point nearest (x, y), searched near the last progress."""
        road = self.course.road
        n = _distinct(road)
        w = int(SEARCH / DS)
        idx = np.arange(self.index - w, self.index + w + 1)
        idx = idx % n if road.closed else idx[(idx >= 0) & (idx < n)]
        i = int(idx[np.argmin((road.x[idx] - x) ** 2 + (road.y[idx] - y) ** 2)])
        th = road.heading[i]
        along = (x - road.x[i]) * math.cos(th) + (y - road.y[i]) * math.sin(th)
        side = -(x - road.x[i]) * math.sin(th) + (y - road.y[i]) * math.cos(th)
        return i, along, side

    def _locate(self, x, y):
        """(progress with laps, signed offset) of the rear contact; moves the
        progress on (and counts laps round a closed road)."""
        road = self.course.road
        n = _distinct(road)
        i, along, side = self._nearest(x, y)
        # round the seam forwards a lap more, backwards a lap less: a start
        # a little behind the seam is a little below 0, not a lap gone
        if road.closed and self.index > 0.75 * n and i < 0.25 * n:
            self.laps += 1
        elif road.closed and self.index < 0.25 * n and i > 0.75 * n:
            self.laps -= 1
        self.index = i
        return self.laps * road.length + road.s[i] + along, side

    def _sample(self, t, x, y, front):
        c = self.course
        if self.t0 is None:
            self.t0 = t
        self.t = t
        s, offset = self._locate(x, y)
        front_offset = self._nearest(*front)[2]
        self.progress = s
        self.max_progress = max(self.max_progress, s)
        self.sum_sq += offset * offset
        self.samples += 1
        self.max_offset = max(self.max_offset, abs(offset))
        half = c.width / 2
        off_road = abs(offset) > half or abs(front_offset) > half
        if self._last is not None:
            dt = t - self._last[0]
            if off_road:
                self.off_road_time += dt
            self._gates(self._last, (t, s, x, y))
        if off_road and self.on_road_distance is None:
            self.on_road_distance = max(0.0, s)
        if len(self.cone_x):
            reach = CONE_RADIUS + TYRE_HALF
            hit = ((np.hypot(self.cone_x - x, self.cone_y - y) < reach)
                   | (np.hypot(self.cone_x - front[0], self.cone_y - front[1]) < reach))
            self.cones_hit.update(np.flatnonzero(hit).tolist())
        if self._last is not None and self._last[1] < c.finish <= s:
            a = (c.finish - self._last[1]) / (s - self._last[1])
            self.time = self._last[0] + a * (t - self._last[0]) - self.t0
            self.finished = True
            self._end()
        elif c.goal == "farthest" and self.on_road_distance is not None:
            self._end()
        self._last = (t, s, x, y)

    def _gates(self, last, now):
        gates = self.course.gates
        while self.next_gate < len(gates) and last[1] < gates[self.next_gate].s <= now[1]:
            g = gates[self.next_gate]
            a = (g.s - last[1]) / (now[1] - last[1])
            px, py = last[2] + a * (now[2] - last[2]), last[3] + a * (now[3] - last[3])
            rx, ry = g.right[0] - g.centre[0], g.right[1] - g.centre[1]
            lateral = ((px - g.centre[0]) * rx + (py - g.centre[1]) * ry) / (g.width / 2)
            inside = abs(lateral) <= g.width / 2 - CONE_RADIUS
            (self.passed if inside else self.missed).append(g.number)
            self.next_gate += 1

    def _end(self):
        self.ended = True
        self.missed += [g.number for g in self.course.gates[self.next_gate:]]
        self.next_gate = len(self.course.gates)

    # --- the result
    def result(self) -> dict:
        c = self.course
        distance = (self.on_road_distance if self.on_road_distance is not None
                    else self.max_progress)
        missed = sorted(set(self.missed))
        cones = len(self.cones_hit)
        finished = self.finished and not (c.goal == "farthest" and self.on_road_distance
                                          is not None)
        if not finished:
            value = round(max(0.0, distance), 3) if c.goal == "farthest" else None
        elif c.goal == "fastest":
            value = round(self.time + GATE_PENALTY * len(missed) + CONE_PENALTY * cones, 3)
        elif c.goal == "slowest":
            value = round(self.time - GATE_PENALTY * len(missed) - CONE_PENALTY * cones, 3)
        else:
            value = round(c.finish, 3)
        return {
            "course": c.name, "goal": c.goal, "finished": bool(finished),
            "time_s": None if self.time is None else round(self.time, 3),
            "elapsed_s": round(self.t - (self.t0 or 0.0), 3),
            "distance_m": round(max(0.0, distance), 3),
            "gates_total": len(c.gates), "gates_passed": len(set(self.passed)),
            "gates_missed": missed, "cones_hit": cones,
            "rms_offset_m": round(math.sqrt(self.sum_sq / max(self.samples, 1)), 4),
            "max_offset_m": round(self.max_offset, 4),
            "off_road_s": round(self.off_road_time, 3), "falls": self.falls,
            "result": value, "result_unit": "m" if c.goal == "farthest" else "s",
        }

    def summary(self) -> str:
        """One line for a person."""
        r = self.result()
        gates = (f", gates {r['gates_passed']}/{r['gates_total']}" if r["gates_total"] else "")
        head = (f"{r['course']}: finished in {r['time_s']:.2f} s" if r["finished"]
                else f"{r['course']}: not finished ({'fell' if r['falls'] else 'stopped'} "
                f"after {r['distance_m']:.1f} m)")
        if self.course.goal == "farthest":
            head = f"{r['course']}: {r['distance_m']:.2f} m on the line" + (
                ", to the end" if r["finished"] else "")
        extra = "" if r["result"] is None or self.course.goal == "farthest" else \
            f"; result {r['result']:.2f} s"
        return (f"{head}{gates}, cones hit {r['cones_hit']}, rms {r['rms_offset_m']:.2f} m "
                f"from the centre{extra}")


def write_score(result: dict, path) -> None:
    """The result as JSON (the caller has checked the path is writable)."""
    files.check_write(path, "score")          # never over a file this run read
    pathlib.Path(path).write_text(json.dumps(result, indent=2) + "\n")


BEST = "best results"     # best.json's role in the run's ledger (bikesim.files)


def data_folder() -> pathlib.Path:
    """Where a user's results are kept: the user's data folder
    (bikesim.userdirs; on Linux $XDG_DATA_HOME/bikesim, else
    ~/.local/share/bikesim)."""
    return userdirs.data_dir()


def better(goal, a, b) -> bool:
    """Is result a better than b (None: no result)?"""
    if a is None:
        return False
    if b is None:
        return True
    return a > b if goal in ("slowest", "farthest") else a < b


def keep_best(result: dict, folder=None) -> tuple:
    """Record a result in the user's best results (best.json); returns
    (the best before it or None, whether this one is the new best). A file
    that cannot be read or written is left alone (the ride is not lost
    over it): the second value is then False and a message is given as a
    third."""
    folder = pathlib.Path(folder) if folder is not None else data_folder()
    file = folder / "best.json"
    files.note_read(file, BEST, update=True)   # read and rewritten by the run
    try:
        best = json.loads(file.read_text()) if file.exists() else {}
        if not isinstance(best, dict):
            raise ValueError("not a table of results")
    except (OSError, ValueError) as e:
        return None, False, f"best results {file}: unreadable ({e}); left as it is"
    before = best.get(result["course"])
    previous = before.get("result") if isinstance(before, dict) else None
    if not result["finished"] and result["goal"] != "farthest":
        return previous, False, None
    if better(result["goal"], result["result"], previous):
        best[result["course"]] = dict(result, date=_time.strftime("%Y-%m-%d %H:%M"))
        try:
            folder.mkdir(parents=True, exist_ok=True)
            tmp = file.with_suffix(".tmp")
            files.check_write(file, BEST, update=True)    # replaced below
            tmp.write_text(json.dumps(best, indent=2) + "\n")
            tmp.replace(file)
        except OSError as e:
            return previous, False, f"best results {file}: cannot write ({e})"
        return previous, True, None
    return previous, False, None


def best_of(course_name, folder=None):
    """The user's best result on a course, or None."""
    file = (pathlib.Path(folder) if folder is not None else data_folder()) / "best.json"
    files.note_read(file, BEST, update=True)
    try:
        entry = json.loads(file.read_text()).get(course_name)
        return entry.get("result") if isinstance(entry, dict) else None
    except (OSError, ValueError, AttributeError):
        return None
