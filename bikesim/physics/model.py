"""The bicycle model: constants (``Model``) apart from data (``State``), and
one step function acting on both (MuJoCo's split).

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
from dataclasses import dataclass, fields, replace

import numpy as np

from bikesim.physics import core
from bikesim.physics.parameters import ModelParameters, ParameterError
from bikesim._data.generated_eom.whipple import reduced

STATE_NAMES = (
    "x", "y", "yaw", "lean", "pitch", "rear_wheel", "steer", "front_wheel",
    "xi", "lean_rate", "steer_rate", "rear_wheel_rate", "upper_lean",
    "upper_lean_rate")
STATE_UNITS = ("m", "m", "rad", "rad", "rad", "rad", "rad", "rad", "rad",
               "rad/s", "rad/s", "rad/s", "rad", "rad/s")
OUTPUT_NAMES = (
    "steer_torque", "drive_torque", "hip_torque",
    "rear_longitudinal_force", "rear_lateral_force", "rear_normal_force",
    "front_longitudinal_force", "front_lateral_force", "front_normal_force",
    "kinetic_energy", "potential_energy", "energy",
    "residual_height", "residual_lowest", "newton_iterations",
    "speed", "lateral_speed", "yaw_rate", "pitch_rate", "front_wheel_rate",
    "xi_rate", "lean_accel", "steer_accel", "rear_wheel_accel", "status")
OUTPUT_UNITS = (
    "N m", "N m", "N m", "N", "N", "N", "N", "N", "N", "J", "J", "J", "m",
    "m", "", "m/s", "m/s", "rad/s", "rad/s", "rad/s", "rad/s", "rad/s^2",
    "rad/s^2", "rad/s^2", "")
assert len(STATE_NAMES) == core.N_STATE and len(OUTPUT_NAMES) == core.N_OUT

STEER_MODES = {"torque": 0.0, "angle": 1.0}
SPEED_MODES = {"free": 0.0, "imposed": 1.0}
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


@dataclass(frozen=True)
class Inputs:
    """Everything the rider and the world apply during one step (SI units).

    Torques in N m, forces in N, angles in rad, speed in m/s. Brake torques
    are magnitudes (>= 0) that oppose the wheel's rotation relative to its
    frame (regularised below 0.5 rad/s so a braked wheel stops cleanly)."""
    steer_torque: float = 0.0       # about the steer axis, front vs rear frame
    handlebar_torque: float = 0.0   # hands on the bar about the rear frame's forward axis
    roll_torque: float = 0.0        # external, on the rear frame about the heading's forward axis
    lateral_force: float = 0.0      # external, horizontal, to the right, at the push point
    drive_torque: float = 0.0       # pedalling, rear wheel vs rear frame
    brake_front: float = 0.0
    brake_rear: float = 0.0
    steer_angle: float = 0.0
    steer_rate: float = 0.0
    steer_accel: float = 0.0
    speed: float = 0.0
    speed_rate: float = 0.0
    upper_lean: float = 0.0
    upper_lean_rate: float = 0.0
    upper_lean_accel: float = 0.0
    steer_mode: str = "torque"
    speed_mode: str = "free"

    def __post_init__(self):
        if self.steer_mode not in STEER_MODES:
            raise ValueError(f"steer_mode = {self.steer_mode!r}: expected one "
                             f"of {', '.join(STEER_MODES)}")
        if self.speed_mode not in SPEED_MODES:
            raise ValueError(f"speed_mode = {self.speed_mode!r}: expected one "
                             f"of {', '.join(SPEED_MODES)}")
        for f in fields(self):
            if f.name.endswith("_mode"):
                continue
            v = getattr(self, f.name)
            if not math.isfinite(v):
                raise ValueError(f"{f.name} = {v!r}: expected a finite number")
        if self.brake_front < 0 or self.brake_rear < 0:
            raise ValueError("brake torques are magnitudes: expected >= 0")

    def as_array(self) -> np.ndarray:
        u = np.zeros(core.N_INPUT)
        for f in fields(self):
            if f.name == "steer_mode":
                u[core.IN_STEER_MODE] = STEER_MODES[self.steer_mode]
            elif f.name == "speed_mode":
                u[core.IN_SPEED_MODE] = SPEED_MODES[self.speed_mode]
            else:
                u[getattr(core, "IN_" + f.name.upper())] = getattr(self, f.name)
        return u

    def holding(self, state: "State", model: "Model", steer_mode=None,
                speed_mode=None) -> "Inputs":
        """These inputs switched to the given modes, with every imposed
        coordinate commanded at the state's current value and rate (so that
        the switch causes no jump)."""
        changes = {}
        if steer_mode is not None:
            changes["steer_mode"] = steer_mode
        if speed_mode is not None:
            changes["speed_mode"] = speed_mode
        new = replace(self, **changes)
        if new.steer_mode == "angle":
            new = replace(new, steer_angle=state.steer,
                          steer_rate=state.steer_rate, steer_accel=0.0)
        if new.speed_mode == "imposed":
            new = replace(new, speed=state.rear_wheel_rate * model.rR,
                          speed_rate=0.0)
        return new


class State:
    """The model's data: a flat array (vector) with named views (see STATE_NAMES)."""

    __slots__ = ("vector", "t")

    def __init__(self, vector: np.ndarray, t: float = 0.0):
        self.vector = np.ascontiguousarray(vector, dtype=np.float64)
        self.t = t

    def copy(self) -> "State":
        return State(self.vector.copy(), self.t)

    def as_dict(self) -> dict:
        return dict(zip(STATE_NAMES, self.vector.tolist()))

    def __repr__(self):
        return "State(t={:.6g}, {})".format(self.t, ", ".join(
            f"{n}={v:.6g}" for n, v in self.as_dict().items()))


def _named(i):
    return property(lambda self: float(self.vector[i]),
                    lambda self, v: self.vector.__setitem__(i, v))


for _i, _n in enumerate(STATE_NAMES):
    setattr(State, _n, _named(_i))


class Model:
    """Immutable model constants plus compiled step functions."""

    def __init__(self, params: ModelParameters | None = None,
                 integrator: str = "rk4"):
        """integrator: "rk4" (classic Runge-Kutta, 4 RHS per step) or "ab4"
        (4th-order Adams-Bashforth, 1 RHS per step after an RK4 start;
        restarts by itself when the step size, an input mode or the state
        outside of step() changes)."""
        if integrator not in core.INTEGRATORS:
            raise ValueError(f"integrator = {integrator!r}: expected one of "
                             f"{', '.join(core.INTEGRATORS)}")
        self.integrator = integrator
        self._method = core.INTEGRATORS[integrator]
        self.params = params if params is not None else ModelParameters()
        self.par = self.params.as_array()
        self.rR = self.params.bicycle.rR
        self._work = core.make_work()
        self._last = None      # state vector after the last step()
        self._stable_step = None   # longest_stable_step(), once asked
        self._check_geometry()

    def _check_geometry(self):
        y = np.zeros(core.N_STATE)
        for lean in (0.0, 0.5, -0.5):
            y[core.LEAN] = lean
            if core.project(y, self.par, self._work) < 0:
                raise ParameterError(
                    "front wheel geometry (w, c, lambda, rF): the contact "
                    f"constraints have no solution at a lean of {lean} rad: "
                    "the front wheel cannot touch the ground")

    # the largest |eigenvalue| * step each integrator takes with a margin
    # (RK4's stability interval reaches 2.8 on the real axis, AB4's 0.3)
    STIFF_STEP = {"rk4": 1.0, "ab4": 0.2}

    def longest_stable_step(self) -> float:
        """The longest step (s) the integrator takes stably while the steer
        is in its stop (parameters.SteerStop): the stop's spring and damper
        on the effective steer inertia there (every other speed free), whose
        rates sqrt(k / I) and c / I must stay within the integrator's
        stability region. inf without a stop."""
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
            reduced(trig, np.zeros(4), np.zeros(6), self.par, red)
            m = np.array([[red[0], red[1], red[2]], [red[1], red[4], red[5]],
                          [red[2], red[5], red[7]]])
            inertias.append(1.0 / np.linalg.inv(m)[1, 1])
            break
        inertia = inertias[0]
        rate = max(math.sqrt(stop.stiffness / inertia), stop.damping / inertia)
        return self.STIFF_STEP[self.integrator] / rate

    def check_step(self, dt: float) -> None:
        """ValueError if dt is longer than longest_stable_step(). The
        engine refuses such a physics rate (a ride ends in the stop when
        it falls); step() and simulate() leave it to their caller (a short
        upright run never reaches the stop)."""
        if self._stable_step is None:
            self._stable_step = self.longest_stable_step()
        if dt > self._stable_step:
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
        """A consistent state: pitch and xi solved from lean and steer; the
        rear wheel turning at speed / rR."""
        arr = np.zeros(core.N_STATE)
        arr[core.X], arr[core.Y], arr[core.YAW] = x, y, yaw
        arr[core.LEAN], arr[core.STEER] = lean, steer
        arr[core.LEAN_RATE], arr[core.STEER_RATE] = lean_rate, steer_rate
        arr[core.REAR_WHEEL_RATE] = speed / self.rR
        arr[core.UPPER_LEAN] = upper_lean
        arr[core.UPPER_LEAN_RATE] = upper_lean_rate
        if core.project(arr, self.par, self._work) < 0:
            raise SolveError(f"no contact solution for lean={lean}, "
                             f"steer={steer}")
        return State(arr)

    # --- stepping
    def step(self, state: State, inputs: Inputs | np.ndarray, dt: float
             ) -> np.ndarray:
        """Advance state by dt in place; return the outputs, which describe
        the state at the start of the step. A multistep history is kept only
        while the same state is stepped on unchanged."""
        u = inputs.as_array() if isinstance(inputs, Inputs) else inputs
        out = np.zeros(core.N_OUT)
        if self._last is None or not np.array_equal(self._last, state.vector):
            core.reset_history(self._work)
        status = core.step(state.vector, u, self.par, dt, out, self._work,
                           self._method)
        if status != core.STATUS_OK:
            self._last = None
            raise SolveError(STATUS_TEXT[status])
        self._last = state.vector.copy()
        state.t += dt
        return out

    def simulate(self, state: State, inputs: np.ndarray, dt: float,
                 output_every: int = 1, phase: int = 0):
        """Run len(inputs) steps (inputs: rows of Inputs.as_array()), in
        numba. Returns (states, outputs, completed): states[k] is the state
        at the start of step k and states[n] the final one; outputs[k] its
        outputs where (phase + k) is a multiple of output_every, NaN
        elsewhere (the outputs cost more than the step: ask for them where
        they are used); completed < len(inputs) if a step failed (its
        status is in outputs[completed, OUT_STATUS]). Continues the
        multistep history when called again on the state it left."""
        return self.simulate_with(core.simulate, state, inputs, dt,
                                  output_every=output_every, phase=phase)

    def simulate_with(self, loop, state: State, inputs: np.ndarray, dt: float,
                      *extra, output_every: int = 1, phase: int = 0):
        """simulate() through another compiled stepping loop that takes the
        same first arguments, ``loop(y, inputs, par, dt, states, outs, work,
        method, output_every, phase, *extra)`` and returns the steps
        completed: a controller in the loop (``bikesim.rider``). inputs may
        be changed by it in place."""
        inputs = np.ascontiguousarray(inputs, dtype=np.float64)
        n = inputs.shape[0]
        states = np.full((n + 1, core.N_STATE), np.nan)
        outs = np.full((n, core.N_OUT), np.nan)
        if self._last is None or not np.array_equal(self._last, state.vector):
            core.reset_history(self._work)
        done = loop(state.vector, inputs, self.par, dt, states, outs,
                    self._work, self._method, int(output_every), int(phase), *extra)
        self._last = state.vector.copy() if done == n else None
        state.t += done * dt
        return states, outs, done

    def outputs_at(self, vector: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        """The outputs of a consistent state vector under an input row
        (where a stepping loop did not compute them)."""
        y = np.array(vector, dtype=np.float64)
        out = np.full(core.N_OUT, np.nan)
        iterations = core.project(y, self.par, self._work)
        if iterations < 0:
            return out
        out[core.OUT_NEWTON_ITERATIONS] = iterations
        out[core.OUT_STATUS] = core.outputs(y, np.ascontiguousarray(inputs, float),
                                            self.par, out, self._work)
        core.reset_history(self._work)
        return out

    def evaluate(self, state: State, inputs: Inputs | None = None):
        """Derivatives at a state without stepping: returns (dy, outputs,
        w, w_dot) with w the 10 generalised speeds (generated SPEED_NAMES)."""
        u = (inputs or Inputs()).as_array()
        dy = np.zeros(core.N_STATE)
        out = np.zeros(core.N_OUT)
        y = state.vector.copy()
        if core.project(y, self.par, self._work) < 0:
            raise SolveError(STATUS_TEXT[core.STATUS_NEWTON_FAILED])
        status = core.full_rhs(y, u, self.par, dy, out, True, self._work)
        if status != core.STATUS_OK:
            raise SolveError(STATUS_TEXT[status])
        return dy, out, self._work.w.copy(), self._work.wd.copy()


def outputs_dict(out: np.ndarray) -> dict:
    return dict(zip(OUTPUT_NAMES, out.tolist()))
