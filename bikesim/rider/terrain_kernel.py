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
def simulate_ridden_terrain(y, inputs, par, surface, dt, states, outs, work, output_every,
                            phase, targets, rp, rs, ring, balance, kmax, turns, path,
                            preview, px, py, pth, pk, extras):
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
                             (phase + k) % output_every == 0)
        for i in range(y.shape[0]):
            states[k, i] = work.y_start[i]
        if status != layout.STATUS_OK:
            return k
    for i in range(y.shape[0]):
        states[n, i] = y[i]
    return n
