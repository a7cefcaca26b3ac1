"""One control period for many bicycles at once (numba, across the cores).

Each bicycle holds the action it was given (steer torque, upper-body lean
aimed at) and the push of its period for ``substeps`` physics steps, with
the same compiled step as a single run (``core.step``), on scratch each
thread makes once a period. What a continuing step reads of the last
one's work (the AB4 history above all) is carried from period to period in
the bicycle's row of ``carry`` (core.save_run, core.resume_run; zeros: a
new episode), so its periods step as one run would: a period of held
inputs is ten AB4 steps, not three RK4 steps to restart the history and
seven AB4. A bicycle's result does not depend on the others in the batch,
the number of threads or the stretches they are cut into, so a vector
environment of N is bit for bit N single ones.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import njit, prange

from bikesim.physics import batch_block, core
from bikesim.physics.normal_forces import normal_forces_of_state

# the upper body follows its aim at most this fast (rad/s): a person's
# trunk, not a step change, which an imposed angle cannot take
MAX_UPPER_LEAN_RATE = 2.0


@njit(inline="always", **core.HOT)
def _upper_lean_rate(aim, start, dt, substeps):
    """The upper lean's rate over a period towards its aim (rad/s), at most
    MAX_UPPER_LEAN_RATE."""
    rate = (aim - start) / (dt * substeps)
    return min(max(rate, -MAX_UPPER_LEAN_RATE), MAX_UPPER_LEAN_RATE)


@njit(inline="always", **core.HOT)
def _substep_inputs(row, i, j, u0, steer_torque, force, ul0, rate, dt):
    """Bicycle i's inputs at step j of a period: its held inputs, the
    action's steer torque, the push and the upper lean's ramp."""
    for c in range(core.N_INPUT):
        row[c] = u0[i, c]
    row[core.IN_STEER_TORQUE] = steer_torque[i]
    row[core.IN_LATERAL_FORCE] = force[i]
    row[core.IN_UPPER_LEAN] = ul0 + rate * j * dt
    row[core.IN_UPPER_LEAN_RATE] = rate
    row[core.IN_UPPER_LEAN_ACCEL] = 0.0


@njit(inline="always", **core.HOT)
def _period_one(i, work, inputs, states, outs, ys, pars, u0, steer_torque, force, upper_aim,
                dt, substeps, method, status, normals, carry):
    """One bicycle's period through the model's own compiled stepping loop
    (core.simulate, from numba's cache: a step inlined here again would
    cost a 40 s compile of its own) and the normal forces at the last
    step's start (NaN where a step failed). Inlined: each function that
    calls simulate links its code in and optimises it again (some 2 s), so
    one such function, not two."""
    y = ys[i]
    core.resume_run(work, carry[i])
    ul0 = y[core.UPPER_LEAN]
    rate = _upper_lean_rate(upper_aim[i], ul0, dt, substeps)
    for j in range(substeps):
        _substep_inputs(inputs[j], i, j, u0, steer_torque, force, ul0, rate, dt)
    # no outputs (every substeps + 1 steps from phase 1: never): the normal
    # forces alone (_last_normals) cost a sixth of them. The phase an
    # int64, not the literal 1: the signature the stepping loop is
    # compiled and cached for (a literal is one of its own, 6 s more)
    done = core.simulate(y, inputs, pars[i], dt, states, outs, work, method, substeps + 1,
                         np.int64(1))
    if done < substeps:
        status[i] = int(outs[done, core.OUT_STATUS])
        normals[i, 0] = np.nan
        normals[i, 1] = np.nan
        carry[i, :] = 0.0
    else:
        status[i] = core.STATUS_OK
        core.save_run(work, carry[i])       # before the normals use the scratch
        _last_normals(states[substeps - 1], inputs[substeps - 1], pars[i], work, normals[i])


@njit(inline="always", **core.HOT)
def _last_normals(y, u, par, work, normals):
    """normals (2): the rear and front normal forces at the state y of the
    last step's start under its inputs u, from the reduced equations
    (normal_forces: the outputs' to round-off, at a sixth of their cost;
    work: scratch)."""
    normal_forces_of_state(y, u, par, work.trig, work.wi, work.loads, work.red,
                           work.dy_outputs, normals)


@njit(inline="always")
def _periods(lo, hi, ys, pars, u0, active, steer_torque, force, upper_aim, dt, substeps,
             method, status, normals, carry):
    """The periods of the active bicycles lo..hi-1, one after another, on
    one scratch (each takes up its own run from carry: what it leaves in
    the scratch does not reach the next; control_period's and
    control_period_threads' one body)."""
    work = core.make_work()
    inputs = np.zeros((substeps, core.N_INPUT))
    states = np.zeros((substeps + 1, core.N_STATE))
    outs = np.full((substeps, core.N_OUT), np.nan)
    for i in range(lo, hi):
        if active[i]:
            _period_one(np.int64(i), work, inputs, states, outs, ys, pars, u0, steer_torque,
                        force, upper_aim, dt, substeps, method, status, normals, carry)


@njit(inline="always")
def _share(c, shares, n):
    """The first and past-the-last of n items in the c-th of shares (>= 1)
    equal stretches."""
    return c * n // shares, (c + 1) * n // shares


@njit(cache=True)
def control_period(ys, pars, u0, active, steer_torque, force, upper_aim, dt, substeps,
                   method, status, normals, carry, shares):
    """Advance each active bicycle i by substeps steps of dt, one after
    another (an environment of one: numba's parallel lowering would add
    some 10 s to its first compile and nothing to its speed).

    ys (N x N_STATE) in place; pars (N x P); u0 (N x N_INPUT) every other
    input (speed imposed, say); steer_torque, force (lateral push, N) and
    upper_aim (rad) per bicycle. status[i]: the core's status (0: ok);
    normals[i]: the rear and front normal forces (N, positive pressing on
    the ground) at the start of the last step, NaN where a step failed.
    carry (N x N_CARRY): each bicycle's run between periods (the module's
    docstring), updated; set a row to zeros where ys[i] is set anew.
    shares: the stretches the bicycles are cut into, each stepped on
    scratch made once (the parallel kernels: one a thread, shares(); the
    results are the same whatever it is)."""
    n = ys.shape[0]
    shares = max(shares, 1)
    for c in range(shares):
        lo, hi = _share(c, shares, n)
        _periods(lo, hi, ys, pars, u0, active, steer_torque, force, upper_aim, dt,
                 substeps, method, status, normals, carry)


@njit(cache=True, parallel=True)
def control_period_threads(ys, pars, u0, active, steer_torque, force, upper_aim, dt,
                           substeps, method, status, normals, carry, shares):
    """control_period across the cores (numba's threads), bicycle by
    bicycle: the same results bit for bit."""
    n = ys.shape[0]
    shares = max(shares, 1)
    for c in prange(shares):
        lo, hi = _share(c, shares, n)
        _periods(lo, hi, ys, pars, u0, active, steer_torque, force, upper_aim, dt,
                 substeps, method, status, normals, carry)


@njit(**core.HOT)
def _period_block(b, bw, S, saved, outs_l, alive, code, stages, rolling, us, ul0, rate, ys,
                  pars, u0, active, steer_torque, force, upper_aim, dt, substeps, method,
                  status, normals, carry):
    """_period_one for the block b's bicycles at once (batch_block): the
    same inputs, steps and normal forces, each lane bit for bit its own."""
    first = b * batch_block.LANES
    lanes = min(batch_block.LANES, ys.shape[0] - first)
    any_plain, any_rolling = batch_block.block_kinds(first, lanes, pars, rolling, S)
    for l in range(batch_block.LANES):
        i = first + l
        alive[l] = l < lanes and active[i]
        if alive[l]:
            ul0[l] = ys[i, core.UPPER_LEAN]
            rate[l] = _upper_lean_rate(upper_aim[i], ul0[l], dt, substeps)
            status[i] = core.STATUS_OK
            normals[i, 0] = np.nan
            normals[i, 1] = np.nan
            core.resume_run(batch_block.lane(bw, l), carry[i])
    for j in range(substeps):
        for l in range(lanes):
            if alive[l]:
                _substep_inputs(us[l], first + l, j, u0, steer_torque, force, ul0[l],
                                rate[l], dt)
        batch_block.block_step(first, lanes, alive, code, stages, rolling, any_plain,
                               any_rolling, ys, us, pars, dt, method, False, outs_l, bw, S,
                               saved)
        for l in range(lanes):
            if alive[l] and code[l] != core.STATUS_OK:
                status[first + l] = code[l]
                alive[l] = False
    for l in range(lanes):
        i = first + l
        if alive[l]:            # a lane's y_start: its last step's start
            work = batch_block.lane(bw, l)
            core.save_run(work, carry[i])
            _last_normals(work.y_start, us[l], pars[i], work, normals[i])
        elif active[i]:
            carry[i, :] = 0.0


@njit(cache=True, parallel=True)
def control_period_blocks(ys, pars, u0, active, steer_torque, force, upper_aim, dt,
                          substeps, method, status, normals, carry, shares):
    """control_period on blocks of batch_block.LANES bicycles (their
    reduced equations at once): the same results bit for bit."""
    blocks = (ys.shape[0] + batch_block.LANES - 1) // batch_block.LANES
    shares = max(shares, 1)
    for c in prange(shares):
        # a block's scratch costs a lane some 1.4 us to make, a sixth of its
        # period: once a stretch of blocks, each taking up its lanes' runs
        bw = batch_block.make_block_work()
        S, saved, outs_l, alive, code, stages, rolling, us = batch_block.block_scratch()
        ul0 = np.zeros(batch_block.LANES)          # each lane's upper lean at the start
        rate = np.zeros(batch_block.LANES)         # and its rate over the period
        lo, hi = _share(c, shares, blocks)
        for b in range(lo, hi):
            _period_block(np.int64(b), bw, S, saved, outs_l, alive, code, stages, rolling,
                          us, ul0, rate, ys, pars, u0, active, steer_torque, force,
                          upper_aim, dt, substeps, method, status, normals, carry)


@njit(cache=True)
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True, parallel=True)
def path_view(ys, px, py, pth, index, ds, spacing, n_preview, errors, preview):
    """Where each bicycle is on its path (rows of px, py, pth, points ds
    apart) and the path ahead in its own frame.

    index[i]: the nearest path point, searched from the last one (updated);
    errors[i] = (lateral error, m, positive right of the path; heading
    error, rad, yaw minus the path's heading); preview[i, k] = (ahead,
    right) of the path point (k + 1) * spacing beyond the nearest (m, the
    bicycle's frame: x forward, y right)."""
    n_points = px.shape[1]
    window = int(3.0 / ds) + 1            # a period moves the bicycle < 3 m
    for i in prange(ys.shape[0]):
        x, yy, yaw = ys[i, core.X], ys[i, core.Y], ys[i, core.YAW]
        lo = max(int(index[i]) - window, 0)
        hi = min(int(index[i]) + window, n_points - 1)
        best, best_d = lo, 1e300
        for k in range(lo, hi + 1):
            d = (px[i, k] - x) ** 2 + (py[i, k] - yy) ** 2
            if d < best_d:
                best, best_d = k, d
        index[i] = best
        th = pth[i, best]
        dx, dy = x - px[i, best], yy - py[i, best]
        errors[i, 0] = -dx * math.sin(th) + dy * math.cos(th)
        errors[i, 1] = _wrap(yaw - th)
        c, s = math.cos(yaw), math.sin(yaw)
        for k in range(n_preview):
            j = min(best + int(round((k + 1) * spacing / ds)), n_points - 1)
            ex, ey = px[i, j] - x, py[i, j] - yy
            preview[i, k, 0] = ex * c + ey * s
            preview[i, k, 1] = -ex * s + ey * c


def _compile_sample(n):
    """The control period on a task's argument types (a Balance task of n
    bicycles, one period: period_kernel(n) says which control period that
    takes)."""
    from bikesim.gym import tasks
    t = tasks.Balance(n)
    for i in range(n):
        t.reset_one(i, np.random.default_rng(i))
    t.act(np.zeros((n, 1)), np.ones(n, dtype=bool))


def _compile_path_view():
    """path_view on PathFollow's argument types (a whole task's arrays and
    one bicycle's rows: the same types)."""
    n, points, previews = 1, 4, 3
    path = np.zeros((n, points))
    path_view(np.zeros((n, core.N_STATE)), path, path.copy(), path.copy(),
              np.zeros(n, np.int64), 0.1, 1.0, previews, np.zeros((n, 2)),
              np.zeros((n, previews, 2)))


def period_kernel(n, vectorised=True):
    """The control period for n bicycles: on blocks from a block's worth up
    (fewer fill one part-way), else on threads from two up, else alone."""
    if vectorised and n >= batch_block.LANES:
        return control_period_blocks
    return control_period_threads if n > 1 else control_period


def shares(n, vectorised=True) -> int:
    """The stretches period_kernel(n, vectorised) cuts its bicycles (its
    blocks) into: one a thread of numba's, each making its scratch once a
    period (numba's parallel loop hands each thread one stretch of its
    range anyway); 1 for an environment of one."""
    kernel = period_kernel(n, vectorised)
    if kernel is control_period:
        return 1
    units = -(-n // batch_block.LANES) if kernel is control_period_blocks else n
    return max(1, min(units, numba.get_num_threads()))


def register_compile() -> None:
    """Add an environment of one's kernels to the compile step
    (physics.jit): a first environment compiles them with the model, side
    by side."""
    from bikesim.physics import jit
    jit.register("environments", control_period, lambda: _compile_sample(1),
                 needs=jit.CORE_NEEDS + ("stepping loop",))


def register_paths() -> None:
    """Add PathFollow's path preview to the compile step."""
    from bikesim.physics import jit
    jit.register("path preview", path_view, _compile_path_view, needs=())


def register_for(n, vectorised=True) -> None:
    """Add the control period n bicycles step through to the compile step
    where it is not an environment of one's: the blocks' (a minute's
    compile that an environment of one does not need) or the threads'."""
    from bikesim.physics import jit
    kernel = period_kernel(n, vectorised)
    if kernel is control_period_blocks:
        jit.register("environments on blocks", control_period_blocks,
                     lambda: _compile_sample(batch_block.LANES), needs=jit.CORE_NEEDS)
    elif kernel is control_period_threads:
        jit.register("environments on threads", control_period_threads,
                     lambda: _compile_sample(2), needs=jit.CORE_NEEDS + ("stepping loop",))


register_compile()
