"""The bicycle on a smooth surface (numba): the generated terrain equations
(``generated_eom/terrain.py``, derived in ``derive_terrain``) with a
numerical partitioning, Newton on the contact constraints, RK4 and a
stepping loop, as ``core`` does for flat ground.

State: today's 14 slots (layout.X ... UPPER_LEAN_RATE, the same meanings;
X, Y are the rear contact's horizontal position) and XI_REAR (the rear
contact's angle on the rim) at index 14: N_TERRAIN_STATE = 15. Inputs and
outputs are the flat layout's (N_INPUT, OUT_*), with these readings on a
surface: the contact forces' normal components are along the surface
normal (upward positive; negative = the wheel would lift off: the model is
bilateral), the longitudinal and lateral ones in the tangent plane;
OUT_POTENTIAL is at the terrain's height (zero with every mass centre at
the datum), OUT_RESIDUAL_HEIGHT the front contact's height residual and
OUT_RESIDUAL_LOWEST the larger (in magnitude) of the two tangency
residuals (m); OUT_SPEED, OUT_LATERAL_SPEED are the rear contact's
horizontal velocity in the heading frame (u1, u2).

DAE: M w' = F - D^T lambda, D w = 0 (7 rows on 11 speeds): dependent
speeds [u1, u2, yaw', pitch', front_wheel', xi', xi_rear'], independent
[lean', steer', rear_wheel', upper_lean'] (as the flat core): w = B w_i,
w' = B w_i' + ca and the reduced system (B^T M B) w_i' = B^T (F - M ca) +
tau from the generated reduced() (D's sparsity followed explicitly; the
numeric path with a 7x7 LU, terrain_full, is the tests' reference), solved
with the imposed modes in scalars as the flat core does
(solve_accelerations).

Stepping (``terrain_step``): RK4 or AB4 with core.step's policies. On a
FLAT surface the equations are the flat ones, so the step is core.step's
(on the first 14 slots; XI_REAR stays 0): today's trajectories and speed.
"""

import numpy as np
from numba import njit

from bikesim.physics.core import (AB4, admits_change, apply_rheonomic, free_accelerations,
                                  reset_history, step as core_step, upper_lean_continues)
from bikesim.physics.layout import (DRIFT_LIMIT, HOT, IN_SPEED_MODE, IN_SPEED_RATE,
                                    IN_STEER_ACCEL, IN_STEER_MODE, IN_UPPER_LEAN_ACCEL,
                                    OUT_STATUS, P_RR,
                                    LOAD_FRONT_ROLLING, LOAD_REAR_ROLLING,
                                    NEWTON_MAX_ITER, NEWTON_TOL, SETTLED_STEP,
                                    STATUS_NEWTON_FAILED, STATUS_NOT_FINITE, STATUS_OK,
                                    STATUS_SINGULAR, LEAN, LEAN_RATE, PITCH, REAR_WHEEL,
                                    REAR_WHEEL_RATE, STEER, STEER_RATE, FRONT_WHEEL, UPPER_LEAN,
                                    UPPER_LEAN_RATE, N_STATE, X, XI, Y, YAW)
from bikesim.physics.linalg import solve_small
from bikesim.physics.loads import assemble_loads
from bikesim.physics.surface import FLAT, height_jet
from bikesim.physics.trig import TRIG_REFRESH, rotate
from bikesim._data.generated_eom.terrain import contact, front_contact, reduced
from bikesim.physics.terrain_full import terrain_full_equations
from bikesim.physics.terrain_rolling import couple_terrain_rolling, has_rolling
from bikesim.physics.terrain_layout import (T_ANGLES, T_FW, T_LEAN, T_PITCH, T_RW, T_STEER,
                                T_U1, T_U2, T_UL, T_XI, T_XI_REAR, T_YAW,
                                TH_AB4_DT, TH_AB4_ENTRIES, TH_CONTINUES,
                                TH_NEWTON_UPDATES, TRIG_OF_AGE, XI_REAR)
from bikesim.physics.terrain_outputs import outputs_of_equations, terrain_outputs  # noqa: F401

# Changed by `python -m bikesim.physics.derive_terrain`: numba's cache of this
# file keys on its source only, so it must change when the generated code does.
GENERATED_FINGERPRINT = "386cd854a4d95d1a"

@njit(**HOT)
def fill_terrain_trig(y, trig):
    """trig (N_TRIG, 14): sin then cos of lean, pitch, steer, xi, upper lean,
    xi_rear (the generated functions' 12), then sin and cos of the yaw."""
    for i in range(6):
        a = y[T_ANGLES[i]]
        trig[i] = np.sin(a)
        trig[6 + i] = np.cos(a)
    trig[12] = np.sin(y[YAW])
    trig[13] = np.cos(y[YAW])


@njit(**HOT)
def shift_terrain_trig(base, y, yt, trig):
    """trig of the stage state yt from base, the trig of y (as
    trig.shift_trig: within a step the angles move little, and a rotation
    costs a fraction of a sine and cosine)."""
    for i in range(6):
        a = T_ANGLES[i]
        trig[i], trig[6 + i] = rotate(base[i], base[6 + i], yt[a] - y[a])
    trig[12], trig[13] = rotate(base[12], base[13], yt[YAW] - y[YAW])


@njit(**HOT)
def rotate_jet(jn, c, s, ja):
    """ja: the jet jn (derivatives along N's x, y) taken along the heading
    frame's axes e1 = (c, s) and e2 = (-s, c) instead (c, s: cos and sin
    of the yaw): the second-derivative tensor H and the third T contracted
    with them, T first with one axis (U = T e1, V = T e2: 2x2 symmetric),
    so that the ten values take some thirty multiply-adds."""
    cc, ss, cs = c * c, s * s, c * s
    ja[0] = jn[0]
    ja[1] = c * jn[1] + s * jn[2]
    ja[2] = -s * jn[1] + c * jn[2]
    hxx, hxy, hyy = jn[3], jn[4], jn[5]
    ja[3] = cc * hxx + 2.0 * cs * hxy + ss * hyy
    ja[4] = cs * (hyy - hxx) + (cc - ss) * hxy
    ja[5] = ss * hxx - 2.0 * cs * hxy + cc * hyy
    t0, t1, t2, t3 = jn[6], jn[7], jn[8], jn[9]
    u00, u01, u11 = c * t0 + s * t1, c * t1 + s * t2, c * t2 + s * t3
    v00, v01, v11 = c * t1 - s * t0, c * t2 - s * t1, c * t3 - s * t2
    ja[6] = cc * u00 + 2.0 * cs * u01 + ss * u11
    ja[7] = cc * v00 + 2.0 * cs * v01 + ss * v11
    ja[8] = cs * (v11 - v00) + (cc - ss) * v01
    ja[9] = ss * v00 - 2.0 * cs * v01 + cc * v11


@njit(**HOT)
def fill_jets(y, par, surface, work):
    """work.jc, work.jp: the surface's jets (heading-frame axes) at the
    rear contact (y[X], y[Y]) and at the front contact of the configuration
    (work.trig filled: fill_terrain_trig), which work.pc holds
    (front_contact())."""
    c, s = work.trig[13], work.trig[12]
    height_jet(surface, y[X], y[Y], work.jn)
    rotate_jet(work.jn, c, s, work.jc)
    pc = work.pc
    front_contact(work.trig, par, pc)
    height_jet(surface, y[X] + c * pc[0] - s * pc[1], y[Y] + s * pc[0] + c * pc[1], work.jn)
    rotate_jet(work.jn, c, s, work.jp)


@njit(**HOT)
def terrain_newton(y, par, surface, work, max_iter, drift_check, trig_ready=False):
    """Newton on the three holonomic constraints: pitch, xi and xi_rear
    from the rest of y (changed in place), the front contact's jets
    evaluated afresh at each iterate. As core.newton: a state within
    NEWTON_TOL is left as it is unless drift_check (the end of a step: at
    least one update, and a first update above DRIFT_LIMIT means the step
    crossed a singular configuration). Returns the updates or -1. With
    trig_ready, work.trig holds y's trig on entry and is kept so by
    rotating it with each update (the step's end); otherwise it is
    computed afresh at each iterate (and left as the last iterate's)."""
    con, A, d, trig = work.con, work.Jn, work.res, work.trig
    updates = 0
    for it in range(max_iter + 2):
        if not trig_ready:
            fill_terrain_trig(y, trig)
        fill_jets(y, par, surface, work)
        contact(work.trig, work.jc, work.jp, par, con)
        big = max(abs(con[0]), abs(con[1]), abs(con[2]))
        if not np.isfinite(big):
            return -1
        done = big <= NEWTON_TOL
        if done and updates == 0 and not drift_check:
            return 0
        if not done and it >= max_iter:
            return -1
        for i in range(3):
            d[i] = -con[i]
            for j in range(3):
                A[i, j] = con[3 + 3 * i + j]
        if not solve_small(A, d, np.int64(3)):     # not a literal: one signature
            return -1
        step = max(abs(d[0]), abs(d[1]), abs(d[2]))
        if drift_check and updates == 0 and step > DRIFT_LIMIT:
            return -1
        y[PITCH] += d[0]
        y[XI] += d[1]
        y[XI_REAR] += d[2]
        if trig_ready:          # T_ANGLES' pitch, xi and xi_rear
            trig[1], trig[7] = rotate(trig[1], trig[7], d[0])
            trig[3], trig[9] = rotate(trig[3], trig[9], d[1])
            trig[5], trig[11] = rotate(trig[5], trig[11], d[2])
        updates += 1
        if done or step < SETTLED_STEP:
            return updates
    return -1


@njit(**HOT)
def _trig_current(y, of):
    """Does work.trig_start hold y's trig: the last step left y so (the
    angles work.trig_of records are y's: an imposed steer or upper lean,
    or a state set from outside, moves one) and fewer than TRIG_REFRESH
    steps have rotated it since it was computed afresh? (of: work.trig_of)"""
    if not of[TRIG_OF_AGE] < TRIG_REFRESH:
        return False
    for i in range(6):
        if y[T_ANGLES[i]] != of[i]:
            return False
    return y[YAW] == of[6]


@njit(**HOT)
def _remember_trig(y, of, age):
    """work.trig_start holds y's trig, rotated for age steps (of:
    work.trig_of)."""
    for i in range(6):
        of[i] = y[T_ANGLES[i]]
    of[6] = y[YAW]
    of[TRIG_OF_AGE] = age


@njit(**HOT)
def _write_derivative(trig, w, acc, dy):
    """dy from the speeds w and the independent accelerations acc (trig:
    the state's, for the heading); a status code (STATUS_NOT_FINITE where
    any is not finite)."""
    sy, cy = trig[12], trig[13]
    dy[X] = cy * w[T_U1] - sy * w[T_U2]
    dy[Y] = sy * w[T_U1] + cy * w[T_U2]
    dy[YAW] = w[T_YAW]
    dy[LEAN] = w[T_LEAN]
    dy[PITCH] = w[T_PITCH]
    dy[REAR_WHEEL] = w[T_RW]
    dy[STEER] = w[T_STEER]
    dy[FRONT_WHEEL] = w[T_FW]
    dy[XI] = w[T_XI]
    dy[XI_REAR] = w[T_XI_REAR]
    dy[LEAN_RATE] = acc[0]
    dy[STEER_RATE] = acc[1]
    dy[REAR_WHEEL_RATE] = acc[2]
    dy[UPPER_LEAN] = w[T_UL]
    dy[UPPER_LEAN_RATE] = acc[3]
    for i in range(dy.shape[0]):
        if not np.isfinite(dy[i]):
            return STATUS_NOT_FINITE
    return STATUS_OK


@njit(**HOT)
def solve_accelerations(u, par, M4, F4, acc):
    """acc (4): the imposed accelerations and M4 acc = F4 for the free
    ones, in scalars (core.free_accelerations, as the flat core's rhs);
    a status code (STATUS_SINGULAR where the free block is)."""
    steer_imposed = u[IN_STEER_MODE] > 0.5
    speed_imposed = u[IN_SPEED_MODE] > 0.5
    a3 = u[IN_UPPER_LEAN_ACCEL]
    a1 = u[IN_STEER_ACCEL] if steer_imposed else 0.0
    a2 = u[IN_SPEED_RATE] / par[P_RR] if speed_imposed else 0.0
    r0 = F4[0] - M4[0, 3] * a3 - M4[0, 1] * a1 - M4[0, 2] * a2
    r1 = F4[1] - M4[1, 3] * a3 - M4[1, 2] * a2
    r2 = F4[2] - M4[2, 3] * a3 - M4[2, 1] * a1
    a0, a1, a2, det = free_accelerations(
        steer_imposed, speed_imposed, M4[0, 0], M4[0, 1], M4[0, 2], M4[1, 0], M4[1, 1],
        M4[1, 2], M4[2, 0], M4[2, 1], M4[2, 2], r0, r1, r2, a1, a2)
    acc[0], acc[1], acc[2], acc[3] = a0, a1, a2, a3
    if det == 0.0 or not np.isfinite(det):
        return STATUS_SINGULAR
    return STATUS_OK


@njit(**HOT)
def terrain_rhs(y, u, par, surface, dy, work):
    """Time derivative dy (N_TERRAIN_STATE) of the terrain state y under
    inputs u (N_INPUT) on surface, from the generated reduced equations
    (``reduced``: D's sparsity followed explicitly, Kane's projection).
    Leaves trig, jets, loads, w, B, ca, M4, F4 (without the rolling
    couples), M4c, F4c (with them) and acc of y in work (for
    terrain_outputs). Returns a status code."""
    fill_terrain_trig(y, work.trig)
    return _rhs(y, u, par, surface, dy, work, work.no_lam)


@njit(**HOT)
def _rhs(y, u, par, surface, dy, work, lam):
    """terrain_rhs; with lam = work.lamrows (8x7) or work.lamstep (6x7:
    no tangency rows) also the multipliers' rows the outputs need (none
    with work.no_lam). The rolling couples at
    the dynamic normal forces (terrain_rolling) where a tyre has an arm.
    work.trig holds y's (fill_terrain_trig or shift_terrain_trig)."""
    fill_jets(y, par, surface, work)
    assemble_loads(y, u, par, work.loads, work.trig[12], work.trig[13])
    wi = work.wi
    wi[0] = y[LEAN_RATE]
    wi[1] = y[STEER_RATE]
    wi[2] = y[REAR_WHEEL_RATE]
    wi[3] = y[UPPER_LEAN_RATE]
    nrm = work.nrm if has_rolling(par) else work.no_nrm
    reduced(work.trig, work.jc, work.jp, wi, work.loads, par, work.M4, work.F4, work.w,
            work.ca, work.B, nrm, lam)
    for i in range(4):
        for j in range(4):
            if not np.isfinite(work.M4[i, j]):
                return STATUS_SINGULAR
    couple_terrain_rolling(par, work)
    acc = work.acc
    status = solve_accelerations(u, par, work.M4c, work.F4c, acc)
    if status != STATUS_OK:
        return status
    return _write_derivative(work.trig, work.w, acc, dy)


@njit(**HOT)
def terrain_rhs_full(y, u, par, surface, dy, work, rolling_loads):
    """terrain_rhs by the numeric path (terrain_full_equations): the
    reference the tests hold the generated reduced equations to. The
    rolling couples' full magnitudes (rear, front; N m: arm times normal
    force) are given as rolling_loads, as the derivation's loads (faded by
    the wheels' rates there)."""
    fill_terrain_trig(y, work.trig)
    fill_jets(y, par, surface, work)
    assemble_loads(y, u, par, work.loads, work.trig[12], work.trig[13])
    work.loads[LOAD_REAR_ROLLING] = rolling_loads[0]
    work.loads[LOAD_FRONT_ROLLING] = rolling_loads[1]
    status = terrain_full_equations(y, u, par, work)
    if status != STATUS_OK:
        return status
    return _write_derivative(work.trig, work.w, work.acc, dy)


# The step's parts take the run's whole scratch (work, some 50 arrays):
# numba passes a tuple of arrays as its every field, about 700 arguments a
# call, so they are inlined (inline="always") into terrain_step and it into
# its loops, which leaves no such call on the hot path (9 % of a step).
@njit(inline="always", **HOT)
def _rk4(y, u, par, surface, dt, work):
    """RK4's stages 2 to 4 (the first in stages[:, 0], with y's trig in
    work.trig_start), combined into y_stage."""
    k, yt = work.stages, work.y_stage
    n = y.shape[0]
    for s in range(1, 4):
        h = dt if s == 3 else 0.5 * dt
        for i in range(n):
            yt[i] = y[i] + h * k[i, s - 1]
        shift_terrain_trig(work.trig_start, y, yt, work.trig)
        status = _rhs(yt, u, par, surface, k[:, s], work, work.no_lam)
        if status != STATUS_OK:
            return status
    for i in range(n):
        yt[i] = y[i] + dt / 6.0 * (k[i, 0] + 2.0 * k[i, 1] + 2.0 * k[i, 2] + k[i, 3])
    return STATUS_OK


@njit(**HOT)
def reset_terrain_history(work):
    """A state set from outside (as core.reset_history): no multistep
    history, the state to be made consistent at the next step's start."""
    work.history[TH_CONTINUES] = 0.0
    work.history[TH_AB4_ENTRIES] = 0.0
    work.trig_of[TRIG_OF_AGE] = np.nan      # the trig afresh too
    reset_history(work.flat)


@njit(inline="always", **HOT)
def _ab4_admit(u, dt, work):
    """As core's: the past derivatives hold only while the step and every
    input are as they were, or the upper lean moves on by its own rate."""
    history, last = work.history, work.ab4_inputs
    if history[TH_AB4_DT] != dt:
        history[TH_AB4_ENTRIES] = 0.0
        history[TH_AB4_DT] = dt
    ramp = upper_lean_continues(u, last, dt)
    for j in range(u.shape[0]):
        if u[j] != last[j]:
            if not admits_change(j, ramp):
                history[TH_AB4_ENTRIES] = 0.0
            last[j] = u[j]


@njit(inline="always", **HOT)
def _ab4(y, dt, work):
    """y_stage: the Adams-Bashforth step from the stage rate and the three
    past ones (when three hold); then the stage rate becomes the newest."""
    k, past, yt = work.stages, work.ab4_rates, work.y_stage
    if work.history[TH_AB4_ENTRIES] >= 3.0:
        c = dt / 24.0
        for i in range(y.shape[0]):
            yt[i] = y[i] + c * (55.0 * k[i, 0] - 59.0 * past[i, 0]
                                + 37.0 * past[i, 1] - 9.0 * past[i, 2])
    for i in range(past.shape[0]):
        past[i, 2] = past[i, 1]
        past[i, 1] = past[i, 0]
        past[i, 0] = k[i, 0]


@njit(**HOT)
def _flat_step(y, u, par, dt, out, flat_work, y_start, method, want_out):
    """core.step on y's first N_STATE slots (the FLAT surface's equations
    are the flat ones) with the flat core's scratch flat_work (work.flat:
    not the whole terrain scratch, which a call would pass field by
    field); y_start (work.y_start) as terrain_step leaves it."""
    y[XI_REAR] = 0.0
    status = core_step(y[:N_STATE], u, par, dt, out, flat_work, method, want_out)
    for i in range(N_STATE):
        y_start[i] = flat_work.y_start[i]
    y_start[XI_REAR] = 0.0
    return status


@njit(inline="always", **HOT)
def _begin(y, u, par, surface, out, work, want_out):
    """A step's start: the imposed coordinates, Newton where the state is
    new or an imposed steer moved the front, the stage rate and outputs."""
    history = work.history
    apply_rheonomic(y, u, par)
    if history[TH_CONTINUES] < 0.5 or u[IN_STEER_MODE] > 0.5:
        # np.int64, np.bool_: the Python calls' signature (ground's compile
        # piece compiles it), where literals would compile another
        it = terrain_newton(y, par, surface, work, np.int64(NEWTON_MAX_ITER), np.bool_(False),
                            np.bool_(False))
        if it < 0:
            return STATUS_NEWTON_FAILED
        if it > 0 or history[TH_CONTINUES] < 0.5:
            history[TH_NEWTON_UPDATES] = it
    for i in range(y.shape[0]):
        work.y_start[i] = y[i]
    lam = work.lamstep if want_out else work.no_lam
    if _trig_current(y, work.trig_of):
        for i in range(work.trig.shape[0]):
            work.trig[i] = work.trig_start[i]
    else:
        fill_terrain_trig(y, work.trig)
        for i in range(work.trig.shape[0]):
            work.trig_start[i] = work.trig[i]
        _remember_trig(y, work.trig_of, 0.0)
    status = _rhs(y, u, par, surface, work.stages[:, 0], work, lam)
    if status == STATUS_OK and want_out:
        outputs_of_equations(y, u, par, out, work, work.lamstep)
    return status


@njit(inline="always", **HOT)
def _trig_age(work):
    """The end state's trig: rotated from the start's one step more, or
    (every TRIG_REFRESH steps, so that rounding cannot build up) afresh (0)."""
    age = work.trig_of[TRIG_OF_AGE] + 1.0
    return 0.0 if age >= TRIG_REFRESH else age


@njit(inline="always", **HOT)
def _settle_end(y, par, surface, work):
    """The step's end state y_stage to round-off on the constraints
    (terrain_newton with the drift check), work.trig its trig: rotated from
    the start's (y's) or afresh (_trig_age), kept by Newton so that the
    next step's start takes it (_begin). Returns Newton's updates or -1."""
    yt = work.y_stage
    if _trig_age(work) == 0.0:
        fill_terrain_trig(yt, work.trig)
    else:
        shift_terrain_trig(work.trig_start, y, yt, work.trig)
    return terrain_newton(yt, par, surface, work, np.int64(NEWTON_MAX_ITER), np.bool_(True),
                          np.bool_(True))


@njit(inline="always", **HOT)
def terrain_step(y, u, par, surface, dt, out, work, want_out=True, method=0):
    """One step of the terrain state y in place, as core.step: method
    core.RK4 (0) or core.AB4 (1: RK4 until three past derivatives with the
    same dt and inputs exist; reset_terrain_history forgets them). The
    imposed coordinates take their values, the constraints are solved at
    the start where the state is new (history[TH_CONTINUES] == 0) or an
    imposed steer moved the front, and to round-off at the end (a large
    first correction fails the step). With want_out, out (N_OUT) describes
    the state at the step's start; out[OUT_STATUS] is set either way. On
    a FLAT surface it is core.step's step."""
    if surface[0] == FLAT:
        return _flat_step(y, u, par, dt, out, work.flat, work.y_start, method, want_out)
    history = work.history
    out[OUT_STATUS] = STATUS_OK
    status = _begin(y, u, par, surface, out, work, want_out)
    by_rk4 = True
    if status == STATUS_OK and method == AB4:
        _ab4_admit(u, dt, work)
        by_rk4 = history[TH_AB4_ENTRIES] < 3.0
        _ab4(y, dt, work)       # y_stage (with three past rates); k[:, 0] joins them
        history[TH_AB4_ENTRIES] = min(history[TH_AB4_ENTRIES] + 1.0, 3.0)
    it = -1
    for attempt in range(2):
        if status != STATUS_OK:
            break
        if by_rk4:
            status = _rk4(y, u, par, surface, dt, work)
            if status != STATUS_OK:
                break
        it = _settle_end(y, par, surface, work)
        if it >= 0 or by_rk4:
            break
        # AB4 extrapolates the past rates: where the surface's higher
        # derivatives jump (a bump's rim is only C3) its step can end
        # further from the contact constraints than DRIFT_LIMIT, which
        # is integration error, not a singular crossing. The step again by
        # RK4 from the same start (its first stage is the rate AB4 used;
        # the past rates stay true ones); a step RK4 cannot settle fails.
        by_rk4 = True
    if status == STATUS_OK and it < 0:
        status = STATUS_NEWTON_FAILED
    if status == STATUS_OK:
        yt = work.y_stage
        for i in range(y.shape[0]):
            y[i] = yt[i]
        for i in range(work.trig.shape[0]):
            work.trig_start[i] = work.trig[i]
        _remember_trig(y, work.trig_of, _trig_age(work))
        history[TH_CONTINUES] = 1.0
        history[TH_NEWTON_UPDATES] = it
    if status != STATUS_OK:
        history[TH_CONTINUES] = 0.0
        history[TH_AB4_ENTRIES] = 0.0
    out[OUT_STATUS] = status
    return status


@njit(**HOT)
def terrain_simulate(y, inputs, par, surface, dt, states, outs, work, output_every=1,
                     phase=0, method=0):
    """Step through inputs (n x N_INPUT) from y (updated in place), as
    core.simulate: states[k] (n + 1 rows) the state at the start of step
    k, outs[k] its outputs where (phase + k) % output_every == 0; method
    as terrain_step's. Returns the completed steps."""
    n = inputs.shape[0]
    for k in range(n):
        want = (phase + k) % output_every == 0
        status = terrain_step(y, inputs[k], par, surface, dt, outs[k], work, want, method)
        for i in range(y.shape[0]):
            states[k, i] = work.y_start[i]
        if status != STATUS_OK:
            return k
    for i in range(y.shape[0]):
        states[n, i] = y[i]
    return n
