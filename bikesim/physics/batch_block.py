"""Steps on blocks of BLOCK_LANES bicycles: the reduced equations of a
block's lanes evaluated at once (the generated reduced_block and
reduced_rolling_block: one vector instruction per operation across the
lanes), the rest of each step lane by lane through the scalar step's own
functions.

The guarantee (kept by a test): each lane's trajectory, status, steps
done and outputs are bit for bit those of ``Model.simulate`` on that
bicycle alone (RK4 or AB4), whatever the other lanes hold. It holds
because each lane runs core.step's operations in core.step's order: the
step's start (core.step_start), the stages of core.rhs_inputs -> the reduced
equations -> core.rhs_of_reduced (the halves of core.rhs_of_trig about
its one reduced() call, inlined in both): four for RK4, one for AB4 once
the lane has its history (core._ab4_admit, _ab4_predict as core.step
calls them), then its end (core.step_end). The block functions give each
lane the scalar reduced()'s numbers bit for bit (tested); a lane whose
parameters have a rolling arm takes reduced_rolling's. A lane that fails
stops where a single run stops, and the block goes on without it.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit, prange

from bikesim._data.generated_eom.whipple import (BLOCK_LANES, BLOCK_LOADS, BLOCK_OUT,
                                                BLOCK_PAR, BLOCK_ROWS, BLOCK_TRIG,
                                                BLOCK_WI, reduced_block,
                                                reduced_rolling_block)
from bikesim.physics import core
from bikesim.physics.layout import N_LOADS, Work

LANES = BLOCK_LANES
N_BLOCK_TRIG = BLOCK_WI - BLOCK_TRIG         # the trig reduced() reads
N_PAR_ROWS = BLOCK_OUT - BLOCK_PAR
N_PLAIN_OUT = 24                             # reduced()'s out (reduced_rolling: layout.N_RED)

# each Work field with a leading axis of LANES: lane l's Work is the views
# [l] of them (lane(), the types core's functions are compiled for)
BlockWork = namedtuple("BlockWork", Work._fields)


@njit(cache=True)
def _lanes(a):
    out = np.empty((LANES,) + a.shape, a.dtype)
    for l in range(LANES):
        out[l] = a
    return out


@njit(cache=True)
def make_block_work():
    """LANES runs' scratch and history (make_work's, each field stacked)."""
    w = core.make_work()
    return BlockWork(
        _lanes(w.q), _lanes(w.w), _lanes(w.M), _lanes(w.F), _lanes(w.D), _lanes(w.gamma),
        _lanes(w.B), _lanes(w.ca), _lanes(w.M4), _lanes(w.F4), _lanes(w.acc), _lanes(w.vrow),
        _lanes(w.r), _lanes(w.lam), _lanes(w.wd), _lanes(w.loads), _lanes(w.eom_loads),
        _lanes(w.sol), _lanes(w.A), _lanes(w.fidx), _lanes(w.c), _lanes(w.Df), _lanes(w.pf),
        _lanes(w.MB), _lanes(w.trig), _lanes(w.scratch), _lanes(w.stages),
        _lanes(w.y_stage), _lanes(w.y_start), _lanes(w.wi), _lanes(w.red),
        _lanes(w.dy_outputs), _lanes(w.history), _lanes(w.ab4_rates), _lanes(w.ab4_inputs),
        _lanes(w.trig_start), _lanes(w.rolling))


@njit(inline="always", **core.HOT)
def lane(bw, l):
    """Lane l's Work: views of the block's arrays."""
    return Work(
        bw.q[l], bw.w[l], bw.M[l], bw.F[l], bw.D[l], bw.gamma[l], bw.B[l], bw.ca[l],
        bw.M4[l], bw.F4[l], bw.acc[l], bw.vrow[l], bw.r[l], bw.lam[l], bw.wd[l],
        bw.loads[l], bw.eom_loads[l], bw.sol[l], bw.A[l], bw.fidx[l], bw.c[l], bw.Df[l],
        bw.pf[l], bw.MB[l], bw.trig[l], bw.scratch[l], bw.stages[l], bw.y_stage[l],
        bw.y_start[l], bw.wi[l], bw.red[l], bw.dy_outputs[l], bw.history[l],
        bw.ab4_rates[l], bw.ab4_inputs[l], bw.trig_start[l], bw.rolling[l])


@njit(inline="always", **core.HOT)
def _pack(S, l, trig, wi, loads, par):
    """Lane l's inputs of the reduced equations into the block S."""
    for r in range(N_BLOCK_TRIG):
        S[(BLOCK_TRIG + r) * LANES + l] = trig[r]
    for r in range(4):
        S[(BLOCK_WI + r) * LANES + l] = wi[r]
    for r in range(N_LOADS):
        S[(BLOCK_LOADS + r) * LANES + l] = loads[r]


@njit(inline="always", **core.HOT)
def _pack_par(S, l, par):
    for r in range(N_PAR_ROWS):
        S[(BLOCK_PAR + r) * LANES + l] = par[r]


@njit(inline="always", **core.HOT)
def _reduce(S, saved, rolling, any_plain, any_rolling):
    """The reduced equations of every lane in S's out rows: reduced's
    where rolling[l] is false, reduced_rolling's where true (both, and the
    plain lanes' kept aside, where the block holds both kinds)."""
    if any_plain:
        reduced_block(S)
        if any_rolling:
            for r in range(N_PLAIN_OUT * LANES):
                saved[r] = S[BLOCK_OUT * LANES + r]
    if any_rolling:
        reduced_rolling_block(S)
        if any_plain:
            for l in range(LANES):
                if not rolling[l]:
                    for r in range(N_PLAIN_OUT):
                        S[(BLOCK_OUT + r) * LANES + l] = saved[r * LANES + l]


@njit(inline="always", **core.HOT)
def block_step(first, lanes, alive, code, stages, rolling, any_plain, any_rolling, ys, us,
               pars, dt, method, want_out, outs_l, bw, S, saved):
    """One core.step (method core.RK4 or core.AB4, want_out as its) of
    the block's alive lanes l < lanes (bicycle first + l, inputs us[l]):
    the reduced equations of a stage for all of them at once, the rest
    lane by lane in core.step's order. code[l]: the lane's status (as
    core.step returns it; outs_l[l] as its out); stages: scratch (LANES)."""
    for l in range(lanes):
        if not alive[l]:
            continue
        y, u, par, work = ys[first + l], us[l], pars[first + l], lane(bw, l)
        code[l] = core.step_start(y, u, par, outs_l[l], work, want_out)
        stages[l] = 0
        if code[l] == core.STATUS_OK:
            stages[l] = 4           # RK4's, or AB4's one once it has its history
            core.rhs_inputs(y, u, par, work.trig_start, work.wi, work.loads)
            _pack(S, l, work.trig_start, work.wi, work.loads, par)
    for s in range(4):
        more = False
        for l in range(lanes):
            more = more or (alive[l] and stages[l] > s)
        if not more:
            break
        _reduce(S, saved, rolling, any_plain, any_rolling)
        for l in range(lanes):
            if not alive[l] or stages[l] <= s:
                continue
            i = first + l
            y, u, par, work = ys[i], us[l], pars[i], lane(bw, l)
            kk, yt = work.stages, work.y_stage
            # the lane's out rows read where they are (a strided view), not
            # copied out first: the copy was a tenth of a lane's step
            red = S[BLOCK_OUT * LANES + l::LANES]
            if s == 0:
                code[l] = core.rhs_of_reduced(y, u, par, kk[:, 0], work.trig_start,
                                              work.wi, red)
            else:
                code[l] = core.rhs_of_reduced(yt, u, par, kk[:, s], work.trig, work.wi,
                                              red)
            if code[l] != core.STATUS_OK:
                stages[l] = 0
                continue
            if s == 0 and method == core.AB4:
                core._ab4_admit(u, dt, work.history, work.ab4_inputs)
                if work.history[core.H_AB4_ENTRIES] >= 3.0:
                    core._ab4_predict(y, dt, work.stages, work.ab4_rates, work.y_stage)
                    stages[l] = 1
                    continue
            if s < 3:               # the next stage's state, as core._stages
                h = dt if s == 2 else 0.5 * dt
                for c in range(y.shape[0]):
                    yt[c] = y[c] + h * kk[c, s]
                core.shift_trig(work.trig_start, y, yt, work.trig)
                core.rhs_inputs(yt, u, par, work.trig, work.wi, work.loads)
                _pack(S, l, work.trig, work.wi, work.loads, par)
            else:
                for c in range(y.shape[0]):
                    yt[c] = y[c] + dt / 6.0 * (kk[c, 0] + 2.0 * kk[c, 1]
                                               + 2.0 * kk[c, 2] + kk[c, 3])
    for l in range(lanes):
        if not alive[l]:
            continue
        i = first + l
        y, par, work = ys[i], pars[i], lane(bw, l)
        if code[l] == core.STATUS_OK:
            code[l] = core.step_end(y, par, outs_l[l], work, method, want_out)
        else:
            outs_l[l, core.OUT_STATUS] = code[l]


@njit(inline="always", **core.HOT)
def block_kinds(first, lanes, pars, rolling, S):
    """rolling[l]: lane l's parameters have a rolling arm; each lane's
    parameters into S; returns (any plain lane, any rolling lane)."""
    any_plain = False
    any_rolling = False
    for l in range(LANES):
        rolling[l] = False
        if l < lanes:
            par = pars[first + l]
            rolling[l] = core.has_rolling_arm(par)
            any_rolling = any_rolling or rolling[l]
            any_plain = any_plain or not rolling[l]
            _pack_par(S, l, par)
    return any_plain, any_rolling


@njit(**core.HOT)
def _ride_block(b, bw, S, saved, outs_l, alive, code, stages, rolling, us, ys, inputs, pars,
                dt, method, n, outs, status, done, record, every):
    """The block b's lanes (bicycles b LANES ...) through n steps, as
    batch._ride_one does each alone."""
    first = b * LANES
    lanes = min(LANES, ys.shape[0] - first)
    held = inputs.shape[1] == 1
    any_plain, any_rolling = block_kinds(first, lanes, pars, rolling, S)
    for l in range(LANES):
        alive[l] = l < lanes
    for k in range(n):
        for l in range(lanes):
            if not alive[l]:
                continue
            i = first + l
            u = inputs[i if inputs.shape[0] > 1 else 0, 0 if held else k]
            for c in range(core.N_INPUT):
                us[l, c] = u[c]
            if every > 0 and k % every == 0:
                for c in range(core.N_STATE):
                    record[i, k // every, c] = ys[i, c]
        block_step(first, lanes, alive, code, stages, rolling, any_plain, any_rolling, ys, us,
                   pars, dt, method, False, outs_l, bw, S, saved)
        for l in range(lanes):
            if alive[l] and code[l] != core.STATUS_OK:
                status[first + l] = code[l]
                done[first + l] = k
                alive[l] = False
    for l in range(lanes):
        if not alive[l]:
            continue
        i = first + l
        y, par, work = ys[i], pars[i], lane(bw, l)
        done[i] = n
        if every > 0 and n % every == 0:
            for c in range(core.N_STATE):
                record[i, n // every, c] = y[c]
        u = inputs[i if inputs.shape[0] > 1 else 0, 0 if held else n - 1]
        out = outs_l[l]
        status[i] = core.outputs(y, u, par, out, work)
        for c in range(core.N_OUT):
            outs[i, c] = out[c]


@njit(cache=True)
def block_scratch():
    """A block's scratch beside its BlockWork: (S, saved, outs_l, alive,
    code, stages, rolling, us)."""
    return (np.zeros(BLOCK_ROWS * LANES), np.zeros(N_PLAIN_OUT * LANES),
            np.full((LANES, core.N_OUT), np.nan), np.zeros(LANES, np.bool_),
            np.zeros(LANES, np.int64), np.zeros(LANES, np.int64), np.zeros(LANES, np.bool_),
            np.zeros((LANES, core.N_INPUT)))


@njit(cache=True, parallel=True)
def batch_blocks(ys, inputs, pars, dt, method, n, outs, status, done, record, every):
    """simulate_batch (batch.py) on blocks of LANES bicycles, the blocks
    across the cores, each with scratch of its own."""
    blocks = (ys.shape[0] + LANES - 1) // LANES
    for b in prange(blocks):
        bw = make_block_work()
        S, saved, outs_l, alive, code, stages, rolling, us = block_scratch()
        _ride_block(np.int64(b), bw, S, saved, outs_l, alive, code, stages, rolling, us, ys,
                    inputs, pars, dt, method, n, outs, status, done, record, every)
