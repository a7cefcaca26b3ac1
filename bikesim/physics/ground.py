"""The riding loop's one door to the terrain model: a ``Model`` on a
surface (``GroundModel``, made by ``model_on``) and the compiled adapter
functions that step it (``ground_step``, ``ground_simulate``, ``grade``).

Everything the loop, the rider and the commands do on uneven ground goes
through this module, so that a change of the terrain kernel's signature
(an integrator argument, a faster step) is met in one place. On FLAT
ground ``model_on`` gives today's ``Model``: the flat core, its speed and
its 14-column states. On any other surface the states carry
``N_TERRAIN_STATE`` = 15 columns, the last the rear rim angle
``xi_rear`` (rad; 0 on flat ground) that places the rear wheel's centre
above its contact (``derive_terrain``: O_R = C - R_B rR (sin xi_rear, 0,
cos xi_rear)).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from bikesim.physics import layout, terrain
from bikesim.physics.model import Model, RunData, SolveError, STATUS_TEXT
from bikesim.physics.state import Inputs, State
from bikesim.physics.surface import FLAT, height_jet
from bikesim.physics.terrain_model import consistent_state
from bikesim.physics.terrain_layout import (N_TERRAIN_STATE, TH_CONTINUES, XI_REAR,  # noqa: F401
                                            new_terrain_work)

XI_REAR_NAME = "xi_rear"      # the 15th state column's name in logs (rad)


@njit(**layout.HOT)
def ground_step(y, u, par, surface, dt, out, work, want_out, method):
    """One step of the terrain state y (N_TERRAIN_STATE) in place: the
    terrain kernel's ``terrain_step``, method core.RK4 or core.AB4.
    Returns its status. Without reference counting and with numpy's error
    model, as terrain_step's own loop: inlined here under numba's
    defaults it counted every view and raised on a division by zero."""
    return terrain.terrain_step(y, u, par, surface, dt, out, work, want_out, method)


@njit(cache=True)
def ground_simulate(y, inputs, par, surface, dt, states, outs, work, method, output_every,
                    phase):
    """len(inputs) terrain steps as ``terrain.terrain_simulate`` (method
    core.RK4 or core.AB4); returns the steps completed."""
    return terrain.terrain_simulate(y, inputs, par, surface, dt, states, outs, work,
                                    output_every, phase, method)


@njit(cache=True)
def grade(surface, x, y, yaw, jet):
    """The sine of the road's angle along the heading at ground point
    (x, y) (m, frame N), yaw the heading (rad): positive uphill. jet: a
    scratch of 10."""
    height_jet(surface, x, y, jet)
    slope = jet[1] * math.cos(yaw) + jet[2] * math.sin(yaw)
    return slope / math.sqrt(1.0 + slope * slope)


def is_flat(surface) -> bool:
    """Is the surface array None or of kind FLAT?"""
    return surface is None or int(round(float(surface[0]))) == FLAT


class GroundRunData(RunData):
    """A ``RunData`` of a terrain run: the terrain kernel's scratch and
    history (``terrain_layout.TerrainWork``) in ``work``."""

    __slots__ = ()

    def __init__(self):  # noqa: D107  (RunData's, with the terrain's work)
        self.work = new_terrain_work()

    def reset(self) -> None:
        self.work.history[TH_CONTINUES] = 0.0

    @property
    def continues(self) -> bool:
        return bool(self.work.history[TH_CONTINUES] > 0.5)


class GroundModel(Model):
    """``Model`` on a surface that is not flat: the same constants and
    interface, stepping through the terrain kernel with the integrator
    asked (RK4, or AB4 with the flat core's policy).

    Parameters
    ----------
    params : ModelParameters, optional
    integrator : {"rk4", "ab4"}
        As ``Model``'s.
    surface : ndarray
        A surface array (``bikesim.physics.surface``), not FLAT.

    Attributes
    ----------
    surface : ndarray
        Read-only copy.
    n_state : int
        N_TERRAIN_STATE (15): states and logs carry ``xi_rear`` last.
    """

    on_terrain = True
    n_state = N_TERRAIN_STATE

    def __init__(self, params=None, integrator="rk4", surface=None):
        super().__init__(params, integrator)
        self.surface = np.array(surface, dtype=np.float64)
        self.surface.flags.writeable = False
        self._tscratch = new_terrain_work()

    def new_data(self) -> GroundRunData:
        return GroundRunData()

    def state(self, speed=0.0, lean=0.0, steer=0.0, yaw=0.0, x=0.0, y=0.0,
              lean_rate=0.0, steer_rate=0.0, upper_lean=0.0,
              upper_lean_rate=0.0) -> State:
        """As ``Model.state``, on the surface: pitch, xi and xi_rear solved
        (a State of N_TERRAIN_STATE)."""
        return State(consistent_state(self.par, self.surface, self._tscratch, speed, lean,
                                      steer, yaw, x, y, lean_rate, steer_rate, upper_lean,
                                      upper_lean_rate))

    def step(self, state, inputs, dt, data=None) -> np.ndarray:
        data = data if data is not None else self.new_data()
        u = inputs.as_array() if isinstance(inputs, Inputs) else inputs
        out = np.zeros(layout.N_OUT)
        status = ground_step(state.vector, np.ascontiguousarray(u, float), self.par,
                             self.surface, float(dt), out, data.work, True, self._method)
        if status != layout.STATUS_OK:
            data.reset()
            raise SolveError(STATUS_TEXT[status])
        state.t += dt
        return out

    def simulate(self, state, inputs, dt, output_every=1, phase=0, data=None):
        return self.simulate_with(ground_simulate, state, inputs, dt,
                                  output_every=output_every, phase=phase, data=data)

    def simulate_with(self, loop, state, inputs, dt, *extra, output_every=1, phase=0,
                      data=None):
        """As ``Model.simulate_with``, the loop taking the surface after
        par: ``loop(y, inputs, par, surface, dt, states, outs, work,
        method, output_every, phase, *extra)`` (``ground_simulate``, the rider's
        ``terrain_kernel.simulate_ridden_terrain``)."""
        data = data if data is not None else self.new_data()
        inputs = np.ascontiguousarray(inputs, dtype=np.float64)
        n = inputs.shape[0]
        states = np.full((n + 1, N_TERRAIN_STATE), np.nan)
        outs = np.full((n, layout.N_OUT), np.nan)
        done = loop(state.vector, inputs, self.par, self.surface, dt, states, outs,
                    data.work, self._method, int(output_every), int(phase), *extra)
        if done < n:
            data.reset()
        state.t += done * dt
        return states, outs, done

    def outputs_at(self, vector, inputs) -> np.ndarray:
        y = np.array(vector, dtype=np.float64)
        out = np.full(layout.N_OUT, np.nan)
        if y.shape[0] != N_TERRAIN_STATE:
            return out
        it = terrain.terrain_newton(y, self.par, self.surface, self._tscratch,
                                    layout.NEWTON_MAX_ITER, False, False)
        if it < 0:
            return out
        u = np.ascontiguousarray(inputs, float)
        dy = np.zeros(N_TERRAIN_STATE)
        status = terrain.terrain_rhs(y, u, self.par, self.surface, dy, self._tscratch)
        if status == layout.STATUS_OK:
            terrain.terrain_outputs(y, u, self.par, out, self._tscratch)
        out[layout.OUT_NEWTON_ITERATIONS] = it
        out[layout.OUT_STATUS] = status
        return out

    def height(self, x: float, y: float) -> float:
        """The surface's height h at ground point (x, y) (m, up positive)."""
        jet = np.zeros(10)
        height_jet(self.surface, float(x), float(y), jet)
        return float(jet[0])


def model_on(params=None, integrator: str = "rk4", surface=None) -> Model:
    """The model for a ride on a surface: ``Model`` (the flat core) when
    the surface is None or FLAT, else a ``GroundModel``.

    Parameters
    ----------
    params : ModelParameters, optional
    integrator : {"rk4", "ab4"}
    surface : ndarray, optional
        A surface array (a course's ``Course.surface``).
    """
    if is_flat(surface):
        return Model(params, integrator)
    return GroundModel(params, integrator, surface)


def _samples():
    """Arguments of a terrain run's types: (y, u, par, surface, out,
    inputs, outs, work)."""
    from bikesim.physics import jit
    par, _, _, u, inputs, _, outs = jit.sample_arguments()
    surface = np.array([1.0, 0.0, 0.0, 0.0, 0.0])             # INCLINE of angle 0: flat
    surface.flags.writeable = False                 # as GroundModel's (numba's type)
    y = np.zeros(N_TERRAIN_STATE)
    return y, u, par, surface, outs[0], inputs, outs, new_terrain_work()


def _compile_ground():
    """ground_simulate (and ground_step, which it calls) on a terrain
    run's argument types."""
    y, _, par, surface, _, inputs, outs, work = _samples()
    states = np.zeros((inputs.shape[0] + 1, N_TERRAIN_STATE))
    ground_simulate(y, inputs, par, surface, 1e-3, states, outs, work, 0, 1, 0)
    grade(surface, 0.0, 0.0, 0.0, np.zeros(10))


# the terrain stepping loop's parts that are functions of their own, with
# the types terrain_simulate calls them with (a stage's derivative is a
# column of work.stages), in pieces that compile side by side
# (jit_parallel) before the loop types itself and loads them
def _compile_equations():
    y, u, par, surface, _, _, _, work = _samples()
    terrain._rhs(y, u, par, surface, work.stages[:, 0], work, work.no_lam)


def _compile_contact_and_outputs():
    y, u, par, surface, out, _, _, work = _samples()
    terrain.terrain_newton(y, par, surface, work, terrain.NEWTON_MAX_ITER, True, True)
    terrain.outputs_of_equations(y, u, par, out, work, work.lamstep)


def _compile_flat_step():
    y, u, par, _, out, _, _, work = _samples()
    terrain._flat_step(y, u, par, 1e-3, out, work.flat, work.y_start, 0, True)


def register_compile() -> None:
    """Add the terrain stepping loop to the compile step
    (``physics.jit.prepare``): a terrain ride compiles it, said with the
    rest, before its clocks start (the rider's terrain loop registers
    itself: ``rider.terrain_kernel.register_compile``)."""
    from bikesim.physics import jit
    parts = ("terrain equations", "terrain contact and outputs", "terrain's flat step")
    jit.register(parts[0], terrain._rhs, _compile_equations, needs=())
    jit.register(parts[1], terrain.terrain_newton, _compile_contact_and_outputs, needs=())
    jit.register(parts[2], terrain._flat_step, _compile_flat_step)
    jit.register("terrain stepping loop", ground_simulate, _compile_ground,
                 needs=jit.CORE_NEEDS + parts)
