"""The ride task: one nonlinear run per bicycle, through the same engine,
rider and fall checks as ``bikesim run``, headless and as fast as it goes.

Figures (SI: s, rad, m):

* ``fell``: True if the run ended in a fall (or a failed solve), with
  ``fall_time`` and ``fall_reason`` (empty otherwise);
* ``max_lean``, ``max_steer``: the largest |lean| and |steer| of the run;
* ``rms_path_error``, ``max_path_error``: the path rider's lateral error
  (empty without a path);
* ``distance``: how far the rear contact point travelled.

The rider's gains are designed for each bicycle (its own linearisation),
on a speed table from 1 m/s below the ride's speed to 2 m/s above it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

FIGURES = ("fell", "fall_time", "fall_reason", "max_lean", "max_steer",
           "rms_path_error", "max_path_error", "distance")


class _Figures:
    """A listener: the run's extremes and path errors."""

    def __init__(self):
        self.max_lean = self.max_steer = self.distance = 0.0
        self.sum2 = self.max_error = 0.0
        self.count = 0
        self.last = None

    def on_batch(self, batch):
        from bikesim.physics import core
        s = batch.states
        if not len(s):
            return
        self.max_lean = max(self.max_lean, float(np.abs(s[:, core.LEAN]).max()))
        self.max_steer = max(self.max_steer, float(np.abs(s[:, core.STEER]).max()))
        xy = s[:, [core.X, core.Y]]
        if self.last is not None:
            xy = np.vstack([self.last, xy])
        self.distance += float(np.hypot(*np.diff(xy, axis=0).T).sum())
        self.last = xy[-1]
        e = batch.extras.get("path_error")
        if e is not None and len(e):
            self.max_error = max(self.max_error, float(np.abs(e).max()))
            self.sum2 += float((e * e).sum())
            self.count += len(e)

    def on_event(self, event):
        pass

    def close(self):
        pass


class NamedFileError(Exception):
    """A file the ride names (its trace or path) that cannot be used: ``key``
    is the ride's key that names it, ``error`` the file's own InputError."""

    def __init__(self, key, error):
        super().__init__(str(error))
        self.key, self.error = key, error


def setup(ride):
    """(input source, path or None, configuration) of a spec's ride: every
    file it names read and the configuration they give checked.

    Raises
    ------
    NamedFileError
        For the trace's or path's own error (a missing file, a bad CSV, a
        ``# set:`` line the configuration refuses), with the key naming it;
        ``key`` is ``""`` for the ride's own settings.
    """
    from bikesim.errors import InputError
    from bikesim.loop import config
    from bikesim.loop.engine import ZeroSource
    from bikesim.loop.trace import Trace
    from bikesim.world import path as world_path
    source = ZeroSource(ride.push, ride.push_at, ride.push_duration)
    sets, path = [], None
    try:
        if ride.rider == "path":
            path = world_path.load(ride.path)
    except InputError as e:
        raise NamedFileError("path", e) from None
    try:
        if ride.trace:
            source = Trace.load(ride.trace)
            sets = list(source.settings)
            config.load(sets=sets)         # the trace's "# set:" lines alone
    except InputError as e:
        raise NamedFileError("trace", e) from None
    sets += ["events.on_fall=stop", "run.realtime=false"]
    if path is not None:
        x, y, heading = path.start
        sets += [f"initial.x={x!r}", f"initial.y={y!r}", f"initial.heading={heading!r}"]
    sets.append(f"initial.speed={ride.speed!r}")
    try:
        return source, path, config.load(sets=sets)
    except InputError as e:
        raise NamedFileError("", e) from None


class Rides:
    """Rides bicycles of one spec (what a worker sets up once)."""

    def __init__(self, ride):
        self.ride = ride
        self.source, self.path, self.cfg = setup(ride)

    def run(self, params) -> dict:
        """The figures of one bicycle's ride (ModelParameters), through its
        own Engine.run."""
        engine, figures = self._engine(params)
        return _figures_of(engine, figures, engine.run(self.ride.seconds, realtime=False))

    def run_many(self, bicycles) -> list:
        """run()'s figures of each bicycle, or the exception that is its
        row's problem; the rides stepped together, a block of bicycles at a
        time (bikesim.rider.lockstep), which gives each ride's figures bit
        for bit as run() does."""
        from bikesim.rider import lockstep
        built = []
        for params in bicycles:
            try:
                built.append(self._engine(params))
            except Exception as e:          # noqa: BLE001 -- the row says what went wrong
                built.append(e)
        ready = [b for b in built if not isinstance(b, Exception)]
        try:
            results = iter(lockstep.run([engine for engine, _ in ready], self.ride.seconds))
        except Exception:                   # noqa: BLE001 -- which one: each on its own
            from bikesim.sweep.runner import _run_one
            return [b if isinstance(b, Exception) else _run_one(self.run, p)
                    for b, p in zip(built, bicycles)]
        return [b if isinstance(b, Exception) else _figures_of(*b, next(results))
                for b in built]

    def _engine(self, params):
        """(engine, figures listener) of one bicycle's ride, its rider's
        gains designed."""
        from bikesim.loop.engine import Engine
        from bikesim.physics.model import Model
        from bikesim.rider.design import Tuning
        from bikesim.rider.rider import Rider
        ride = self.ride
        model = Model(params, self.cfg["physics"]["integrator"])
        rider = None
        if ride.rider != "none":
            tuning = dataclasses.replace(
                Tuning.from_config(self.cfg["rider"]),
                min_speed=max(0.5, ride.speed - 1.0), max_speed=max(1.5, ride.speed + 2.0))
            rider = Rider(model, ride.rider, tuning, self.path, speed=ride.speed,
                          keep_design=False)
        figures = _Figures()
        return Engine(model, self.cfg, self.source, [figures], rider=rider), figures


def _figures_of(engine, figures, result) -> dict:
    fall = next((e for e in result.events if e.kind in ("fall", "solve_failed")), None)
    rider = engine.rider
    path = rider is not None and rider.path is not None and figures.count
    return dict(
        fell=fall is not None,
        fall_time=fall.time if fall else None,
        fall_reason=fall.message if fall else None,
        max_lean=figures.max_lean, max_steer=figures.max_steer,
        rms_path_error=math.sqrt(figures.sum2 / figures.count) if path else None,
        max_path_error=figures.max_error if path else None,
        distance=figures.distance)
