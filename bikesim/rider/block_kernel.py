"""The rider in the loop of a block of bicycles (numba): each lane its own
bicycle, rider and inputs, the rider's part of a step lane by lane
(``kernel.rider_inputs``) and the physics of all of them at once
(``batch_block.block_step``: one vector instruction per operation of the
reduced equations across the lanes).

The guarantee (kept by a test): each lane's states, outputs, applied
inputs, extras, rider state and steps completed are bit for bit those of
``kernel.simulate_ridden`` on that bicycle alone (``Model.simulate``'s
where the lane has no rider), whatever the other lanes hold: the rider's
part is the same function on the same numbers, and a block step is
core.step lane by lane (batch_block's guarantee). A lane whose run ends
(a failed step, the end of its path) stops where the single loop stops
and the block goes on without it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from bikesim.physics import batch_block, core
from bikesim.physics.layout import HOT, N_CARRY
from bikesim.rider.kernel import N_EXTRAS, N_P, N_S, N_TARGETS, rider_inputs

LANES = batch_block.LANES


@njit(**HOT)
def _block_physics_step(lanes, alive, code, stages, rolling, any_plain, any_rolling, ys, us,
                        pars, dt, method, want_out, outs_k, bw, S, saved):
    """batch_block.block_step compiled apart from the loop, for the reason
    kernel._physics_step is: the loop needs reference counting, the step
    must not have it. (A block step shared with the environments' loop as
    one cached call made their first compile 12 s longer, 53 s against
    41 s inlined: numba compiled the call for the block's types, 20 s, and
    the environments' loop about it barely faster.)"""
    batch_block.block_step(0, lanes, alive, code, stages, rolling, any_plain, any_rolling,
                           ys, us, pars, dt, method, want_out, outs_k, bw, S, saved)


@njit(cache=True)
def simulate_ridden_block(ys, inputs, pars, dt, states, outs, carry, method, output_every,
                          phase, ridden, targets, rp, rs, ring, balance, kmax, turns, path,
                          preview, px, py, pth, pk, extras, done):
    """``kernel.simulate_ridden`` for lanes = ys.shape[0] <= LANES bicycles
    at once. Per lane l: ys[l] its state (changed in place), inputs[l]
    (n x N_INPUT, changed to what was applied), pars[l], states[l]
    (n + 1 rows), extras[l], done[l] (the steps completed) and the rider's
    arrays [l] (where ridden[l]; else its rider's part is skipped and the
    step is ``Model.simulate``'s); outs (n x lanes x N_OUT: the step's
    outputs of every lane side by side, the block step's layout). carry[l]
    (core.save_run's layout): the run's history, taken up at the start and
    left at the end (as a single loop leaves its work, a failed run's too). The path's
    arrays (px, py, pth, pk) are shared: one spec's path."""
    lanes = ys.shape[0]
    n = inputs.shape[1]
    bw = batch_block.make_block_work()
    S, saved, outs_l, alive, code, stages, rolling, us = batch_block.block_scratch()
    any_plain, any_rolling = batch_block.block_kinds(0, lanes, pars, rolling, S)
    for l in range(LANES):
        alive[l] = l < lanes
    for l in range(lanes):
        core.resume_run(batch_block.lane(bw, l), carry[l])
    for k in range(n):
        left = False            # a lane still stepping
        for l in range(lanes):
            if not alive[l]:
                continue
            u = inputs[l, k]
            if ridden[l] and rider_inputs(k, u, ys[l], dt, targets[l], rp[l], rs[l], ring[l],
                                          balance[l], kmax[l], turns[l], path[l], preview[l],
                                          px, py, pth, pk, extras[l], 0.0):
                for c in range(core.N_STATE):       # the end of its path
                    states[l, k, c] = ys[l, c]
                done[l] = k
                alive[l] = False
                continue
            left = True
            for c in range(core.N_INPUT):
                us[l, c] = u[c]
        if not left:
            break
        _block_physics_step(lanes, alive, code, stages, rolling, any_plain, any_rolling, ys,
                            us, pars, dt, method, (phase + k) % output_every == 0, outs[k],
                            bw, S, saved)
        for l in range(lanes):
            if not alive[l]:
                continue
            for c in range(core.N_STATE):
                states[l, k, c] = bw.y_start[l, c]
            if code[l] != core.STATUS_OK:
                done[l] = k
                alive[l] = False
    for l in range(lanes):
        if alive[l]:
            for c in range(core.N_STATE):
                states[l, n, c] = ys[l, c]
            done[l] = n
        core.save_run(batch_block.lane(bw, l), carry[l])


def _compile_sample():
    """simulate_ridden_block on arguments of the types the lockstep uses."""
    from bikesim.physics import jit
    from bikesim.rider import kernel as K
    par, work, y, _, _, _, _ = jit.sample_arguments()
    lanes, n = 2, 1
    ys = np.tile(y, (lanes, 1))
    pars = np.tile(par, (lanes, 1))
    pars.flags.writeable = False           # as the lockstep's (the core's type)
    rp = np.zeros((lanes, N_P))
    rp[:, K.P_EVERY], rp[:, K.P_NS], rp[:, K.P_DV], rp[:, K.P_N_PATH] = 1, 3, 1.0, 1
    rp[:, K.P_DS], rp[:, K.P_RR], rp[:, K.P_G], rp[:, K.P_SPEED] = 1.0, 0.3, 9.81, np.nan
    rp[:, K.P_SPEED_LEAN] = 0.1
    z = np.zeros(1)
    simulate_ridden_block(
        ys, np.zeros((lanes, n, core.N_INPUT)), pars, 1e-3,
        np.zeros((lanes, n + 1, core.N_STATE)), np.full((n, lanes, core.N_OUT), np.nan),
        np.zeros((lanes, N_CARRY)), core.RK4, 1, 0, np.ones(lanes, np.bool_),
        np.full((lanes, n, N_TARGETS), np.nan), rp, np.zeros((lanes, N_S)),
        np.zeros((lanes, 1, 3)), np.zeros((lanes, 3, 4)), np.full((lanes, 3), 0.1),
        np.zeros((lanes, 3, 5, 3)), np.zeros((lanes, 3, 7)), np.zeros((lanes, 3, 2)),
        z, z, z, z, np.zeros((lanes, n, N_EXTRAS)), np.zeros(lanes, np.int64))


def _register():
    from bikesim.physics import jit
    jit.register("riders on blocks", simulate_ridden_block, _compile_sample,
                 needs=jit.CORE_NEEDS)


_register()
