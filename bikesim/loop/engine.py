"""The riding loop: one engine for every way of running.

Data flows one way: an input source (trace, keyboard, device) gives input
rows for the coming steps -> the rider stage applies the controls (mode
switches without a jump) -> the model steps (fixed step, batched in numba) ->
each batch of steps (state at each step's start, its inputs and outputs) and
the events found in it are published to the listeners (logger, HUD,
renderer). The engine is the one place that knows about time: ``Pacer``
paces it to a clock ("Fix your timestep": accumulator, bounded catch-up,
interpolation factor).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from bikesim.loop.config import ConfigError
from bikesim.loop.events import Event, EventDetector  # noqa: F401  (Event: re-exported)
from bikesim.physics import core
from bikesim.physics.model import Model, State

HOLD_TIME_CONSTANT = 0.1   # s: a steer caught for angle mode comes to rest


@dataclass
class Batch:
    """Consecutive steps: times (n), states at each step's start (n x
    N_STATE), their inputs (n x N_INPUT); the outputs (m x N_OUT) of the
    steps output_steps (m indices into the n: every engine.output_every-th
    step, and the steps of events), which cost more than a step and are
    computed only where they are used."""
    times: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    outputs: np.ndarray
    events: list
    extras: dict = field(default_factory=dict)   # a rider's logged values (n each)
    output_steps: np.ndarray = None

    def __post_init__(self):
        if self.output_steps is None:             # outputs of every step
            self.output_steps = np.arange(len(self.times))

    def output_at(self, k) -> np.ndarray:
        """The outputs of step k, or of the latest step before it that has
        them."""
        j = max(0, int(np.searchsorted(self.output_steps, k, side="right")) - 1)
        return self.outputs[j]


class Listener:
    """Receives what the engine publishes. Override what you need."""

    def on_batch(self, batch: Batch) -> None:
        pass

    def on_event(self, event: Event) -> None:
        pass

    def close(self) -> None:
        pass


class Follower:
    """A critically damped second-order follower: a commanded angle that
    moves toward its target with continuous rate and acceleration, as an
    imposed (rheonomic) coordinate needs. ``x`` = [angle, rate, accel]."""

    def __init__(self, omega, x0=0.0, rate0=0.0):
        self.omega = omega
        self.x = np.array([x0, rate0, 0.0])

    def step(self, target, dt):
        w = self.omega
        acc = w * w * (target - self.x[0]) - 2 * w * self.x[1]
        self.x[2] = acc
        self.x[1] += acc * dt
        self.x[0] += self.x[1] * dt
        return self.x


class ZeroSource:
    """No rider input: hands free (optionally a push)."""

    def __init__(self, push=0.0, push_at=0.0, push_duration=0.0):
        self.push, self.push_at = push, push_at
        self.push_end = push_at + push_duration
        self.duration = None
        self.provides = {"lateral_force"}

    def inputs(self, t0, dt, n, steer_mode=0.0, speed_mode=0.0):
        u = np.zeros((n, core.N_INPUT))
        t = t0 + dt * np.arange(n)
        u[:, core.IN_LATERAL_FORCE] = np.where(
            (t >= self.push_at) & (t < self.push_end), self.push, 0.0)
        u[:, core.IN_STEER_MODE] = steer_mode
        u[:, core.IN_SPEED_MODE] = speed_mode
        return u


class Pacer:
    """Fixed physics step against a monotonic clock.

    frame() says how many steps to run now: real time since the last frame,
    times time_scale, is added to an accumulator and whole steps are taken
    from it. A late frame catches up, but at most max_catch_up of simulated
    time per frame; beyond that the real time is dropped and counted in
    dropped_time. alpha (0..1) is the fraction of a step left over, for the
    renderer to interpolate between the last two states."""

    def __init__(self, dt, clock=time.monotonic, time_scale=1.0,
                 max_catch_up=0.25):
        self.dt = dt
        self.clock = clock
        self.time_scale = time_scale
        self.max_steps = max(1, int(max_catch_up / dt))
        self.accumulator = 0.0
        self.dropped_time = 0.0
        self.paused = False
        self._last = None

    def set_time_scale(self, scale):
        if not 0.1 <= scale <= 10.0:
            raise ValueError(f"time scale {scale}: expected 0.1 to 10")
        self.time_scale = scale

    def frame(self) -> int:
        now = self.clock()
        if self._last is None or self.paused:
            self._last = now
            return 0
        self.accumulator += (now - self._last) * self.time_scale
        self._last = now
        steps = int(self.accumulator / self.dt + 1e-9)
        if steps > self.max_steps:
            self.dropped_time += (steps - self.max_steps) * self.dt
            self.accumulator -= (steps - self.max_steps) * self.dt
            steps = self.max_steps
        self.accumulator = max(0.0, self.accumulator - steps * self.dt)
        return steps

    @property
    def alpha(self) -> float:
        return min(1.0, self.accumulator / self.dt)


@dataclass
class RunResult:
    steps: int
    sim_time: float
    wall_time: float
    events: list
    stopped: str | None        # why the run ended early, None if it did not
    dropped_time: float = 0.0


def output_cadence(cfg) -> int:
    """Steps between outputs: the log's rows and the event checks
    (events.check_rate: a lift-off or skid is caught within 1/check_rate s)
    both fall on them."""
    rate = cfg["physics"]["rate"]
    log_every = max(1, int(round(rate / cfg["log"]["rate"])))
    check_every = max(1, int(round(rate / cfg["events"]["check_rate"])))
    return math.gcd(log_every, check_every)


class Engine:
    """Steps a Model from an input source, publishing to listeners.

    Parameters
    ----------
    model : Model
        The bicycle's constants (``engine.model`` may be swapped for a new
        bicycle; ``reset()`` then starts the ride on it).
    cfg : dict
        The configuration (``bikesim.loop.config.load``): physics.rate (Hz)
        sets the step dt = 1 / rate (s), initial.* the initial state (m,
        rad, m/s, rad/s), modes.*, events.*, log.rate and run.*.
    source
        The input source: ``inputs(t0, dt, n, steer_mode, speed_mode)``
        gives n input rows (N_INPUT, SI units) from time t0 (s);
        ``duration`` (s or None), and where it has them ``targets(t0, dt,
        n)`` for the rider and ``reset_steps(dt)`` for scheduled resets.
    listeners : sequence of Listener
        Receive each Batch and Event.
    rider : optional
        A controller between the source and the model (bikesim.rider's
        Rider, or anything with its ``simulate(model, state, inputs, dt,
        targets, output_every, phase, data=...)``, ``reset()``,
        ``finished`` and ``extras``).

    Attributes
    ----------
    state : State
        The state the next step starts from; setting it starts the run
        afresh from there.
    data : RunData
        The run's data (integrator history) the engine steps with.
    t : float
        Simulated time (s): steps * dt.
    steps : int
    events : list of Event

    Raises
    ------
    ConfigError
        When physics.rate is too low for the steer stop.
    """

    def __init__(self, model: Model, cfg: dict, source, listeners=(), rider=None):
        self.model = model
        self.cfg = cfg
        self.source = source
        self.rider = rider
        self.finished = False            # the rider reached the end of its path
        self.output_every = output_cadence(cfg)
        self.listeners = list(listeners)
        self.dt = 1.0 / cfg["physics"]["rate"]
        try:
            model.check_step(self.dt)
        except ValueError as e:
            raise ConfigError(f"physics.rate = {cfg['physics']['rate']:g} Hz: {e}") from None
        self.t = 0.0
        self.steps = 0
        self.paused = False
        self.stopped: str | None = None
        self.events: list[Event] = []
        self._steer_override = None     # None: the source decides
        self._speed_override = None
        self._hold = None               # (t0, steer0, rate0) while holding
        self._held_speed = None
        self.detector = EventDetector()   # falls, lift-off, skids across batches
        self._last_reset = None         # the step a scheduled reset was done at
        self.pacer: Pacer | None = None   # while a paced run goes on
        self.data = model.new_data()    # the run's history between steps (the terrain's on a surface)
        self._state = self._initial_state()

    @property
    def state(self) -> State:
        """The state the next step starts from."""
        return self._state

    @state.setter
    def state(self, state: State) -> None:
        """A state set from outside a step: the run starts afresh from it."""
        self._state = state
        self.data.reset()

    # --- state
    def _initial_state(self) -> State:
        c = self.cfg["initial"]
        return self.model.state(
            speed=c["speed"], lean=c["lean"], steer=c["steer"],
            yaw=c["heading"], x=c["x"], y=c["y"], lean_rate=c["lean_rate"],
            steer_rate=c["steer_rate"])

    def reset(self):
        """Back to the initial condition (also after a stop); time goes on."""
        self.stopped = None
        self.finished = False
        self.state = self._initial_state()
        if self.rider is not None:
            self.rider.reset()
        self._hold = None
        self._held_speed = None
        self.detector.clear()
        self._emit(Event(self.t, "reset", "back to the initial condition"))

    # --- controls
    def pause(self):
        self.paused = True

    def resume(self):
        self.paused = False

    def set_time_scale(self, scale: float):
        """Slow motion (0.1) to fast (10) for paced runs."""
        if not 0.1 <= scale <= 10.0:
            raise ValueError(f"time scale {scale}: expected 0.1 to 10")
        self.cfg["run"]["time_scale"] = scale
        if self.pacer is not None:
            self.pacer.set_time_scale(scale)

    def single_step(self):
        """One physics step, also while paused."""
        return self.advance(1, force=True)

    def switch_steer_mode(self, mode: str):
        """"angle": the steer is caught where it is and brought to rest
        smoothly (no jump in angle or rate) unless the source commands an
        angle; "torque": the steer is freed as it is."""
        if mode not in ("torque", "angle"):
            raise ValueError(f"steer mode {mode!r}: expected torque or angle")
        self._steer_override = mode
        self._hold = ((self.t, self.state.steer, self.state.steer_rate)
                      if mode == "angle" else None)

    def switch_speed_mode(self, mode: str):
        """"imposed": hold the current speed; "free": let it go."""
        if mode not in ("free", "imposed"):
            raise ValueError(f"speed mode {mode!r}: expected free or imposed")
        self._speed_override = mode
        self._held_speed = (self.state.rear_wheel_rate * self.model.rR
                            if mode == "imposed" else None)

    @property
    def steer_mode(self):
        return self._steer_override or self.cfg["modes"]["steer"]

    # --- the rider stage: controls applied on the source's inputs
    def _inputs(self, n):
        modes = self.cfg["modes"]
        u = self.source.inputs(self.t, self.dt, n,
                               1.0 if modes["steer"] == "angle" else 0.0,
                               1.0 if modes["speed"] == "imposed" else 0.0)
        if self._steer_override == "torque":
            u[:, core.IN_STEER_MODE] = 0.0
        elif self._steer_override == "angle":
            from_source = u[:, core.IN_STEER_MODE] > 0.5
            u[:, core.IN_STEER_MODE] = 1.0
            if self._hold is not None:
                t0, d0, r0 = self._hold
                tau = HOLD_TIME_CONSTANT
                s = (self.t + self.dt * np.arange(n) - t0)
                e = np.exp(-s / tau)
                hold = ~from_source
                u[hold, core.IN_STEER_ANGLE] = (d0 + r0 * tau * (1 - e))[hold]
                u[hold, core.IN_STEER_RATE] = (r0 * e)[hold]
                u[hold, core.IN_STEER_ACCEL] = (-r0 / tau * e)[hold]
        # imposed speed with nothing commanding it: hold the initial speed
        # (a trace without a speed column, hands-free riding)
        if "speed" not in getattr(self.source, "provides", set()) and \
                self._speed_override is None:
            u[:, core.IN_SPEED] = np.where(u[:, core.IN_SPEED_MODE] > 0.5,
                                           self.cfg["initial"]["speed"],
                                           u[:, core.IN_SPEED])
        if self._speed_override == "free":
            u[:, core.IN_SPEED_MODE] = 0.0
        elif self._speed_override == "imposed":
            u[:, core.IN_SPEED_MODE] = 1.0
            u[:, core.IN_SPEED] = self._held_speed
            u[:, core.IN_SPEED_RATE] = 0.0
        return u

    # --- stepping
    def advance(self, n: int, force=False) -> list:
        """Run up to n physics steps (fewer if the run stops); returns the
        events found."""
        self._due_resets()
        if self.stopped or n <= 0 or (self.paused and not force):
            return []
        found = []
        while n > 0 and not self.stopped and not self.finished:
            n_now = n
            upcoming = self._next_reset()
            if upcoming is not None and upcoming > self.steps:
                n_now = min(n, upcoming - self.steps)     # a reset falls in here
            found += self._advance(n_now)
            n -= n_now
            self._due_resets()
        return found

    def _next_reset(self):
        """The step of the source's next scheduled reset (a recorded ride's
        R presses: ``source.reset_steps(dt)``), or None."""
        fn = getattr(self.source, "reset_steps", None)
        if fn is None:
            return None
        steps = fn(self.dt)
        k = int(np.searchsorted(steps, self.steps, side="left"))
        return int(steps[k]) if k < len(steps) else None

    def _due_resets(self):
        if self._next_reset() == self.steps and self._last_reset != self.steps:
            self._last_reset = self.steps
            self.reset()

    def _advance(self, n: int) -> list:
        found = []
        while n > 0 and not self.stopped and not self.finished:
            u, targets, every, phase = self.chunk_inputs(n)
            extras = {}
            if self.rider is None:
                states, outs, done = self.model.simulate(self.state, u, self.dt,
                                                         every, phase, data=self.data)
            else:
                states, outs, done, extras = self.rider.simulate(
                    self.model, self.state, u, self.dt, targets, every, phase,
                    data=self.data)
            keep, halt = self.take_chunk(u, states, outs, done, extras, found)
            n -= keep
            if halt:
                break
        return found

    def chunk_inputs(self, n: int):
        """What the next n steps are stepped with: (inputs (n x N_INPUT),
        the rider's targets (n x 4) or None, output cadence, phase).
        ``take_chunk`` takes what they gave; ``bikesim.rider.lockstep``
        steps many engines' chunks at once between the two."""
        u = self._inputs(n)
        targets = getattr(self.source, "targets", None)
        every = self.output_every
        return (u, targets(self.t, self.dt, n) if targets else None, every,
                self.steps % every)

    def take_chunk(self, u, states, outs, done, extras, found):
        """A stepped chunk (as ``Model.simulate`` or the rider's
        ``simulate`` returned it on ``chunk_inputs``' rows, the engine's
        data carried on): its events found (appended to found) and
        published with its batch, time moved on, the run stopped, reset or
        left going on. Returns (steps kept, whether the caller should stop
        stepping this call)."""
        if self.rider is not None and self.rider.finished:
            self.finished = True
        every = self.output_every
        phase = self.steps % every
        rows = np.arange((-phase) % every, done, every)
        events, keep, stop, rows = self.detector.detect(
            self.model, self.cfg["events"], self.t, self.steps, self.dt, states, outs,
            done, u, rows, self.finished)
        for e in events:           # first, so a batch's rows see them
            self._emit(e)
            found.append(e)
        if keep > 0:
            times = self.dt * (self.steps + np.arange(keep))
            batch = Batch(times, states[:keep], u[:keep], outs[rows], events,
                          {k: v[:keep] for k, v in extras.items()}, rows)
            for listener in self.listeners:
                listener.on_batch(batch)
        self.steps += keep
        # step count times step, not a running sum: the same times
        # however the steps were cut into batches (a replay's are not
        # the ride's frames)
        self.t = self.steps * self.dt
        if stop == "fall" and self.cfg["events"]["on_fall"] == "reset":
            self.reset()
            return keep, keep == 0
        if stop is not None:
            self.stopped = stop
            # the last state reached (after the fallen step, or at the
            # start of the step that could not be solved)
            if np.all(np.isfinite(states[keep])):
                self.state = State(states[keep].copy(), self.t)
            else:
                self.data.reset()
        else:
            # the state the last step left: the run goes on from it
            self._state = State(states[keep].copy(), self.t)
        return keep, False

    def _emit(self, event):
        self.events.append(event)
        for listener in self.listeners:
            listener.on_event(event)

    # --- running
    def run(self, duration=None, realtime=None, clock=time.monotonic,
            sleep=time.sleep, progress=None, chunk=1.0) -> RunResult:
        """Run for duration seconds of simulated time (default: the source's
        duration), as fast as possible or paced to the clock."""
        if duration is None:
            duration = self.source.duration
        if duration is None:
            raise ValueError("a run needs a duration")
        realtime = (self.cfg["run"]["realtime"] if realtime is None
                    else realtime)
        total = int(round(duration / self.dt))
        wall0 = clock()
        pacer = None
        if realtime:
            pacer = self.pacer = Pacer(self.dt, clock,
                                       self.cfg["run"]["time_scale"],
                                       self.cfg["run"]["max_catch_up"])
            pacer.frame()
        per_chunk = max(1, int(round(chunk / self.dt)))
        target = self.steps + total
        while self.steps < target and not self.finished and (
                not self.stopped or self._next_reset() == self.steps):
            if pacer is None:
                self.advance(min(per_chunk, target - self.steps))
            else:
                sleep(0.005)
                self.advance(min(pacer.frame(), target - self.steps))
            if progress is not None:
                progress.update(self.steps * self.dt, total * self.dt,
                                clock() - wall0)
        dropped = pacer.dropped_time if pacer else 0.0
        self.pacer = None
        return RunResult(self.steps, self.steps * self.dt, clock() - wall0,
                         list(self.events), self.stopped, dropped)

    def close(self):
        for listener in self.listeners:
            listener.close()
