"""Numerical core (numba): coordinate partitioning, reduced ODE, RK4, Newton.

Everything here works on flat float64 arrays so that numba compiles it once
and the stepping loop never allocates. The layouts (``layout``, re-exported
here: indices, the scratch and history of a run, ``Work``) are wrapped by
named Python structures in ``bikesim.physics.model``; the physical
conventions are documented in ``bikesim/physics/derive.py``. Beside this
module: ``loads`` (what the rider and world apply, assembled once),
``trig`` (sines and cosines rotated within a step), ``full_equations`` (the
outputs' path) and ``linalg`` (small LU solves).

DAE: M(q) w' = F(q, w, loads) - D(q)^T lambda,  D(q) w = 0.
Partitioning: dependent speeds w_d = [u1, u2, yaw', pitch', front_wheel', xi']
follow from the independent ones w_i = [lean', steer', rear_wheel',
upper_lean'] through D_d w_d = -D_i w_i, so w = B w_i and
w' = B w_i' + c with c_d = -D_d^{-1} gamma. The reduced equations
(B^T M B) w_i' = B^T (F - M c) + tau hold with tau = 0 for free speeds and tau
= the torque needed for imposed (rheonomic) ones: steer angle, rear wheel
rate, upper-body lean.
"""

import numpy as np
from numba import njit

from bikesim.physics.compiled_only import compiled_only
from bikesim.physics.full_equations import _accelerations, full_rhs  # noqa: F401
from bikesim.physics.layout import *  # noqa: F401,F403  (the array layouts, re-exported)
from bikesim.physics.layout import (HOT, H_AB4_DT, H_AB4_ENTRIES, H_CONTINUES,
                                    H_NEWTON_UPDATES, H_TRIG_AGE, H_TRIG_UPPER_LEAN,
                                    H_TRIG_YAW, P_ROLLING_FRONT, P_ROLLING_REAR, P_RR,
                                    Work, make_work, new_work)  # noqa: F401
from bikesim.physics.linalg import (lu_factor, lu_solve, lu_solve_transposed,  # noqa: F401
                                    solve_small)
from bikesim.physics.trig import (SMALL_SHIFT, TRIG_ANGLES, TRIG_REFRESH,  # noqa: F401
                                  rotate, fill_trig, shift_trig)
from bikesim.physics.loads import (assemble_loads, configuration, saturate,  # noqa: F401
                                   steer_stop_torque)
from bikesim.physics.rolling import rolling_gain
from bikesim.physics.rolling_flat import couple_rows
from bikesim._data.generated_eom.whipple import (contact, contact_of_trig, points, reduced,
                                                reduced_rolling)

# Changed by `python -m bikesim.physics.derive`: numba's cache of this file keys on
# this file's source only, so it must change when the generated code does.
GENERATED_FINGERPRINT = "9b08092faae3dcfc"


@njit(inline="always", **HOT)
def project(y, par, work, max_iter=NEWTON_MAX_ITER, drift_check=False):
    """newton() with the Work tuple's arrays (inlined where it is called)."""
    return newton(y, par, work.q, work.c, max_iter, drift_check)


@njit(**HOT)
def newton(y, par, q, c, max_iter, drift_check):
    """Newton on the holonomic contact constraints: pitch and xi from lean
    and steer. Once the residuals are below NEWTON_TOL one more update takes
    them to round-off (the pitch acceleration then agrees with an
    independent model to round-off, not to the tolerance); a configuration
    already within the tolerance is left as it is, unless drift_check (the
    end of a step: always at least one update, and a first update above
    DRIFT_LIMIT means the step crossed a singular configuration, since the
    integrated pitch and xi are within round-off of the solution). Returns
    the number of updates, or -1 if it did not converge within max_iter.
    c holds contact() before the last update (outputs() evaluates it
    again); q is scratch (5)."""
    configuration(y, q)
    converged = False
    updates = 0
    for it in range(max_iter + 2):
        contact(q, par, c)
        det = c[2] * c[5] - c[3] * c[4]
        if det == 0.0 or not np.isfinite(det):
            return -1
        done = abs(c[0]) <= NEWTON_TOL and abs(c[1]) <= NEWTON_TOL
        if done and updates == 0 and not drift_check:
            return 0                # already solved: left exactly as it is
        if not done and it >= max_iter:
            break
        d_pitch = (-c[0] * c[5] + c[3] * c[1]) / det
        d_xi = (-c[2] * c[1] + c[4] * c[0]) / det
        if drift_check and updates == 0 and (abs(d_pitch) > DRIFT_LIMIT
                                             or abs(d_xi) > DRIFT_LIMIT):
            return -1
        q[1] += d_pitch
        q[3] += d_xi
        updates += 1
        # Newton converges quadratically: after an update this small the
        # residual is about its square (1e-18 m), at round-off, so there is
        # no need to evaluate it again (the end of a step takes one update)
        if done or (abs(d_pitch) < SETTLED_STEP and abs(d_xi) < SETTLED_STEP):
            converged = True
            break
    if not converged:
        return -1
    y[PITCH] = q[1]
    y[XI] = q[3]
    return updates


@compiled_only
def settle(y, par, trig, c, drift_check):
    """newton() for a stepping loop that has the trig of y (fill_trig):
    the contact residuals from trig, the updates applied to y and rotated
    into trig, so that trig is that of the returned state and the next
    step needs no sines or cosines of its own to start. Returns the
    updates, or -1 as newton()."""
    updates = 0
    for it in range(NEWTON_MAX_ITER + 2):
        contact_of_trig(trig, par, c)
        det = c[2] * c[5] - c[3] * c[4]
        if det == 0.0 or not np.isfinite(det):
            return -1
        done = abs(c[0]) <= NEWTON_TOL and abs(c[1]) <= NEWTON_TOL
        if not done and it >= NEWTON_MAX_ITER:
            return -1
        d_pitch = (-c[0] * c[5] + c[3] * c[1]) / det
        d_xi = (-c[2] * c[1] + c[4] * c[0]) / det
        if drift_check and updates == 0 and (abs(d_pitch) > DRIFT_LIMIT
                                             or abs(d_xi) > DRIFT_LIMIT):
            return -1
        y[PITCH] += d_pitch
        y[XI] += d_xi
        trig[1], trig[6] = rotate(trig[1], trig[6], d_pitch)
        trig[3], trig[8] = rotate(trig[3], trig[8], d_xi)
        updates += 1
        if done or (abs(d_pitch) < SETTLED_STEP and abs(d_xi) < SETTLED_STEP):
            return updates
    return -1



@njit(**HOT)
def rhs(y, u, par, dy, trig, wi, loads, red):
    """Time derivative dy of the state y under inputs u: the hot path, on
    the generated reduced equations. Scratch arrays: trig (12), wi (4),
    loads (N_LOADS), red (N_RED). Returns a status code. For the outputs (contact
    forces, torques, energy) see full_rhs."""
    fill_trig(y, trig)
    return rhs_of_trig(y, u, par, dy, trig, wi, loads, red)


@njit(inline="always", **HOT)
def free_accelerations(steer_imposed, speed_imposed, m00, m01, m02, m10, m11, m12, m20, m21,
                       m22, r0, r1, r2, a1, a2):
    """(lean'', steer'', rear wheel'', det): the free accelerations of the
    3x3 block m (rows and columns lean, steer, rear wheel) with the
    right-hand sides r (the imposed accelerations' terms already moved
    there): lean always free, steer and rear wheel unless imposed (then
    a1, a2 come back as given); det is the free block's determinant (0 or
    not finite: singular). Cramer's rule, a = adj(m) r / det, the
    adjugate written so that a symmetric block takes exactly the
    operations of the symmetric formulas. The flat core's and the terrain
    model's solve."""
    if not steer_imposed and not speed_imposed:
        c00 = m11 * m22 - m12 * m21
        c01 = m02 * m21 - m01 * m22
        c02 = m01 * m12 - m02 * m11
        c10 = m12 * m20 - m10 * m22
        c11 = m00 * m22 - m02 * m20
        c12 = m02 * m10 - m00 * m12
        c20 = m10 * m21 - m11 * m20
        c21 = m01 * m20 - m00 * m21
        c22 = m00 * m11 - m01 * m10
        det = m00 * c00 + m01 * c10 + m02 * c20
        inv = 1.0 / det
        a0 = (c00 * r0 + c01 * r1 + c02 * r2) * inv
        a1 = (c10 * r0 + c11 * r1 + c12 * r2) * inv
        a2 = (c20 * r0 + c21 * r1 + c22 * r2) * inv
    elif steer_imposed and not speed_imposed:
        det = m00 * m22 - m02 * m20
        inv = 1.0 / det
        a0 = (m22 * r0 - m02 * r2) * inv
        a2 = (m00 * r2 - m20 * r0) * inv
    elif speed_imposed and not steer_imposed:
        det = m00 * m11 - m01 * m10
        inv = 1.0 / det
        a0 = (m11 * r0 - m01 * r1) * inv
        a1 = (m00 * r1 - m10 * r0) * inv
    else:
        det = m00
        a0 = r0 / m00
    return a0, a1, a2, det


@njit(inline="always", **HOT)
def rhs_of_trig(y, u, par, dy, trig, wi, loads, red):
    """rhs() with trig already filled (fill_trig or shift_trig): one
    straight-line function for the reduced equations, the small solve for
    the free accelerations in scalars (the air's force is in the reduced
    equations, from the speeds; the rolling couples, where an arm is
    nonzero, at the dynamic normal forces: rolling_flat, so the matrix is
    then not symmetric). (Arrays, not the Work tuple, and no
    reference counting: at this size the bookkeeping would cost more than
    the arithmetic.)"""
    rhs_inputs(y, u, par, trig, wi, loads)
    if has_rolling_arm(par):
        reduced_rolling(trig, wi, loads, par, red)
    else:
        reduced(trig, wi, loads, par, red)
    return rhs_of_reduced(y, u, par, dy, trig, wi, red)


# rhs_of_trig's two halves about its one reduced() call, for the block
# stepper (batch_block), which makes that call for a block of bicycles at
# once: inlined, so each lane runs the scalar step's operations exactly
@njit(inline="always", **HOT)
def rhs_inputs(y, u, par, trig, wi, loads):
    """reduced()'s inputs of the state y under u: the independent speeds
    wi and the loads (trig: y's)."""
    wi[0] = y[LEAN_RATE]
    wi[1] = y[STEER_RATE]
    wi[2] = y[REAR_WHEEL_RATE]
    wi[3] = y[UPPER_LEAN_RATE]
    assemble_loads(y, u, par, loads, trig[10], trig[11])


@njit(inline="always", **HOT)
def has_rolling_arm(par):
    """Does a tyre have a rolling arm (reduced_rolling, not reduced)?"""
    return par[P_ROLLING_REAR] != 0.0 or par[P_ROLLING_FRONT] != 0.0


@njit(inline="always", **HOT)
def rhs_of_reduced(y, u, par, dy, trig, wi, red):
    """dy from reduced()'s out red (reduced_rolling's where
    has_rolling_arm): the rolling coupling, the free accelerations, the
    derivative; returns a status."""
    steer_imposed = u[IN_STEER_MODE] > 0.5
    speed_imposed = u[IN_SPEED_MODE] > 0.5
    rolling = has_rolling_arm(par)
    arm_rear = par[P_ROLLING_REAR]
    arm_front = par[P_ROLLING_FRONT]
    # M4 (upper triangle, row by row) and F4: M4 a = F4 + imposed torques
    m00, m01, m02, m03 = red[0], red[1], red[2], red[3]
    m11, m12, m13 = red[4], red[5], red[6]
    m22, m23 = red[7], red[8]
    f0, f1, f2 = red[10], red[11], red[12]
    m10, m20, m21 = m01, m02, m12
    if rolling:
        (d00, d01, d02, d03, d10, d11, d12, d13, d20, d21, d22, d23,
         e0, e1, e2) = couple_rows(red, rolling_gain(arm_rear, wi[2]),
                                   rolling_gain(arm_front, red[21]))
        m00, m01, m02, m03 = m00 - d00, m01 - d01, m02 - d02, m03 - d03
        m10, m11, m12, m13 = m10 - d10, m11 - d11, m12 - d12, m13 - d13
        m20, m21, m22, m23 = m20 - d20, m21 - d21, m22 - d22, m23 - d23
        f0, f1, f2 = f0 + e0, f1 + e1, f2 + e2
    a3 = u[IN_UPPER_LEAN_ACCEL]
    a1 = u[IN_STEER_ACCEL] if steer_imposed else 0.0
    a2 = u[IN_SPEED_RATE] / par[P_RR] if speed_imposed else 0.0
    r0 = f0 - m03 * a3 - m01 * a1 - m02 * a2
    r1 = f1 - m13 * a3 - m12 * a2
    r2 = f2 - m23 * a3 - m21 * a1
    # the free ones (the upper lean is always imposed)
    a0, a1, a2, det = free_accelerations(steer_imposed, speed_imposed, m00, m01, m02, m10,
                                         m11, m12, m20, m21, m22, r0, r1, r2, a1, a2)
    sy, cy = trig[10], trig[11]
    u1, u2 = red[14], red[15]
    dy[X] = cy * u1 - sy * u2
    dy[Y] = sy * u1 + cy * u2
    dy[YAW] = red[16]
    dy[LEAN] = wi[0]
    dy[PITCH] = red[18]
    dy[REAR_WHEEL] = wi[2]
    dy[STEER] = wi[1]
    dy[FRONT_WHEEL] = red[21]
    dy[XI] = red[22]
    dy[LEAN_RATE] = a0
    dy[STEER_RATE] = a1
    dy[REAR_WHEEL_RATE] = a2
    dy[UPPER_LEAN] = wi[3]
    dy[UPPER_LEAN_RATE] = a3
    if det == 0.0 or not np.isfinite(det):
        return STATUS_SINGULAR
    return STATUS_OK


@njit(**HOT)
def apply_rheonomic(y, u, par):
    """Imposed coordinates take their commanded values at a step's start."""
    y[UPPER_LEAN] = u[IN_UPPER_LEAN]
    y[UPPER_LEAN_RATE] = u[IN_UPPER_LEAN_RATE]
    if u[IN_STEER_MODE] > 0.5:
        y[STEER] = u[IN_STEER_ANGLE]
        y[STEER_RATE] = u[IN_STEER_RATE]
    if u[IN_SPEED_MODE] > 0.5:
        y[REAR_WHEEL_RATE] = u[IN_SPEED] / par[P_RR]


@compiled_only
def _all_finite(y):
    for i in range(y.shape[0]):
        if not np.isfinite(y[i]):
            return False
    return True


RK4 = 0
AB4 = 1
INTEGRATORS = {"rk4": RK4, "ab4": AB4}


@njit(**HOT)
def reset_history(work):
    """A state set from outside: no multistep history, the state to be
    made consistent at the next step's start, and the trig refresh counted
    from here (so that a run's numbers depend only on the states and
    inputs it was given, not on what the work did before)."""
    work.history[H_AB4_ENTRIES] = 0.0
    work.history[H_CONTINUES] = 0.0
    work.history[H_TRIG_AGE] = 0.0


# save_run and resume_run are calls, not inlined: inlined into a prange
# body (gym.kernel's threads), numba 0.68 drops resume_run's writes through
# work's fields (`work.history[i] = ...`), which a call keeps
@njit(**HOT)
def save_run(work, carry):
    """carry (N_CARRY, layout C_*): what the next step of this run reads of
    work, so that a later call with other scratch takes the run up where
    it stopped (resume_run) and steps as one continuing run would, bit for
    bit: the multistep history is not thrown away between calls."""
    for i in range(N_HISTORY):
        carry[C_HISTORY + i] = work.history[i]
    for i in range(N_STATE):
        for j in range(3):
            carry[C_AB4_RATES + 3 * i + j] = work.ab4_rates[i, j]
    for i in range(N_INPUT):
        carry[C_AB4_INPUTS + i] = work.ab4_inputs[i]
    for i in range(work.trig_start.shape[0]):
        carry[C_TRIG_START + i] = work.trig_start[i]


@njit(**HOT)
def resume_run(work, carry):
    """work takes up the run save_run left in carry; a row of zeros is a
    state set from outside (as reset_history: no multistep history, the
    state made consistent at the next step's start)."""
    for i in range(N_HISTORY):
        work.history[i] = carry[C_HISTORY + i]
    for i in range(N_STATE):
        for j in range(3):
            work.ab4_rates[i, j] = carry[C_AB4_RATES + 3 * i + j]
    for i in range(N_INPUT):
        work.ab4_inputs[i] = carry[C_AB4_INPUTS + i]
    for i in range(work.trig_start.shape[0]):
        work.trig_start[i] = carry[C_TRIG_START + i]


@njit(inline="always", **HOT)
def outputs(y, u, par, out, work):
    """The outputs (contact forces, torques, energy, residuals, derived
    speeds) of a consistent state y: through the full equations, so only
    where they are asked for (log rows, event checks, frames). Uses the
    work's scratch only: the history is left as it is."""
    configuration(y, work.q)
    contact(work.q, par, work.c)        # the residuals as they are now
    # np.bool_: the literal True would be a signature of its own (a second
    # compile of full_rhs, 1.7 s of a cold ride, beside the one Python calls)
    return full_rhs(y, u, par, work.dy_outputs, out, np.bool_(True), work)


# outputs() for a caller in Python: its three lines run by the interpreter,
# each call compiled (compiled whole, it would be a library of its own
# that links full_rhs and optimises it again: 1.2-1.9 s of a cold start)
outputs_from_python = getattr(outputs, "py_func", outputs)


@compiled_only
def _make_consistent(y, u, par, out, work):
    """The contact constraints solved at a step's start, where needed: a
    state set from outside, or an imposed steer angle that moved the front
    frame. Reports the Newton updates that made the state consistent."""
    history = work.history
    if history[H_CONTINUES] < 0.5 or u[IN_STEER_MODE] > 0.5:
        it = project(y, par, work)
        if it < 0:
            return STATUS_NEWTON_FAILED
        if it > 0 or history[H_CONTINUES] < 0.5:
            history[H_NEWTON_UPDATES] = it
    out[OUT_NEWTON_ITERATIONS] = history[H_NEWTON_UPDATES]
    return STATUS_OK


# an imposed upper lean whose command moves on by its own rate (a ramp:
# the gym's upper body, a trace) is no jump: to this much (rad, rad/s;
# far below AB4's own error at any usable step) the history holds
RAMP_TOLERANCE = 1e-12


@njit(inline="always", **HOT)
def upper_lean_continues(u, last, dt):
    """Does the commanded upper lean continue the last command's own
    motion: its value moved by rate dt + accel dt^2 / 2 and its rate by
    accel dt (to RAMP_TOLERANCE), the acceleration the same? The imposed
    coordinate then follows the step's own integration, so the
    derivatives AB4 extrapolates are those of one smooth motion."""
    accel = last[IN_UPPER_LEAN_ACCEL]
    if u[IN_UPPER_LEAN_ACCEL] != accel:
        return False
    rate = last[IN_UPPER_LEAN_RATE]
    lean = last[IN_UPPER_LEAN] + rate * dt + 0.5 * accel * dt * dt
    return (abs(u[IN_UPPER_LEAN] - lean) <= RAMP_TOLERANCE
            and abs(u[IN_UPPER_LEAN_RATE] - (rate + accel * dt)) <= RAMP_TOLERANCE)


@njit(inline="always", **HOT)
def admits_change(j, ramp):
    """Is a changed input j no reason to forget AB4's history: the upper
    lean or its rate, where they continue its motion (ramp:
    upper_lean_continues)?"""
    return ramp and (j == IN_UPPER_LEAN or j == IN_UPPER_LEAN_RATE)


@compiled_only
def _ab4_admit(u, dt, history, last):
    """The AB4 history extrapolates derivatives: it holds only while the
    step and every input are as they were (a jump in a torque would
    otherwise leak into the next three steps, a first-order error), but
    for an imposed upper lean that moves on by its own rate
    (upper_lean_continues)."""
    if history[H_AB4_DT] != dt:
        history[H_AB4_ENTRIES] = 0.0
        history[H_AB4_DT] = dt
    ramp = upper_lean_continues(u, last, dt)
    for j in range(u.shape[0]):
        if u[j] != last[j]:
            if not admits_change(j, ramp):
                history[H_AB4_ENTRIES] = 0.0
            last[j] = u[j]


@compiled_only
def _ab4_predict(y, dt, k, past, yt):
    """yt (y_stage): the Adams-Bashforth step from the stage rate k[:, 0]
    and the three past ones."""
    c = dt / 24.0
    for i in range(y.shape[0]):
        yt[i] = y[i] + c * (55.0 * k[i, 0] - 59.0 * past[i, 0]
                            + 37.0 * past[i, 1] - 9.0 * past[i, 2])


@compiled_only
def _ab4_remember(work):
    """The step's rate becomes the newest of the three past ones."""
    k, past = work.stages, work.ab4_rates
    for i in range(past.shape[0]):
        past[i, 2] = past[i, 1]
        past[i, 1] = past[i, 0]
        past[i, 0] = k[i, 0]
    work.history[H_AB4_ENTRIES] = min(work.history[H_AB4_ENTRIES] + 1.0, 3.0)


@compiled_only
def _stages(y, u, par, dt, method, k, yt, base, trig, wi, loads, red, history, past,
            last_inputs):
    """A step's right-hand sides: the first (at y, with trig_start) into
    stages[:, 0], then AB4's prediction where its history holds, else
    RK4's stages 2 to 4 (their trig rotated from the start's), and the
    new state in y_stage. One loop over the stages, so the right-hand side
    is compiled once, here, and not in every stepping loop that inlines
    core.step (the same operations in the same order). The Work arrays
    it uses, one by one: a call passes each array's fields, and all of
    Work's would cost an AB4 step a tenth more. Returns a status."""
    n = y.shape[0]
    for s in range(4):
        if s > 0:
            h = dt if s == 3 else 0.5 * dt
            for i in range(n):
                yt[i] = y[i] + h * k[i, s - 1]
            shift_trig(base, y, yt, trig)
        # the first stage at y itself, with the start's trig
        status = rhs_of_trig(y if s == 0 else yt, u, par, k[:, s],
                             base if s == 0 else trig, wi, loads, red)
        if status != STATUS_OK:
            return status
        if s == 0 and method == AB4:
            _ab4_admit(u, dt, history, last_inputs)
            if history[H_AB4_ENTRIES] >= 3.0:
                _ab4_predict(y, dt, k, past, yt)
                return STATUS_OK
    for i in range(n):
        yt[i] = y[i] + dt / 6.0 * (k[i, 0] + 2.0 * k[i, 1]
                                   + 2.0 * k[i, 2] + k[i, 3])
    return STATUS_OK


@compiled_only
def _finish(y, par, work):
    """The step's end: the trig of the new state (rotated from the step's
    start, a fraction of the sines and cosines; fresh every TRIG_REFRESH
    steps so that rounding cannot build up), Newton on the integrated
    pitch and xi (within round-off of the solution: a large first
    correction means the step crossed a singular configuration and is not
    trusted), then y takes the new state and the history says so."""
    yt, base, history = work.y_stage, work.trig_start, work.history
    history[H_TRIG_AGE] += 1.0
    if history[H_TRIG_AGE] >= TRIG_REFRESH:
        history[H_TRIG_AGE] = 0.0
        fill_trig(yt, base)
    else:
        shift_trig(base, y, yt, base)
    it = settle(yt, par, base, work.c, True)
    if it < 0:
        return STATUS_NEWTON_FAILED
    for i in range(y.shape[0]):
        y[i] = yt[i]
    history[H_CONTINUES] = 1.0
    history[H_NEWTON_UPDATES] = it
    history[H_TRIG_UPPER_LEAN] = y[UPPER_LEAN]       # what base was computed with
    history[H_TRIG_YAW] = y[YAW]
    return STATUS_OK


@njit(inline="always", **HOT)
def step(y, u, par, dt, out, work, method, want_out=True):
    """One step in place: classic RK4, or 4th-order Adams-Bashforth (one RHS
    per step; RK4 until three past derivatives with the same step size and
    the same inputs exist, so AB4 pays off on stretches of held input).
    With want_out, out describes the state at the step's start (after the
    imposed coordinates took their values); out[OUT_STATUS] is set either
    way. Returns a status.

    The contact constraints are solved (to round-off) at the end of each
    step; at the start only when the state is new (set from outside:
    reset_history) or an imposed steer angle moved the front frame."""
    status = step_start(y, u, par, out, work, want_out)
    if status == STATUS_OK:
        status = _stages(y, u, par, dt, method, work.stages, work.y_stage, work.trig_start,
                         work.trig, work.wi, work.loads, work.red, work.history,
                         work.ab4_rates, work.ab4_inputs)
    if status != STATUS_OK:
        out[OUT_STATUS] = status
        return status
    return step_end(y, par, out, work, method, want_out)


# step's start and end, each inlined, for the block stepper (batch_block)
# too, which runs the stages between them for 8 bicycles at once
@njit(inline="always", **HOT)
def step_start(y, u, par, out, work, want_out):
    """A step up to its first right-hand side: the imposed coordinates,
    the constraints where needed, y_start, the outputs with want_out, and
    trig_start y's. Returns a status."""
    history = work.history
    out[OUT_STATUS] = STATUS_OK
    apply_rheonomic(y, u, par)
    # trig_start is the trig of y when the last step left y as it is (an
    # imposed upper lean or steer moves an angle: then it is redone)
    fresh = (history[H_CONTINUES] > 0.5 and u[IN_STEER_MODE] < 0.5
             and y[UPPER_LEAN] == history[H_TRIG_UPPER_LEAN]
             and y[YAW] == history[H_TRIG_YAW])
    status = _make_consistent(y, u, par, out, work)
    if status == STATUS_OK:
        for i in range(y.shape[0]):
            work.y_start[i] = y[i]
        if want_out:
            status = outputs(y, u, par, out, work)
    if status == STATUS_OK and not fresh:
        fill_trig(y, work.trig_start)
    return status


@njit(inline="always", **HOT)
def step_end(y, par, out, work, method, want_out):
    """A step's end once work.y_stage holds the new state: the AB4
    history, the finite check, then _finish; out[OUT_STATUS] and the
    returned status say how it went."""
    if method == AB4:
        _ab4_remember(work)
    if not _all_finite(work.y_stage) or (want_out and not _all_finite(out)):
        out[OUT_STATUS] = STATUS_NOT_FINITE
        return STATUS_NOT_FINITE
    status = _finish(y, par, work)
    out[OUT_STATUS] = status
    return status


@njit(**HOT)
def simulate(y, inputs, par, dt, states, outs, work, method, output_every=1, phase=0):
    """Step through inputs (n x N_INPUT) from y (updated in place).

    states[k] is the state at the start of step k (n+1 rows: the last is the
    final state); outs[k] its outputs, computed only at the steps where
    (phase + k) is a multiple of output_every (the others are left as they
    are, and outs[k, OUT_STATUS] of a failed step is set). Returns the
    number of completed steps (less than n when a step failed)."""
    n = inputs.shape[0]
    for k in range(n):
        want = (phase + k) % output_every == 0
        status = step(y, inputs[k], par, dt, outs[k], work, method, want)
        for i in range(y.shape[0]):
            states[k, i] = work.y_start[i]
        if status != STATUS_OK:
            return k
    for i in range(y.shape[0]):
        states[n, i] = y[i]
    return n


@njit(cache=True)    # allocates: reference counting on
def front_contacts(states, par, out):
    """Ground-frame position (x, y, m) of the front wheel's contact point,
    per state (out: n x 2)."""
    q = np.zeros(5)
    pts = np.zeros((6, 3))
    for k in range(states.shape[0]):
        configuration(states[k], q)
        points(q, par, pts)
        c, s = np.cos(states[k, YAW]), np.sin(states[k, YAW])
        out[k, 0] = states[k, X] + c * pts[5, 0] - s * pts[5, 1]
        out[k, 1] = states[k, Y] + s * pts[5, 0] + c * pts[5, 1]


@njit(cache=True)    # allocates: reference counting on
def lowest_heights(states, par, out):
    """Height above the ground (m) of the lowest body part (wheel centres,
    rear frame, upper body, front frame: rows 0-4 of the generated points),
    per state."""
    q = np.zeros(5)
    pts = np.zeros((6, 3))
    for k in range(states.shape[0]):
        configuration(states[k], q)
        points(q, par, pts)
        low = np.inf
        for i in range(5):
            h = -pts[i, 2]
            if h < low:
                low = h
        out[k] = low
