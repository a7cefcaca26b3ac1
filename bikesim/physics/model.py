"""The bicycle model: constants (``Model``) apart from a run's data
(``RunData``, beside the ``State`` and ``Inputs`` of ``state``), and one step
function acting on them (MuJoCo's ``MjModel`` and ``MjData``).

Units SI; conventions in ``bikesim/physics/derive.py`` (ground axes x forward, y
right, z down as Meijaard et al. 2007; lean, steer, yaw positive to the
right; wheel angles positive rolling forward).

Input modes (switchable between any two steps):

* steer **torque** (``steer_mode="torque"``): the steer is free and
  ``steer_torque`` acts on it; steer **angle** (``"angle"``): the steer follows
  ``steer_angle`` / ``steer_rate`` / ``steer_accel`` (rheonomic) and the
  outputs report the steer torque that needs (``steer_torque`` is ignored).
* speed **free** (``speed_mode="free"``): ``drive_torque`` and the brakes act on
  the wheels; speed **imposed** (``"imposed"``): the rear wheel turns at
  ``speed / rR`` relative to the rear frame (rate of change ``speed_rate``),
  and the outputs report the drive torque that needs (drive torque and rear
  brake are ignored; the front brake still acts).
* the upper-body lean (``upper_lean`` with rate and acceleration) is always
  imposed; zero by default.

Inputs are sampled once per step: each step uses the values given for its
start (an imposed coordinate's angle, rate and acceleration at that instant).
Imposed coordinates take their commanded values at the start of each step:
to switch mode without a jump, command the current value (``Inputs.holding``).
"""

from __future__ import annotations

import math

import numpy as np

from bikesim.physics import core
from bikesim.physics.parameters import ModelParameters, ParameterError
from bikesim.physics.state import (OUTPUT_NAMES, OUTPUT_UNITS, SPEED_MODES,  # noqa: F401
                                   STATE_NAMES, STATE_UNITS, STEER_MODES, Inputs,
                                   State, outputs_dict)
from bikesim._data.generated_eom.whipple import reduced

STATUS_TEXT = {
    core.STATUS_OK: "ok",
    core.STATUS_NEWTON_FAILED: "the contact constraints could not be solved "
                               "(Newton did not converge, or the step crossed "
                               "a singular configuration)",
    core.STATUS_SINGULAR: "singular constraint or mass matrix",
    core.STATUS_NOT_FINITE: "the state became NaN or infinite",
}


class SolveError(RuntimeError):
    """A step whose constraint solve failed or produced non-finite values."""


class RunData:
    """What one run carries from one step to the next: MuJoCo's ``MjData``
    beside the ``Model``'s ``MjModel``.

    A run (an engine, a batch lane, an environment) owns one and passes it
    to ``Model.step``, ``Model.simulate`` and ``Model.simulate_with``. It
    holds the compiled kernel's scratch (``core.new_work()``) and the
    history a step leaves for the next: the multistep (AB4) integrator's
    past derivatives and the inputs they were taken under, the sines and
    cosines of the state the last step left, and whether that state is
    the one to be stepped on. The name says what it is, the data of a run,
    and not a second state: the state itself stays the caller's ``State``.

    The data knows whether the run goes on: after a step, the next step
    continues from the state it left. Whoever changes the state outside a
    step (a reset, a state of their own) calls ``reset()``; so does a step
    that failed. The step size and the input modes need no reset: a change
    of either restarts the history inside the step, as the kernel always did.

    Made by ``RunData()`` or ``model.new_data()``, with no arguments: it
    belongs to no particular model's constants, so a run whose model is
    swapped (a new bicycle) keeps its data after a ``reset()``.

    Attributes
    ----------
    work : core.Work
        The kernel's scratch and history (layout ``H_*`` slots in
        ``work.history``), for a compiled stepping loop of one's own.
    continues : bool
        Whether the next step continues from the state the last one left.
    """

    __slots__ = ("work",)

    def __init__(self):
        self.work = core.new_work()

    def reset(self) -> None:
        """Forget the history: the next step starts afresh from whatever
        state it is given (its constraints solved, RK4 for AB4's start)."""
        core.reset_history(self.work)

    @property
    def continues(self) -> bool:
        """Does the next step continue from the state the last one left?"""
        return bool(self.work.history[core.H_CONTINUES] > 0.5)


class Model:
    """The bicycle's constants and the compiled step functions that act on
    them; immutable after construction.

    Parameters
    ----------
    params : ModelParameters, optional
        The bicycle, rider and steer stop (SI units: m, kg, kg m^2, rad);
        the Whipple-Carvallo benchmark bicycle by default.
    integrator : {"rk4", "ab4"}
        "rk4": classic Runge-Kutta, 4 right-hand sides per step; "ab4":
        4th-order Adams-Bashforth, 1 per step after an RK4 start (its
        history restarts when the step size, an input or the state outside
        of a step changes: see ``RunData``).

    Attributes
    ----------
    params : ModelParameters
    par : ndarray
        The parameters as the compiled kernel takes them (read-only).
    rR : float
        The rear wheel's radius (m).
    integrator : str

    Raises
    ------
    ParameterError
        When the front wheel cannot touch the ground at 0 and +-0.5 rad of
        lean (geometry outside what the contact constraints can solve).
    """

    # the largest |eigenvalue| * step each integrator takes with a margin
    # (RK4's stability interval reaches 2.8 on the real axis, AB4's 0.3)
    STIFF_STEP = {"rk4": 1.0, "ab4": 0.2}

    def __init__(self, params: ModelParameters | None = None,
                 integrator: str = "rk4"):
        if integrator not in core.INTEGRATORS:
            raise ValueError(f"integrator = {integrator!r}: expected one of "
                             f"{', '.join(core.INTEGRATORS)}")
        self.integrator = integrator
        self._method = core.INTEGRATORS[integrator]
        self.params = params if params is not None else ModelParameters()
        self.par = self.params.as_array()
        self.rR = self.params.bicycle.rR
        # Scratch for what evaluates without stepping (state(), outputs_at(),
        # evaluate()): each of them fills what it reads, so nothing passes
        # from one call to the next and no run's history is touched.
        self._scratch = core.new_work()
        self._check_geometry()
        self._stable_step = None   # longest_stable_step(), a constant worked out when first asked

    def new_data(self) -> RunData:
        """A fresh ``RunData`` for a run of this model."""
        return RunData()

    def _check_geometry(self):
        y = np.zeros(core.N_STATE)
        for lean in (0.0, 0.5, -0.5):
            y[core.LEAN] = lean
            if core.project(y, self.par, self._scratch) < 0:
                raise ParameterError(
                    "front wheel geometry (w, c, lambda, rF): the contact "
                    f"constraints have no solution at a lean of {lean} rad: "
                    "the front wheel cannot touch the ground")

    def longest_stable_step(self) -> float:
        """The longest step the integrator takes stably while the steer is
        in its stop (parameters.SteerStop).

        Returns
        -------
        float
            Seconds: the stop's spring and damper on the effective steer
            inertia there (every other speed free), whose rates sqrt(k / I)
            and c / I must stay within the integrator's stability region;
            inf without a stop.
        """
        if self._stable_step is None:
            self._stable_step = self._longest_stable_step()
        return self._stable_step

    def _longest_stable_step(self) -> float:
        stop = self.params.steer_stop
        if stop.stiffness == 0.0 and stop.damping == 0.0:
            return float("inf")
        inertias = []
        for steer in (stop.angle, 0.0):     # the stop may be past where Newton can go
            try:
                y = self.state(steer=steer).vector
            except SolveError:
                continue
            trig, red = np.zeros(12), np.zeros(24)
            core.fill_trig(y, trig)
            reduced(trig, np.zeros(4), np.zeros(core.N_LOADS), self.par, red)
            m = np.array([[red[0], red[1], red[2]], [red[1], red[4], red[5]],
                          [red[2], red[5], red[7]]])
            inertias.append(1.0 / np.linalg.inv(m)[1, 1])
            break
        inertia = inertias[0]
        rate = max(math.sqrt(stop.stiffness / inertia), stop.damping / inertia)
        return self.STIFF_STEP[self.integrator] / rate

    def check_step(self, dt: float) -> None:
        """Refuse a step too long for the steer stop.

        Parameters
        ----------
        dt : float
            The step (s).

        Raises
        ------
        ValueError
            If dt is longer than ``longest_stable_step()``. The engine
            refuses such a physics rate (a ride ends in the stop when it
            falls); step() and simulate() leave it to their caller (a
            short upright run never reaches the stop).
        """
        if dt > self.longest_stable_step():
            raise ValueError(
                f"a step of {dt * 1e3:g} ms is too long for the steer stop "
                f"(stiffness {self.params.steer_stop.stiffness:g} N m/rad, damping "
                f"{self.params.steer_stop.damping:g} N m s/rad) with {self.integrator}: "
                f"at most {self._stable_step * 1e3:.3g} ms, a physics rate of at least "
                f"{math.ceil(1.0 / self._stable_step):d} Hz (or a softer [steer_stop] "
                "in the bicycle file)")

    # --- states
    def state(self, speed=0.0, lean=0.0, steer=0.0, yaw=0.0, x=0.0, y=0.0,
              lean_rate=0.0, steer_rate=0.0, upper_lean=0.0,
              upper_lean_rate=0.0) -> State:
        """A consistent state: pitch and xi solved from lean and steer.

        Parameters
        ----------
        speed : float
            m/s; the rear wheel turns at speed / rR.
        lean, steer, yaw, upper_lean : float
            rad (yaw: the heading).
        x, y : float
            The rear contact's position on the ground (m).
        lean_rate, steer_rate, upper_lean_rate : float
            rad/s.

        Returns
        -------
        State
            At t = 0 s.

        Raises
        ------
        SolveError
            When the contact constraints have no solution there.
        """
        arr = np.zeros(core.N_STATE)
        arr[core.X], arr[core.Y], arr[core.YAW] = x, y, yaw
        arr[core.LEAN], arr[core.STEER] = lean, steer
        arr[core.LEAN_RATE], arr[core.STEER_RATE] = lean_rate, steer_rate
        arr[core.REAR_WHEEL_RATE] = speed / self.rR
        arr[core.UPPER_LEAN] = upper_lean
        arr[core.UPPER_LEAN_RATE] = upper_lean_rate
        if core.project(arr, self.par, self._scratch) < 0:
            raise SolveError(f"no contact solution for lean={lean}, "
                             f"steer={steer}")
        return State(arr)

    # --- stepping
    def step(self, state: State, inputs: Inputs | np.ndarray, dt: float,
             data: RunData | None = None) -> np.ndarray:
        """Advance the state by one step, in place.

        Parameters
        ----------
        state : State
            Changed in place (its t advances by dt).
        inputs : Inputs or ndarray
            The inputs for the step (an array as ``Inputs.as_array()``).
        dt : float
            The step (s).
        data : RunData, optional
            The run's data: the step continues its history and leaves
            its own. Without one the step is a run of its own (a fresh
            RunData: no history before it, none kept).

        Returns
        -------
        ndarray
            The outputs (N_OUT, OUTPUT_NAMES and OUTPUT_UNITS), which
            describe the state at the start of the step.

        Raises
        ------
        SolveError
            When the step failed (the data is then reset).
        """
        data = data if data is not None else RunData()
        u = inputs.as_array() if isinstance(inputs, Inputs) else inputs
        out = np.zeros(core.N_OUT)
        status = core.step(state.vector, u, self.par, dt, out, data.work,
                           self._method)
        if status != core.STATUS_OK:
            data.reset()
            raise SolveError(STATUS_TEXT[status])
        state.t += dt
        return out

    def simulate(self, state: State, inputs: np.ndarray, dt: float,
                 output_every: int = 1, phase: int = 0,
                 data: RunData | None = None):
        """Run len(inputs) steps in numba.

        Parameters
        ----------
        state : State
            Changed in place to the final state (t advances).
        inputs : ndarray
            n x N_INPUT, rows of ``Inputs.as_array()``, one per step.
        dt : float
            The step (s).
        output_every, phase : int
            Outputs only at the steps k where (phase + k) is a multiple of
            output_every (they cost more than the step: ask for them where
            they are used).
        data : RunData, optional
            The run's data, continued; without one a fresh run.

        Returns
        -------
        states : ndarray
            (n + 1) x N_STATE: states[k] at the start of step k,
            states[n] the final one.
        outputs : ndarray
            n x N_OUT, NaN where not asked for.
        completed : int
            Less than n if a step failed (its status is in
            outputs[completed, OUT_STATUS]; the data is then reset).
        """
        return self.simulate_with(core.simulate, state, inputs, dt,
                                  output_every=output_every, phase=phase, data=data)

    def simulate_with(self, loop, state: State, inputs: np.ndarray, dt: float,
                      *extra, output_every: int = 1, phase: int = 0,
                      data: RunData | None = None):
        """``simulate()`` through another compiled stepping loop: a
        controller in the loop (``bikesim.rider``).

        Parameters
        ----------
        loop : numba dispatcher
            Takes the same first arguments as ``core.simulate``,
            ``loop(y, inputs, par, dt, states, outs, work, method,
            output_every, phase, *extra)``, and returns the steps
            completed; it may change inputs in place.
        state, inputs, dt, output_every, phase, data
            As ``simulate()``.
        *extra
            The loop's own arguments.

        Returns
        -------
        (states, outputs, completed)
            As ``simulate()``.
        """
        data = data if data is not None else RunData()
        inputs = np.ascontiguousarray(inputs, dtype=np.float64)
        n = inputs.shape[0]
        states = np.full((n + 1, core.N_STATE), np.nan)
        outs = np.full((n, core.N_OUT), np.nan)
        done = loop(state.vector, inputs, self.par, dt, states, outs,
                    data.work, self._method, int(output_every), int(phase), *extra)
        if done < n:
            data.reset()
        state.t += done * dt
        return states, outs, done

    def outputs_at(self, vector: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        """The outputs of a state where no stepping loop computed them.

        Parameters
        ----------
        vector : ndarray
            A state vector (N_STATE), made consistent on a copy.
        inputs : ndarray
            An input row (N_INPUT).

        Returns
        -------
        ndarray
            N_OUT outputs, all NaN if the constraints have no solution.
            No run's data is touched.
        """
        y = np.array(vector, dtype=np.float64)
        out = np.full(core.N_OUT, np.nan)
        iterations = core.project(y, self.par, self._scratch)
        if iterations < 0:
            return out
        out[core.OUT_NEWTON_ITERATIONS] = iterations
        out[core.OUT_STATUS] = core.outputs_from_python(y, np.ascontiguousarray(inputs, float),
                                                        self.par, out, self._scratch)
        return out

    def evaluate(self, state: State, inputs: Inputs | None = None):
        """Derivatives at a state without stepping.

        Parameters
        ----------
        state : State
            Not changed (a copy is made consistent).
        inputs : Inputs, optional
            Zero inputs by default.

        Returns
        -------
        dy : ndarray
            The state's time derivative (N_STATE, units of STATE_UNITS / s).
        outputs : ndarray
            N_OUT outputs.
        w, w_dot : ndarray
            The 10 generalised speeds (generated SPEED_NAMES) and their
            rates.
        """
        dy, out = self._evaluate(state, inputs)
        return dy, out, self._scratch.w.copy(), self._scratch.wd.copy()

    def reduced_mass_matrix(self, state: State, inputs: Inputs | None = None) -> np.ndarray:
        """The mass matrix M4 of the reduced equations M4 w_i' = F4 + tau in
        the independent speeds (lean, steer, rear wheel, upper lean) at a
        state, 4 x 4 (kg m^2)."""
        self._evaluate(state, inputs)
        return self._scratch.M4.copy()

    def _evaluate(self, state, inputs):
        u = (inputs or Inputs()).as_array()
        dy = np.zeros(core.N_STATE)
        out = np.zeros(core.N_OUT)
        y = state.vector.copy()
        if core.project(y, self.par, self._scratch) < 0:
            raise SolveError(STATUS_TEXT[core.STATUS_NEWTON_FAILED])
        status = core.full_rhs(y, u, self.par, dy, out, True, self._scratch)
        if status != core.STATUS_OK:
            raise SolveError(STATUS_TEXT[status])
        return dy, out
