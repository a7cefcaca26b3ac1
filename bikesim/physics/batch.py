"""Many bicycles per call: ``simulate_batch`` steps N bicycles, each with its
own parameters, state and inputs, in parallel across the cores (numba
``prange``), for parameter sweeps and vectorised environments.

Deterministic: each bicycle is stepped by the same compiled step as a single
run, with scratch of its own, so its result is bit for bit that of
``Model.simulate`` on it alone, whatever the number of threads and the
other bicycles in the batch (a test keeps it so).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from bikesim.physics import core
from bikesim.physics.batch_block import LANES, batch_blocks


@njit(**core.HOT)
def _ride_one(i, work, out, ys, inputs, pars, dt, method, n, outs, status, done, record,
              every):
    """One bicycle of the batch (its own scratch, the single run's step;
    compiled like the core, without reference counting)."""
    y = ys[i]
    par = pars[i]
    src = int(i) if inputs.shape[0] > 1 else 0
    held = inputs.shape[1] == 1
    k = 0
    while k < n:
        u = inputs[src, 0 if held else k]
        if every > 0 and k % every == 0:
            for c in range(core.N_STATE):
                record[i, k // every, c] = y[c]
        s = core.step(y, u, par, dt, out, work, method, False)
        if s != core.STATUS_OK:
            status[i] = s
            done[i] = k
            return
        k += 1
    done[i] = n
    if every > 0 and n % every == 0:
        for c in range(core.N_STATE):
            record[i, n // every, c] = y[c]
    u = inputs[src, 0 if held else n - 1]
    status[i] = core.outputs(y, u, par, out, work)
    for c in range(core.N_OUT):
        outs[i, c] = out[c]


@njit(cache=True, parallel=True)
def _batch(ys, inputs, pars, dt, method, n, outs, status, done, record, every):
    for i in prange(ys.shape[0]):
        work = core.make_work()
        out = np.full(core.N_OUT, np.nan)
        _ride_one(np.int64(i), work, out, ys, inputs, pars, dt, method, n, outs, status, done, record, every)


def simulate_batch(states: np.ndarray, inputs: np.ndarray, pars: np.ndarray, dt: float,
                   steps: int, integrator: str = "rk4", record_every: int = 0,
                   vectorised: bool = True):
    """Step N bicycles ``steps`` times, in parallel across the cores.

    Each bicycle is a run of its own, with its own run data (scratch and
    integrator history, made in the compiled loop and dropped at the end):
    its result is bit for bit that of ``Model.simulate`` on it alone.

    Parameters
    ----------
    states : ndarray
        N x N_STATE consistent states (``Model.state(...).vector``; m, rad,
        rad/s), changed in place to the final ones.
    inputs : ndarray
        SI units as ``Inputs.as_array()``: (N_INPUT,) for all, (N x
        N_INPUT) held by each, (steps x N_INPUT) shared over time, or (N x
        steps x N_INPUT).
    pars : ndarray
        Each bicycle's ``ModelParameters.as_array()`` (N x P; one row
        broadcasts).
    dt : float
        The step (s).
    steps : int
    integrator : {"rk4", "ab4"}
    record_every : int
        Record every record_every-th state (0: none).
    vectorised : bool
        Blocks of 8 bicycles, their reduced equations at once
        (batch_block; the same results bit for bit), from 8 bicycles up;
        False: each bicycle on the scalar step, for comparison.

    Returns
    -------
    outputs : ndarray
        N x N_OUT, the outputs of each final state (OUTPUT_UNITS).
    status : ndarray
        N core status codes (0: ok); a bicycle whose step failed stops
        there with its status.
    completed : ndarray
        N, the steps each completed.
    recorded : ndarray or None
        N x (steps // record_every + 1) x N_STATE, NaN after a failure.

    Raises
    ------
    ValueError
        Inputs or parameters of a shape that fits none of the above.
    """
    states = np.ascontiguousarray(states, dtype=np.float64)
    n_bikes = states.shape[0]
    pars = np.asarray(pars, dtype=np.float64)
    if pars.ndim == 1:
        pars = np.broadcast_to(pars, (n_bikes, pars.shape[0]))
    pars = np.ascontiguousarray(pars)
    pars.flags.writeable = False           # the type the core is compiled for
    u = np.asarray(inputs, dtype=np.float64)
    if u.ndim == 1:
        u = u[None, None, :]
    elif u.ndim == 2:
        u = u[:, None, :] if u.shape[0] == n_bikes and steps != n_bikes else u[None]
    u = np.ascontiguousarray(u)
    if u.shape[2] != core.N_INPUT or u.shape[0] not in (1, n_bikes) \
            or u.shape[1] not in (1, steps):
        raise ValueError(f"inputs of shape {np.shape(inputs)}: expected (N_INPUT,), "
                         "(N, N_INPUT), (steps, N_INPUT) or (N, steps, N_INPUT)")
    if pars.shape[0] != n_bikes:
        raise ValueError(f"{pars.shape[0]} parameter rows for {n_bikes} bicycles")
    method = core.INTEGRATORS[integrator]
    outs = np.full((n_bikes, core.N_OUT), np.nan)
    status = np.zeros(n_bikes, dtype=np.int64)
    done = np.zeros(n_bikes, dtype=np.int64)
    every = int(record_every)
    record = np.full((n_bikes, steps // every + 1 if every else 1, core.N_STATE), np.nan)
    if vectorised and n_bikes >= LANES:        # (fewer fill one block part-way)
        batch_blocks(states, u, pars, float(dt), method, int(steps), outs, status, done,
                     record, every)
    else:
        _batch(states, u, pars, float(dt), method, int(steps), outs, status, done, record,
               every)
    return outs, status, done, (record if every else None)
