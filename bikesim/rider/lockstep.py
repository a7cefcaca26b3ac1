"""Engines in lockstep: many runs, each its own Engine with its source,
rider and listeners, stepped a block of them at a time, their physics
through one block of the vectorised step (``bikesim.rider.block_kernel``)
instead of one bicycle's loop each. What a ride sweep runs.

The guarantee (kept by a test): each engine ends as its own
``Engine.run(duration, realtime=False)`` would, bit for bit: the same
events, the same batches to its listeners, its state, steps and time.
Each engine still cuts its chunks, makes their inputs and takes their
results itself (``Engine.chunk_inputs`` and ``take_chunk``, the engine's
own code); between the two, the block loop steps each lane as the
engine's own loop (the rider's, or ``Model.simulate``) would.

A run the block cannot step goes alone, through ``Engine.run``
(``alone_because`` says why): a terrain model, a source with scheduled
resets, a fall that resets the ride rather than stopping it. Lockstep
runs are never paced to a clock.
"""

from __future__ import annotations

import time

import numpy as np

from bikesim.loop.engine import RunResult
from bikesim.physics import core
from bikesim.physics.layout import N_CARRY
from bikesim.rider import kernel as K
from bikesim.rider.block_kernel import LANES, simulate_ridden_block


def alone_because(engine) -> str | None:
    """Why this engine cannot step in a block (then it runs alone), or
    None."""
    if getattr(engine.model, "on_terrain", False):
        return "a terrain model (the block steps flat ground)"
    resets = getattr(engine.source, "reset_steps", None)
    if resets is not None and len(resets(engine.dt)):
        return "its source resets the ride"
    if engine.cfg["events"]["on_fall"] == "reset":
        return "a fall resets it"
    if engine.rider is not None and not hasattr(engine.rider, "loop_arrays"):
        return "its rider has no compiled loop of bikesim's"
    return None


def _group_key(engine):
    """Engines that can share a block: the same step, output cadence,
    steps done, integrator, and riders whose tables have one shape and
    who follow the same path."""
    rider = engine.rider
    shapes = path = None
    if rider is not None:
        arrays = rider.loop_arrays()
        shapes = tuple(a.shape for a in arrays[2:8])   # ring and the gain tables
        path = id(rider.path) if rider.path is not None else None
    return (engine.dt, engine.output_every, engine.steps, engine.model.integrator,
            rider is None, shapes, path)


def run(engines, duration: float, chunk: float = 1.0) -> list:
    """Run every engine for duration s of simulated time, as fast as it
    goes: those that can in blocks of ``block_kernel.LANES``, the others
    (and a block that would hold fewer than MIN_LANES) each through
    ``Engine.run``. Returns their RunResults, in order (a
    block's wall time is the block's)."""
    results = [None] * len(engines)
    groups = {}
    for i, e in enumerate(engines):
        if alone_because(e) is not None:
            results[i] = e.run(duration, realtime=False, chunk=chunk)
        else:
            groups.setdefault(_group_key(e), []).append(i)
    for members in groups.values():
        for start in range(0, len(members), LANES):
            block = members[start:start + LANES]
            if len(block) < MIN_LANES:
                for i in block:
                    results[i] = engines[i].run(duration, realtime=False, chunk=chunk)
                continue
            for i, result in zip(block, _run_block([engines[i] for i in block], duration,
                                                   chunk)):
                results[i] = result
    return results


# a block costs its whole vector work however few lanes it holds (8 lanes:
# 0.46 us a lane-step here, so 3.7 us a step; one bicycle's own RK4 step
# 1.34 us): fewer lanes than this ride alone, faster
MIN_LANES = 3


def _running(e, target):
    return e.steps < target and not e.finished and not e.stopped


def _run_block(engines, duration, chunk):
    """Engine.run's unpaced loop for up to LANES engines of one group."""
    wall0 = time.monotonic()
    first = engines[0]
    dt = first.dt
    total = int(round(duration / dt))
    per_chunk = max(1, int(round(chunk / dt)))
    target = first.steps + total
    ridden = first.rider is not None
    active = [e for e in engines if _running(e, target)]
    while active:
        n = min(per_chunk, target - active[0].steps)
        lanes = len(active)
        chunks = [e.chunk_inputs(n) for e in active]
        inputs = np.ascontiguousarray(np.stack([c[0] for c in chunks]), dtype=np.float64)
        ys = np.stack([e.state.vector for e in active]).astype(np.float64)
        pars = np.stack([e.model.par for e in active])
        pars.flags.writeable = False     # the type the core is compiled for
        carry = np.zeros((lanes, N_CARRY))
        for l, e in enumerate(active):
            core.save_run(e.data.work, carry[l])
        states = np.full((lanes, n + 1, core.N_STATE), np.nan)
        outs = np.full((n, lanes, core.N_OUT), np.nan)
        extras = np.zeros((lanes, n, K.N_EXTRAS))
        done = np.zeros(lanes, np.int64)
        rider_args = _rider_arrays(active, chunks, n, dt, ridden)
        simulate_ridden_block(ys, inputs, pars, dt, states, outs, carry, core.INTEGRATORS[first.model.integrator],
                              int(first.output_every), int(chunks[0][3]),
                              np.full(lanes, ridden), *rider_args, extras, done)
        for l, e in enumerate(active):
            k = int(done[l])
            # as Model.simulate_with leaves a single run's state and data
            e.state.vector[:] = ys[l]
            e.state.t += k * dt
            core.resume_run(e.data.work, carry[l])
            if k < n:
                e.data.reset()
            logged = {}
            if ridden:
                e.rider.rs[:] = rider_args[2][l]
                e.rider.ring[:] = rider_args[3][l]
                logged = e.rider.logged(extras[l])
            e.take_chunk(inputs[l], states[l], outs[:, l, :], k, logged, [])
        active = [e for e in active if _running(e, target)]
    wall = time.monotonic() - wall0
    return [RunResult(e.steps, e.steps * e.dt, wall, list(e.events), e.stopped)
            for e in engines]


def _rider_arrays(active, chunks, n, dt, ridden):
    """The block loop's rider arguments (targets, rp, rs, ring, the gain
    tables stacked by lane; the shared path's arrays); placeholders of
    the right types where the lanes have no rider."""
    lanes = len(active)
    if not ridden:
        z = np.zeros(1)
        return (np.full((lanes, n, K.N_TARGETS), np.nan), np.zeros((lanes, K.N_P)),
                np.zeros((lanes, K.N_S)), np.zeros((lanes, 1, 3)), np.zeros((lanes, 3, 4)),
                np.zeros((lanes, 3)), np.zeros((lanes, 3, 5, 3)), np.zeros((lanes, 3, 7)),
                np.zeros((lanes, 3, 2)), z, z, z, z)
    per_lane = []
    for e, c in zip(active, chunks):
        e.rider.begin(e.state, dt)
        per_lane.append((e.rider.targets_or_none(c[1], n),) + e.rider.loop_arrays())
    stacked = tuple(np.ascontiguousarray(np.stack([a[j] for a in per_lane]),
                                         dtype=np.float64) for j in range(9))
    return stacked + tuple(per_lane[0][9:])
