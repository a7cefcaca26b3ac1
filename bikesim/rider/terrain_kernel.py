"""The rider in the loop on uneven ground (numba): the flat loop's rider
(``kernel.rider_inputs``) around the terrain step (``physics.ground``),
the speed hold fed the grade under the rear contact. Compiled only when a
terrain ride puts a rider in the loop (``Rider.simulate`` picks it for a
``GroundModel``)."""

from __future__ import annotations

import numpy as np
from numba import njit

from bikesim.physics import layout
from bikesim.physics.ground import grade, ground_step
from bikesim.rider.kernel import rider_inputs


@njit(cache=True)
def simulate_ridden_terrain(y, inputs, par, surface, dt, states, outs, work, method,
                            output_every, phase, targets, rp, rs, ring, balance, kmax,
                            turns, path, preview, px, py, pth, pk, extras):
    """``kernel.simulate_ridden`` on the surface: y has N_TERRAIN_STATE
    entries and the loop takes the surface after par (``GroundModel.
    simulate_with``). Returns the steps completed."""
    n = inputs.shape[0]
    jet = np.zeros(10)
    for k in range(n):
        u = inputs[k]
        sin_a = grade(surface, y[layout.X], y[layout.Y], y[layout.YAW], jet)
        if rider_inputs(k, u, y, dt, targets, rp, rs, ring, balance, kmax, turns, path,
                        preview, px, py, pth, pk, extras, sin_a):
            for i in range(y.shape[0]):
                states[k, i] = y[i]
            return k
        status = ground_step(y, u, par, surface, dt, outs[k], work,
                             (phase + k) % output_every == 0, method)
        for i in range(y.shape[0]):
            states[k, i] = work.y_start[i]
        if status != layout.STATUS_OK:
            return k
    for i in range(y.shape[0]):
        states[n, i] = y[i]
    return n


def _compile_sample():
    """simulate_ridden_terrain on arguments of the types the rider uses."""
    from bikesim.physics import jit
    from bikesim.physics.terrain_layout import N_TERRAIN_STATE, new_terrain_work
    from bikesim.rider import kernel as K
    par, _, _, _, inputs, _, outs = jit.sample_arguments()
    y = np.zeros(N_TERRAIN_STATE)
    states = np.zeros((inputs.shape[0] + 1, N_TERRAIN_STATE))
    rp, rs = np.zeros(K.N_P), np.zeros(K.N_S)
    rp[K.P_EVERY], rp[K.P_NS], rp[K.P_DV], rp[K.P_N_PATH], rp[K.P_DS] = 1, 3, 1.0, 1, 1.0
    rp[K.P_RR], rp[K.P_G], rp[K.P_SPEED], rp[K.P_SPEED_LEAN] = 0.3, 9.81, np.nan, 0.1
    z = np.zeros(1)
    surface = np.array([1.0, 0.0, 0.0, 0.0, 0.0])             # INCLINE of angle 0: flat
    surface.flags.writeable = False                 # as GroundModel's (numba's type)
    simulate_ridden_terrain(y, inputs, par, surface, 1e-3, states, outs,
                            new_terrain_work(), 0, 1, 0, np.full((1, K.N_TARGETS), np.nan),
                            rp, rs, np.zeros((1, 3)), np.zeros((3, 4)), np.full(3, 0.1),
                            np.zeros((3, 5, 3)), np.zeros((3, 7)), np.zeros((3, 2)),
                            z, z, z, z, np.zeros((1, K.N_EXTRAS)))


def register_compile() -> None:
    """Add the rider's terrain loop to the compile step."""
    from bikesim.physics import jit
    jit.register("rider on terrain", simulate_ridden_terrain, _compile_sample,
                 needs=jit.CORE_NEEDS + ("terrain stepping loop",))
