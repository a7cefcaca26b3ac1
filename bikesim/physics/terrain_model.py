"""The terrain model from Python: ``TerrainModel(params, surface)`` with a
consistent state, its derivative and outputs, one step and a compiled run
(the numba functions are in ``bikesim.physics.terrain``)."""

from __future__ import annotations

import numpy as np

from bikesim.physics import core, layout
from bikesim.physics.model import SolveError, STATUS_TEXT
from bikesim.physics.parameters import ModelParameters
from bikesim.physics.state import Inputs
from bikesim.physics.surface import flat
from bikesim.physics import terrain
from bikesim.physics.terrain_layout import N_TERRAIN_STATE, new_terrain_work


def _method(integrator: str) -> int:
    try:
        return core.INTEGRATORS[integrator]
    except KeyError:
        raise ValueError(f"integrator {integrator!r}: one of {sorted(core.INTEGRATORS)}") \
            from None


def _input_array(inputs) -> np.ndarray:
    if inputs is None:
        return np.zeros(layout.N_INPUT)
    if isinstance(inputs, Inputs):
        return inputs.as_array()
    return np.ascontiguousarray(inputs, dtype=np.float64)


def consistent_state(par, surface, work, speed, lean, steer, yaw, x, y, lean_rate,
                     steer_rate, upper_lean, upper_lean_rate) -> np.ndarray:
    """A terrain state (N_TERRAIN_STATE) with pitch, xi and xi_rear solved
    on surface (units as ``TerrainModel.state``; work a TerrainWork for
    the solve). Raises SolveError where the contacts have no solution."""
    v = np.zeros(N_TERRAIN_STATE)
    v[layout.X], v[layout.Y], v[layout.YAW] = x, y, yaw
    v[layout.LEAN], v[layout.STEER] = lean, steer
    v[layout.LEAN_RATE], v[layout.STEER_RATE] = lean_rate, steer_rate
    v[layout.REAR_WHEEL_RATE] = speed / par[layout.P_RR]
    v[layout.UPPER_LEAN], v[layout.UPPER_LEAN_RATE] = upper_lean, upper_lean_rate
    if terrain.terrain_newton(v, par, surface, work, layout.NEWTON_MAX_ITER, False,
                              False) < 0:
        raise SolveError(f"no contact solution for lean={lean}, steer={steer} "
                         f"at ({x}, {y})")
    return v


class TerrainModel:
    """The bicycle on a surface: constants and the compiled functions.

    Parameters
    ----------
    params : ModelParameters, optional
        Bicycle, rider, steer stop (SI); the benchmark bicycle by default.
    surface : ndarray, optional
        A surface array (``bikesim.physics.surface``: flat(), incline(),
        bumps()); flat ground by default.

    Attributes
    ----------
    par : ndarray
        The parameters as the kernel takes them (read-only).
    surface : ndarray
        The surface (read-only copy).
    rR : float
        The rear wheel's radius (m).
    """

    def __init__(self, params: ModelParameters | None = None, surface=None):
        self.params = params if params is not None else ModelParameters()
        self.par = self.params.as_array()
        self.rR = self.params.bicycle.rR
        surf = flat() if surface is None else surface
        self.surface = np.array(surf, dtype=np.float64)
        self.surface.flags.writeable = False
        self._work = new_terrain_work()

    def new_work(self):
        """A fresh run's scratch and history (``terrain.TerrainWork``)."""
        return new_terrain_work()

    def state(self, speed=0.0, lean=0.0, steer=0.0, yaw=0.0, x=0.0, y=0.0,
              lean_rate=0.0, steer_rate=0.0, upper_lean=0.0,
              upper_lean_rate=0.0) -> np.ndarray:
        """A consistent terrain state (N_TERRAIN_STATE): pitch, xi and
        xi_rear solved by Newton from the rest.

        Parameters
        ----------
        speed : float
            m/s: the rear wheel turns at speed / rR relative to its frame.
        lean, steer, yaw, upper_lean : float
            rad.
        x, y : float
            The rear contact's horizontal position (m, frame N).
        lean_rate, steer_rate, upper_lean_rate : float
            rad/s.

        Raises
        ------
        SolveError
            When the contact constraints have no solution there.
        """
        return consistent_state(self.par, self.surface, self._work, speed, lean, steer,
                                yaw, x, y, lean_rate, steer_rate, upper_lean,
                                upper_lean_rate)

    def derivative(self, y: np.ndarray, inputs=None) -> np.ndarray:
        """dy/dt (N_TERRAIN_STATE) of a consistent state y under inputs
        (``Inputs`` or an N_INPUT array; zero torques by default)."""
        dy = np.zeros(N_TERRAIN_STATE)
        status = terrain.terrain_rhs(np.array(y, dtype=np.float64), _input_array(inputs),
                                     self.par, self.surface, dy, self._work)
        if status != layout.STATUS_OK:
            raise SolveError(STATUS_TEXT[status])
        return dy

    def outputs(self, y: np.ndarray, inputs=None) -> np.ndarray:
        """The outputs (N_OUT, layout OUT_*) of a consistent state y."""
        y = np.array(y, dtype=np.float64)
        u = _input_array(inputs)
        dy, out = np.zeros(N_TERRAIN_STATE), np.zeros(layout.N_OUT)
        status = terrain.terrain_rhs(y, u, self.par, self.surface, dy, self._work)
        if status != layout.STATUS_OK:
            raise SolveError(STATUS_TEXT[status])
        terrain.terrain_outputs(y, u, self.par, out, self._work)
        return out

    def reset(self, work) -> None:
        """Forget a run's history (its state is about to be set from
        outside): Newton at the next step's start, AB4 restarts with RK4."""
        terrain.reset_terrain_history(work)

    def step(self, y: np.ndarray, inputs, dt: float, work=None,
             integrator: str = "rk4") -> np.ndarray:
        """One step of y (changed in place) with integrator "rk4" or "ab4"
        (core.step's policies); returns the outputs of the state at the
        step's start. ``work`` continues a run (``new_work()``); without
        one the step is a run of its own."""
        work = work if work is not None else self.new_work()
        out = np.zeros(layout.N_OUT)
        status = terrain.terrain_step(y, _input_array(inputs), self.par, self.surface,
                                      float(dt), out, work, True, _method(integrator))
        if status != layout.STATUS_OK:
            raise SolveError(STATUS_TEXT[status])
        return out

    def simulate(self, y: np.ndarray, inputs: np.ndarray, dt: float,
                 output_every: int = 1, phase: int = 0, work=None, integrator: str = "rk4"):
        """len(inputs) steps in numba from y (changed in place), with
        integrator "rk4" or "ab4" (core.step's policies).

        Returns
        -------
        states : ndarray
            (n + 1) x N_TERRAIN_STATE, the states at each step's start and
            the final one.
        outputs : ndarray
            n x N_OUT (NaN where not asked for).
        completed : int
            Less than n when a step failed (its status in
            outputs[completed, OUT_STATUS]).
        """
        work = work if work is not None else self.new_work()
        inputs = np.ascontiguousarray(inputs, dtype=np.float64)
        n = inputs.shape[0]
        states = np.full((n + 1, N_TERRAIN_STATE), np.nan)
        outs = np.full((n, layout.N_OUT), np.nan)
        done = terrain.terrain_simulate(y, inputs, self.par, self.surface, float(dt),
                                        states, outs, work, int(output_every), int(phase),
                                        _method(integrator))
        return states, outs, done
