"""A rider: one of the controllers, with its gains, limits, targets and
human-like options, plugged into the engine between the input source and
the model step (``Engine(..., rider=Rider(...))``).

The engine calls ``simulate(model, state, inputs, dt, targets)`` in place of
the model's own; it runs the compiled loop of ``bikesim.rider.kernel``. What
the rider gives adds to what the source gives (a person's steer torque on
top of the balance controller's: an assist); a speed it holds sets the
drive and brake torques. ``extras`` name the quantities it logs.
"""

from __future__ import annotations

import math

import numpy as np

from bikesim.errors import InputError
from bikesim.physics.resistance import static_normal_forces
from bikesim.rider import kernel as K
from bikesim.rider.design import DesignError, Tuning, design

MODES = {"balance": K.BALANCE, "heading": K.HEADING, "path": K.PATH}
TARGET_NAMES = ("target_heading", "target_lean", "target_speed", "target_yaw_rate")


class RiderError(InputError):
    """A rider that cannot ride as asked: the message says why."""


class Rider:
    """A controller that rides the bicycle: balances it, holds a heading or
    follows a path, and holds a speed, through steer, drive and brake
    torques, with a reaction delay and a neuromuscular lag like a person's.

    The engine steps the model through :meth:`simulate` in place of the
    model's own; what the rider applies adds to what the input source gives.

    Parameters
    ----------
    model : bikesim.physics.model.Model
        The bicycle the gains are designed for (see :meth:`retune`).
    mode : {"balance", "heading", "path"}
        ``balance``: keep the bicycle up and let it go where it goes;
        ``heading``: steer to a heading (or to the heading, lean or yaw-rate
        targets the source commands); ``path``: follow ``path``.
    tuning : bikesim.rider.design.Tuning, optional
        Weights, limits and human-like options (default ``Tuning()``).
    path : bikesim.world.path.Path, optional
        The path to follow; required (and only used) in ``path`` mode.
    speed : float or None, optional
        The forward speed to hold, m/s, with the drive and brake torques;
        None holds none (the source's or the free speed).
    heading : float or None, optional
        The heading to hold when no target comes, rad (the yaw angle:
        positive turned right of the x axis); None: the heading at the first step.
    keep_design : bool, optional
        Look for the gains in the in-memory and on-disk caches and add them
        there (``design.design``'s ``keep``).

    Attributes
    ----------
    extras : tuple of str
        The quantities it logs beside the state, each step:
        ``path_error`` (m, positive right of the path) and ``path_progress``
        (m along it) on a path; ``target_lean`` (rad) and ``target_speed``
        (m/s) always.
    finished : bool
        A path rider has reached the end of an open path.
    gains : bikesim.rider.design.Gains
        The gain tables in use.

    Raises
    ------
    RiderError
        An unknown mode, a path mode without a path, or gains that cannot
        be designed for this bicycle.
    """

    def __init__(self, model, mode: str, tuning: Tuning | None = None, path=None,
                 speed: float | None = None, heading: float | None = None,
                 keep_design: bool = True):
        if mode not in MODES:
            raise RiderError(f"rider {mode!r}: expected one of {', '.join(MODES)}")
        if mode == "path" and path is None:
            raise RiderError("the path rider needs a path (--path FILE)")
        self.mode = mode
        self.tuning = tuning or Tuning()
        self.path = path if mode == "path" else None
        self.speed = speed
        self.heading = heading
        self.keep_design = keep_design
        self.finished = False
        self.extras = (("path_error", "path_progress") if self.path is not None else ()) \
            + ("target_lean", "target_speed")
        self._columns = [{"path_error": K.X_PATH_ERROR, "path_progress": K.X_PATH_PROGRESS,
                          "target_lean": K.X_TARGET_LEAN,
                          "target_speed": K.X_TARGET_SPEED}[n] for n in self.extras]
        self.retune(model)
        self.reset()

    # --- gains and parameters
    def retune(self, model):
        """(Re)design the gains for this model (a parameter changed).

        Parameters
        ----------
        model : bikesim.physics.model.Model
            The bicycle with its new parameters.

        Raises
        ------
        RiderError
            No stabilising gains for this bicycle (the message says why).
        """
        t = self.tuning
        try:
            g = self.gains = design(model, t, path=self.path is not None,
                                    keep=self.keep_design)
        except DesignError as e:
            raise RiderError(str(e)) from None
        w, c, lam, grav, rR = g.bicycle
        rp = np.zeros(K.N_P)
        rp[K.P_MODE] = MODES[self.mode]
        rp[K.P_TC] = 1.0 / t.control_rate
        rp[K.P_RR], rp[K.P_W], rp[K.P_C] = rR, w, c
        rp[K.P_COSLAM], rp[K.P_G] = math.cos(lam), grav
        rp[K.P_V0], rp[K.P_DV], rp[K.P_NS] = g.speeds[0], t.speed_step, len(g.speeds)
        rp[K.P_MAX_TORQUE], rp[K.P_MAX_LEAN] = t.max_steer_torque, t.max_lean
        rp[K.P_HEADING_GAIN], rp[K.P_MAX_LAT] = t.heading_gain, t.max_lateral_accel
        rp[K.P_MAX_YAW_RATE] = t.max_yaw_rate
        rp[K.P_KP_SPEED], rp[K.P_KI_SPEED] = t.speed_gain, t.speed_integral_gain
        rp[K.P_MAX_STEER] = t.max_steer
        rp[K.P_HEADING_DAMPING] = t.heading_damping
        rp[K.P_SPEED_LEAN] = t.speed_gain_lean
        b = model.params.bicycle
        rp[K.P_INERTIA] = (b.mR + b.mB + b.mH + b.mF + b.IRyy / b.rR ** 2
                           + b.IFyy / b.rF ** 2) * b.rR     # kg m: torque per acceleration
        rp[K.P_MAX_DRIVE], rp[K.P_MAX_BRAKE] = t.max_drive_torque, t.max_brake_torque
        # the resistances the speed hold feeds forward: 0.5 rho CdA (kg/m)
        # and the rolling resistance's force at the static loads (N)
        res = model.params.resistance
        rear_load, front_load = static_normal_forces(b)
        rp[K.P_DRAG] = 0.5 * model.params.air_density * res.CdA
        rp[K.P_ROLLING] = res.Crr_rear * rear_load + res.Crr_front * front_load
        # the weight whose component along a grade the speed hold feeds forward (N)
        rp[K.P_WEIGHT] = rear_load + front_load
        rp[K.P_FRONT_SHARE] = t.front_brake_share
        rp[K.P_SPEED] = np.nan if self.speed is None else self.speed
        rp[K.P_HEADING] = np.nan if self.heading is None else self.heading
        rp[K.P_LAG] = t.neuromuscular_lag
        rp[K.P_DELAY] = int(round(t.reaction_delay * t.control_rate))
        if self.path is not None:
            from bikesim.world.path import DS
            p = self.path
            rp[K.P_CLOSED], rp[K.P_LENGTH] = float(p.closed), p.length
            rp[K.P_DS], rp[K.P_N_PATH] = DS, len(p.s)
            self._path_arrays = (p.x, p.y, p.heading, p.curvature)
        else:
            z = np.zeros(1)
            rp[K.P_DS], rp[K.P_N_PATH], rp[K.P_LENGTH] = 1.0, 1, 1.0
            self._path_arrays = (z, z, z, z)
        self.rp = rp
        self.ring = np.zeros((int(rp[K.P_DELAY]) + 1, 3))

    def reset(self):
        """Forget integrators, delays and progress (the engine's reset)."""
        self.rs = np.zeros(K.N_S)
        self.rs[K.S_TARGET_SPEED] = np.nan
        self.ring[:] = 0.0
        self.finished = False
        self._started = False

    def _start(self, state, dt):
        """At the first step: the control period in steps, the heading to
        hold, where on the path the bicycle is."""
        self.rp[K.P_EVERY] = max(1, int(round(1.0 / (self.tuning.control_rate * dt))))
        if self.heading is None:
            self.rp[K.P_HEADING] = state.yaw
        if self.path is not None:
            s, _ = self.path.nearest(state.x, state.y)
            self.rs[K.S_INDEX] = min(max(int(s / self.rp[K.P_DS]), 0),
                                     len(self.path.s) - 1)
        self._started = True

    # --- the engine's side
    def simulate(self, model, state, inputs, dt, targets=None, output_every=1, phase=0,
                 data=None):
        """Run ``len(inputs)`` steps with the rider in the loop.

        Parameters
        ----------
        model : bikesim.physics.model.Model
            The bicycle (the one the gains were designed for).
        state : bikesim.physics.model.State
            The state at the start; its time ``t`` (s) moves on.
        inputs : numpy.ndarray, shape (n, N_IN)
            The source's inputs per step (rows of ``Inputs.as_array()``, SI:
            N m, N, m/s); changed in place to what was applied (the
            rider's torques added).
        dt : float
            Step, s.
        targets : numpy.ndarray, shape (n, 4), optional
            Per step: target heading (rad), lean (rad), speed (m/s) and yaw
            rate (rad/s), NaN where none is commanded (``TARGET_NAMES``).
        output_every : int, optional
            Outputs at every ``output_every``-th step only (NaN elsewhere).
        phase : int, optional
            Steps already counted towards ``output_every``.
        data : bikesim.physics.model.RunData, optional
            The run's data, as for ``Model.simulate`` (None: a fresh run).

        Returns
        -------
        states : numpy.ndarray, shape (n + 1, N_STATE)
            The state at the start of each step, and the final one.
        outputs : numpy.ndarray, shape (n, N_OUT)
            As ``Model.simulate``'s.
        completed : int
            Steps completed (< n if a step failed).
        extras : dict of str to numpy.ndarray, shape (n,)
            The quantities named in ``extras`` (units there).
        """
        self.begin(state, dt)
        n = inputs.shape[0]
        targets = self.targets_or_none(targets, n)
        extras = np.zeros((n, K.N_EXTRAS))
        loop = K.simulate_ridden
        if getattr(model, "on_terrain", False):      # compiled on a terrain ride only
            from bikesim.rider.terrain_kernel import simulate_ridden_terrain as loop
        states, outs, done = model.simulate_with(
            loop, state, inputs, dt, targets, *self.loop_arrays(), extras,
            output_every=output_every, phase=phase, data=data)
        return states, outs, done, self.logged(extras)

    # --- the pieces of simulate, for a loop of one's own (bikesim.rider.lockstep)
    def begin(self, state, dt):
        """Before a stepping loop: at the run's first step, what depends on
        the step and the state it starts from (``_start``)."""
        if not self._started:
            self._start(state, dt)

    @staticmethod
    def targets_or_none(targets, n):
        """The loop's targets (n x N_TARGETS, NaN: none) of the source's."""
        if targets is None:
            return np.full((n, K.N_TARGETS), np.nan)
        return np.ascontiguousarray(targets, dtype=np.float64)

    def loop_arrays(self):
        """The rider's arguments of the compiled loop after the targets and
        before the extras: rp, rs, ring, the gain tables and the path's
        arrays (rs and ring change in place as it rides)."""
        g = self.gains
        return (self.rp, self.rs, self.ring, g.balance, g.kmax, g.turns, g.path, g.preview,
                *self._path_arrays)

    def logged(self, extras):
        """After a stepping loop on loop_arrays(): the extras (n x N_EXTRAS)
        it filled, by name (``extras``); ``finished`` taken from it."""
        self.finished = bool(self.rs[K.S_FINISHED])
        return {name: extras[:, col] for name, col in zip(self.extras, self._columns)}

    @property
    def steer_torque(self) -> float:
        """The steer torque it applies now, N m (positive turns the handlebar
        right, as a positive steer angle)."""
        return float(self.rs[K.S_APPLIED])


def targets_of(source, t0, dt, n):
    """The targets a source commands for n steps.

    Parameters
    ----------
    source : object
        An input source; one with a ``targets(t0, dt, n)`` method commands
        targets (a trace with target columns, the window's keys).
    t0 : float
        Time of the first step, s.
    dt : float
        Step, s.
    n : int
        Steps.

    Returns
    -------
    numpy.ndarray of shape (n, 4), or None
        Target heading (rad), lean (rad), speed (m/s) and yaw rate (rad/s)
        per step, NaN where none; None when the source commands none.
    """
    fn = getattr(source, "targets", None)
    return fn(t0, dt, n) if fn is not None else None


def from_config(model, cfg, mode, path=None, speed=None):
    """A rider from the configuration's ``[rider]`` section.

    Parameters
    ----------
    model : bikesim.physics.model.Model
        The bicycle.
    cfg : dict
        The whole configuration (``bikesim.loop.config.load``).
    mode : {"balance", "heading", "path"}
        As :class:`Rider`'s.
    path : bikesim.world.path.Path, optional
        The path, in ``path`` mode.
    speed : float or None, optional
        The speed to hold, m/s; None holds the configured
        ``rider.target_speed`` (``"initial"``: ``initial.speed``; ``"none"``:
        no speed held).

    Returns
    -------
    Rider
    """
    speed = held_speed(cfg) if speed is None else speed
    return Rider(model, mode, Tuning.from_config(cfg["rider"]), path, speed)


def held_speed(cfg):
    """The speed a rider holds by the configuration's ``rider.target_speed``
    (m/s; ``"initial"``: ``initial.speed``), or None (``"none"``)."""
    aim = cfg["rider"]["target_speed"]
    return cfg["initial"]["speed"] if aim == "initial" else (
        None if aim == "none" else float(aim))


ASSISTS = ("off", "balance", "heading")
# an assist is a machine, not a person: no delay, and gentler than the
# stiff default balance (r_torque 0.1) so that the rider's own torque still
# turns the bicycle (balance) and turns are smooth (heading)
ASSIST_R_TORQUE = 1.0


def assist(model, cfg, name):
    """The controller an assist puts in the loop.

    ``balance`` keeps the bicycle up while the rider's torque adds to it;
    ``heading`` steers to the heading the keys or stick command. Gains from
    the ``[rider]`` section, but with ``r_torque = ASSIST_R_TORQUE``, no
    reaction delay or lag, and no speed held (the rider pedals and brakes).

    Parameters
    ----------
    model : bikesim.physics.model.Model
        The bicycle.
    cfg : dict
        The whole configuration.
    name : {"off", "balance", "heading"}
        The assist (``ASSISTS``).

    Returns
    -------
    Rider or None
        None for ``"off"``.

    Raises
    ------
    RiderError
        An unknown assist name.
    """
    if name not in ASSISTS:
        raise RiderError(f"assist {name!r}: expected one of {', '.join(ASSISTS)}")
    if name == "off":
        return None
    import dataclasses
    tuning = dataclasses.replace(Tuning.from_config(cfg["rider"]), r_torque=ASSIST_R_TORQUE,
                                 reaction_delay=0.0, neuromuscular_lag=0.0)
    return Rider(model, name, tuning, speed=None)

