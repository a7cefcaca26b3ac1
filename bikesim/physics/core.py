"""Numerical core (numba): coordinate partitioning, reduced ODE, RK4, Newton.

Everything here works on flat float64 arrays so that numba compiles it once
and the stepping loop never allocates. Layouts (indices below) are wrapped by
named Python structures in ``bikesim.physics.model``; the physical conventions are
documented in ``bikesim/physics/derive.py``.

DAE: M(q) w' = F(q, w, loads) - D(q)^T lambda,  D(q) w = 0.
Partitioning: dependent speeds w_d = [u1, u2, yaw', pitch', front_wheel', xi']
follow from the independent ones w_i = [lean', steer', rear_wheel',
upper_lean'] through D_d w_d = -D_i w_i, so w = B w_i and
w' = B w_i' + c with c_d = -D_d^{-1} gamma. The reduced equations
(B^T M B) w_i' = B^T (F - M c) + tau hold with tau = 0 for free speeds and tau
= the torque needed for imposed (rheonomic) ones: steer angle, rear wheel
rate, upper-body lean.
"""

from collections import namedtuple

import numpy as np
from numba import njit

from bikesim._data.generated_eom.whipple import PARAMETER_NAMES as _GENERATED_PARAMETERS
from bikesim._data.generated_eom.whipple import (BRAKE_SLIP_RATE, constraint_jacobian, contact,
                                   contact_of_trig, eom, points, potential_energy,
                                   reduced, vertical_row)

# The stepping path is compiled without numba's reference counting: it
# allocates nothing and every array it touches is owned by its caller, and
# the atomic count updates on the array views of a step cost more than a
# third of it (measured 3.1 -> 1.9 us per RK4 step). `_nrt` is numba's own
# switch for that (see numba/numba#2345); lowest_heights, which allocates,
# keeps the counting.
HOT = dict(cache=True, _nrt=False, error_model="numpy")

# Changed by `python -m bikesim.physics.derive`: numba's cache of this file keys on
# this file's source only, so it must change when the generated code does.
GENERATED_FINGERPRINT = "2cb0a5db892a9660"

# --- state vector y
X, Y, YAW, LEAN, PITCH, REAR_WHEEL, STEER, FRONT_WHEEL, XI = range(9)
LEAN_RATE, STEER_RATE, REAR_WHEEL_RATE, UPPER_LEAN, UPPER_LEAN_RATE = range(9, 14)
N_STATE = 14

# --- input vector u
(IN_STEER_TORQUE, IN_HANDLEBAR_TORQUE, IN_ROLL_TORQUE, IN_LATERAL_FORCE,
 IN_DRIVE_TORQUE, IN_BRAKE_FRONT, IN_BRAKE_REAR, IN_STEER_ANGLE,
 IN_STEER_RATE, IN_STEER_ACCEL, IN_SPEED, IN_SPEED_RATE, IN_UPPER_LEAN,
 IN_UPPER_LEAN_RATE, IN_UPPER_LEAN_ACCEL, IN_STEER_MODE,
 IN_SPEED_MODE) = range(17)
N_INPUT = 17

# --- output vector (describes the state at the start of a step)
(OUT_STEER_TORQUE, OUT_DRIVE_TORQUE, OUT_HIP_TORQUE,
 OUT_REAR_LONGITUDINAL, OUT_REAR_LATERAL, OUT_REAR_NORMAL,
 OUT_FRONT_LONGITUDINAL, OUT_FRONT_LATERAL, OUT_FRONT_NORMAL,
 OUT_KINETIC, OUT_POTENTIAL, OUT_ENERGY,
 OUT_RESIDUAL_HEIGHT, OUT_RESIDUAL_LOWEST, OUT_NEWTON_ITERATIONS,
 OUT_SPEED, OUT_LATERAL_SPEED, OUT_YAW_RATE, OUT_PITCH_RATE,
 OUT_FRONT_WHEEL_RATE, OUT_XI_RATE,
 OUT_LEAN_ACCEL, OUT_STEER_ACCEL, OUT_REAR_WHEEL_ACCEL, OUT_STATUS) = range(25)
N_OUT = 25

# OUT_STATUS codes
STATUS_OK, STATUS_NEWTON_FAILED, STATUS_SINGULAR, STATUS_NOT_FINITE = 0, 1, 2, 3

# speed indices in w (see generated_eom SPEED_NAMES)
W_U1, W_U2, W_YAW, W_LEAN, W_PITCH, W_RW, W_STEER, W_FW, W_XI, W_UL = range(10)
DEPENDENT = np.array([W_U1, W_U2, W_YAW, W_PITCH, W_FW, W_XI])
INDEPENDENT = np.array([W_LEAN, W_STEER, W_RW, W_UL])
FRONT_DEPENDENT = np.array([W_YAW, W_PITCH, W_FW, W_XI])
# nonzero rows of B's columns 0..2 (its own speed, u1, the front dependents)
B_ROWS = np.array([[W_LEAN, W_U1, W_YAW, W_PITCH, W_FW, W_XI],
                   [W_STEER, W_U1, W_YAW, W_PITCH, W_FW, W_XI],
                   [W_RW, W_U1, W_YAW, W_PITCH, W_FW, W_XI]])
CA_ROWS = np.array([W_U1, W_YAW, W_PITCH, W_FW, W_XI])   # nonzero rows of c

NEWTON_TOL = 1e-13      # m; residuals of the contact constraints
# The integrated pitch and xi stay within round-off of the constraint
# solution (about 1e-13 rad per step); a larger end-of-step correction means
# the step crossed a singular configuration and its result is not trusted.
DRIFT_LIMIT = 1e-7      # rad
NEWTON_MAX_ITER = 30
SETTLED_STEP = 1e-9     # rad: a Newton update this small leaves a round-off residual

_P_RR = 0               # par index of rR (generated PARAMETER_NAMES[0])
P_RR = _P_RR
# after the generated parameters (parameters.EXTRA_PARAMETER_NAMES): the
# steer stop's angle (rad), stiffness (N m/rad) and damping (N m s/rad)
P_STEER_STOP = len(_GENERATED_PARAMETERS)


Work = namedtuple("Work", [
    "q", "w", "M", "F", "D", "gamma", "B", "ca", "M4", "F4",
    "acc", "vrow", "r", "lam", "wd", "loads", "sol", "A", "fidx", "c",
    "Df", "pf", "MB", "hist", "hist_info", "trig",
    "scratch", "k", "yt", "ystart", "wi", "red", "dyo", "trig0", "u_last"])


@njit(cache=True)
def make_work():
    """Scratch arrays for one stepping context, allocated once outside the
    hot loop (compiled, so that batch.py can make one per bicycle inside a
    parallel loop). Positional, in the order of the Work fields."""
    return Work(
        np.zeros(5), np.zeros(10), np.zeros((10, 10)), np.zeros(10),   # q w M F
        np.zeros((6, 10)), np.zeros(6), np.zeros((10, 4)), np.zeros(10),  # D gamma B ca
        np.zeros((4, 4)), np.zeros(4), np.zeros(4), np.zeros(11),      # M4 F4 acc vrow
        np.zeros(10), np.zeros(6), np.zeros(10), np.zeros(6),          # r lam wd loads
        np.zeros(3), np.zeros((3, 3)), np.zeros(3, np.int64), np.zeros(9),  # sol A fidx c
        np.zeros((4, 4)), np.zeros(4, np.int64), np.zeros((10, 4)),    # Df pf MB
        np.zeros((N_STATE, 3)), np.zeros(9), np.zeros(12),             # hist hist_info trig
        np.zeros(6), np.zeros((N_STATE, 4)), np.zeros(N_STATE),        # scratch k yt
        np.zeros(N_STATE), np.zeros(4), np.zeros(24), np.zeros(N_STATE),  # ystart wi red dyo
        np.zeros(12), np.full(N_INPUT, np.nan))                        # trig0 u_last


@njit(**HOT)
def lu_factor(A, piv, n):
    """In-place LU with partial pivoting; returns False if singular."""
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            A[i, k] *= inv
            f = A[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
    return True


@njit(**HOT)
def lu_solve(A, piv, b, n):
    """Solve A x = b in place (A from lu_factor)."""
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= A[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]


@njit(**HOT)
def lu_solve_transposed(A, piv, b, n):
    """Solve A^T x = b in place (A from lu_factor, P A = L U)."""
    # U^T z = b
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= A[j, i] * b[j]
        b[i] = s / A[i, i]
    # L^T y = z
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[j, i] * b[j]
        b[i] = s
    # x = P^T y
    for k in range(n - 1, -1, -1):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp


@njit(**HOT)
def solve_small(A, b, n):
    """Solve a small dense system in place by Gaussian elimination."""
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[p, k]):
                p = i
        if A[p, k] == 0.0:
            return False
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
        for i in range(k + 1, n):
            f = A[i, k] / A[k, k]
            for j in range(k, n):
                A[i, j] -= f * A[k, j]
            b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]
    return True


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
    q[0] = y[LEAN]
    q[1] = y[PITCH]
    q[2] = y[STEER]
    q[3] = y[XI]
    q[4] = y[UPPER_LEAN]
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


@njit(**HOT)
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
        trig[1], trig[6] = _rotate(trig[1], trig[6], d_pitch)
        trig[3], trig[8] = _rotate(trig[3], trig[8], d_xi)
        updates += 1
        if done or (abs(d_pitch) < SETTLED_STEP and abs(d_xi) < SETTLED_STEP):
            return updates
    return -1


@njit(inline="always", **HOT)
def steer_stop_torque(steer, steer_rate, par):
    """The steer stop's torque on the steer axis (parameters.SteerStop):
    past +-angle a spring-damper that only pushes back."""
    over = abs(steer) - par[P_STEER_STOP]
    if over <= 0.0:
        return 0.0
    side = 1.0 if steer > 0.0 else -1.0
    push = par[P_STEER_STOP + 1] * over + par[P_STEER_STOP + 2] * steer_rate * side
    return -side * push if push > 0.0 else 0.0


@njit(**HOT)
def _sat(x):
    if x > 1.0:
        return 1.0
    if x < -1.0:
        return -1.0
    return x


# the angles whose sines and cosines an RHS needs, in trig's order
# (generated TRIG_NAMES, then the heading for the position rates)
TRIG_ANGLES = np.array([LEAN, PITCH, STEER, XI, UPPER_LEAN])
SMALL_SHIFT = 0.1       # rad: below it sin/cos of a shift come from their series
TRIG_REFRESH = 64       # steps between fresh sines and cosines of the state


@njit(**HOT)
def fill_trig(y, trig):
    """trig (12): sin then cos of lean, pitch, steer, xi, upper lean, then
    sin and cos of the heading."""
    for i in range(5):
        a = y[TRIG_ANGLES[i]]
        trig[i] = np.sin(a)
        trig[5 + i] = np.cos(a)
    trig[10] = np.sin(y[YAW])
    trig[11] = np.cos(y[YAW])


@njit(**HOT)
def _rotate(s0, c0, d):
    """(sin, cos) of a + d from those of a: the angle-addition formulas
    with the series of sin d and cos d (to round-off for |d| < 0.1; a
    larger d is rare and gets its own sin and cos)."""
    if abs(d) >= SMALL_SHIFT:
        sd, cd = np.sin(d), np.cos(d)
    else:
        d2 = d * d
        sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0 * (1.0 - d2 / 72.0))))
        cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)))
    return s0 * cd + c0 * sd, c0 * cd - s0 * sd


@njit(**HOT)
def shift_trig(base, y, yt, trig):
    """trig of the state yt from base, the trig of y: within a step the
    angles move little, and a rotation costs a fraction of a sin/cos."""
    for i in range(5):
        a = TRIG_ANGLES[i]
        trig[i], trig[5 + i] = _rotate(base[i], base[5 + i], yt[a] - y[a])
    trig[10], trig[11] = _rotate(base[10], base[11], yt[YAW] - y[YAW])


@njit(**HOT)
def rhs(y, u, par, dy, trig, wi, loads, red):
    """Time derivative dy of the state y under inputs u: the hot path, on
    the generated reduced equations. Scratch arrays: trig (12), wi (4),
    loads (6), red (24). Returns a status code. For the outputs (contact
    forces, torques, energy) see full_rhs."""
    fill_trig(y, trig)
    return rhs_of_trig(y, u, par, dy, trig, wi, loads, red)


@njit(inline="always", **HOT)
def rhs_of_trig(y, u, par, dy, trig, wi, loads, red):
    """rhs() with trig already filled (fill_trig or shift_trig): one
    straight-line function for the reduced equations, the small solve for
    the free accelerations in scalars. (Arrays, not the Work tuple, and no
    reference counting: at this size the bookkeeping would cost more than
    the arithmetic.)"""
    steer_imposed = u[IN_STEER_MODE] > 0.5
    speed_imposed = u[IN_SPEED_MODE] > 0.5
    wi[0] = y[LEAN_RATE]
    wi[1] = y[STEER_RATE]
    wi[2] = y[REAR_WHEEL_RATE]
    wi[3] = y[UPPER_LEAN_RATE]
    loads[0] = 0.0 if steer_imposed else (u[IN_STEER_TORQUE] + steer_stop_torque(
        y[STEER], wi[1], par))
    loads[1] = u[IN_HANDLEBAR_TORQUE]
    loads[2] = u[IN_ROLL_TORQUE]
    loads[3] = u[IN_LATERAL_FORCE]
    loads[4] = 0.0 if speed_imposed else (u[IN_DRIVE_TORQUE] - u[IN_BRAKE_REAR]
                                          * _sat(wi[2] / BRAKE_SLIP_RATE))
    loads[5] = u[IN_BRAKE_FRONT]          # a magnitude: reduced() applies it
    reduced(trig, wi, loads, par, red)
    # M4 (upper triangle, row by row) and F4: M4 a = F4 + imposed torques
    m00, m01, m02, m03 = red[0], red[1], red[2], red[3]
    m11, m12, m13 = red[4], red[5], red[6]
    m22, m23 = red[7], red[8]
    f0, f1, f2 = red[10], red[11], red[12]
    a3 = u[IN_UPPER_LEAN_ACCEL]
    a1 = u[IN_STEER_ACCEL] if steer_imposed else 0.0
    a2 = u[IN_SPEED_RATE] / par[_P_RR] if speed_imposed else 0.0
    r0 = f0 - m03 * a3 - m01 * a1 - m02 * a2
    r1 = f1 - m13 * a3 - m12 * a2
    r2 = f2 - m23 * a3 - m12 * a1
    # the free ones (lean always, steer and rear wheel unless imposed; the
    # upper lean is always imposed), by Cramer's rule on the symmetric block
    if not steer_imposed and not speed_imposed:
        c00 = m11 * m22 - m12 * m12
        c01 = m02 * m12 - m01 * m22
        c02 = m01 * m12 - m02 * m11
        det = m00 * c00 + m01 * c01 + m02 * c02
        c11 = m00 * m22 - m02 * m02
        c12 = m01 * m02 - m00 * m12
        c22 = m00 * m11 - m01 * m01
        inv = 1.0 / det
        a0 = (c00 * r0 + c01 * r1 + c02 * r2) * inv
        a1 = (c01 * r0 + c11 * r1 + c12 * r2) * inv
        a2 = (c02 * r0 + c12 * r1 + c22 * r2) * inv
    elif steer_imposed and not speed_imposed:
        det = m00 * m22 - m02 * m02
        inv = 1.0 / det
        a0 = (m22 * r0 - m02 * r2) * inv
        a2 = (m00 * r2 - m02 * r0) * inv
    elif speed_imposed and not steer_imposed:
        det = m00 * m11 - m01 * m01
        inv = 1.0 / det
        a0 = (m11 * r0 - m01 * r1) * inv
        a1 = (m00 * r1 - m01 * r0) * inv
    else:
        det = m00
        a0 = r0 / m00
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
def _accelerations(u, par, M4, F4, acc, fidx, sol, A):
    """Imposed accelerations, then M4 acc = F4 for the free ones (lean
    always, steer and rear wheel unless imposed; upper lean is always
    imposed): the outputs' path (rhs solves in scalars)."""
    steer_imposed = u[IN_STEER_MODE] > 0.5
    speed_imposed = u[IN_SPEED_MODE] > 0.5
    acc[0] = 0.0
    acc[1] = u[IN_STEER_ACCEL] if steer_imposed else 0.0
    acc[2] = u[IN_SPEED_RATE] / par[_P_RR] if speed_imposed else 0.0
    acc[3] = u[IN_UPPER_LEAN_ACCEL]
    fidx[0] = 0
    nf = 1
    if not steer_imposed:
        fidx[nf] = 1
        nf += 1
    if not speed_imposed:
        fidx[nf] = 2
        nf += 1
    for a in range(nf):
        fa = fidx[a]
        s = F4[fa] - M4[fa, 3] * acc[3]
        if steer_imposed:
            s -= M4[fa, 1] * acc[1]
        if speed_imposed:
            s -= M4[fa, 2] * acc[2]
        sol[a] = s
        for b in range(nf):
            A[a, b] = M4[fa, fidx[b]]
    if not solve_small(A, sol, nf):
        return STATUS_SINGULAR
    for a in range(nf):
        acc[fidx[a]] = sol[a]
    return STATUS_OK


@njit(**HOT)
def full_rhs(y, u, par, dy, out, want_out, work):
    """Time derivative dy of the state y under inputs u, through the full
    mass matrix and a numerical partitioning: what the outputs need.

    With want_out, also fills out (torques, contact forces, energy...);
    that needs work.c from project() at this y. Returns a status code
    (STATUS_OK when the solve succeeded)."""
    q, w, M, F, D, B, ca = (work.q, work.w, work.M, work.F, work.D, work.B,
                            work.ca)
    M4, F4, acc, scratch, loads = (work.M4, work.F4, work.acc, work.scratch,
                                   work.loads)
    steer_imposed = u[IN_STEER_MODE] > 0.5
    speed_imposed = u[IN_SPEED_MODE] > 0.5

    q[0] = y[LEAN]
    q[1] = y[PITCH]
    q[2] = y[STEER]
    q[3] = y[XI]
    q[4] = y[UPPER_LEAN]
    trig = work.trig
    for i in range(5):
        trig[i] = np.sin(q[i])
        trig[5 + i] = np.cos(q[i])

    # Partition. The rear rows are explicit (u2 = 0, u1 = rR (rear_wheel'
    # - pitch')), so only the front block (4x4 in yaw', pitch',
    # front_wheel', xi') needs a factorisation. D has no upper-lean column
    # (the upper body touches no contact): B[:, 3] = e_upper_lean.
    constraint_jacobian(trig, par, D)
    rR = par[_P_RR]
    Df, pf = work.Df, work.pf
    for i in range(4):
        row = 2 + i
        du1 = D[row, W_U1]
        for j in range(4):
            Df[i, j] = D[row, FRONT_DEPENDENT[j]]
        Df[i, 1] -= rR * du1
    if not lu_factor(Df, pf, 4):
        return STATUS_SINGULAR
    for j in range(3):
        col = INDEPENDENT[j]
        for i in range(4):
            row = 2 + i
            scratch[i] = -D[row, col]
            if col == W_RW:
                scratch[i] -= rR * D[row, W_U1]
        lu_solve(Df, pf, scratch, 4)
        for i in range(10):
            B[i, j] = 0.0
        B[col, j] = 1.0
        for i in range(4):
            B[FRONT_DEPENDENT[i], j] = scratch[i]
        B[W_U1, j] = rR * (B[W_RW, j] - B[W_PITCH, j])
    for i in range(10):
        B[i, 3] = 0.0
    B[W_UL, 3] = 1.0
    w_i0 = y[LEAN_RATE]
    w_i1 = y[STEER_RATE]
    w_i2 = y[REAR_WHEEL_RATE]
    for i in range(10):
        w[i] = B[i, 0] * w_i0 + B[i, 1] * w_i1 + B[i, 2] * w_i2
    w[W_UL] = y[UPPER_LEAN_RATE]

    # Loads (generalised-force inputs). Imposed coordinates take the torque
    # they need instead of the rider's.
    loads[0] = 0.0 if steer_imposed else (u[IN_STEER_TORQUE] + steer_stop_torque(
        y[STEER], y[STEER_RATE], par))
    loads[1] = u[IN_HANDLEBAR_TORQUE]
    loads[2] = u[IN_ROLL_TORQUE]
    loads[3] = u[IN_LATERAL_FORCE]
    if speed_imposed:
        loads[4] = 0.0
    else:
        loads[4] = (u[IN_DRIVE_TORQUE]
                    - u[IN_BRAKE_REAR] * _sat(w[W_RW] / BRAKE_SLIP_RATE))
    loads[5] = -u[IN_BRAKE_FRONT] * _sat(w[W_FW] / BRAKE_SLIP_RATE)
    eom(trig, w, loads, par, M, F, work.gamma)

    # c: the dependent accelerations' part that does not depend on w_i'

    for i in range(4):
        scratch[i] = -work.gamma[2 + i]
    lu_solve(Df, pf, scratch, 4)
    for i in range(10):
        ca[i] = 0.0
    for i in range(4):
        ca[FRONT_DEPENDENT[i]] = scratch[i]
    ca[W_U1] = -rR * ca[W_PITCH]

    # Reduced system M4 a = F4 + tau, with r = F - M c. Columns 0..2 of B
    # are nonzero only on the rows in B_ROWS; column 3 is e_upper_lean.
    r = work.r
    for i in range(10):
        s = F[i]
        for jj in range(5):
            j = CA_ROWS[jj]
            s -= M[i, j] * ca[j]
        r[i] = s
    MB = work.MB
    for b in range(3):
        for i in range(10):
            t = 0.0
            for jj in range(6):
                j = B_ROWS[b, jj]
                t += M[i, j] * B[j, b]
            MB[i, b] = t
    for i in range(10):
        MB[i, 3] = M[i, W_UL]
    for b in range(4):
        for a in range(min(b + 1, 3)):
            s = 0.0
            for ii in range(6):
                i = B_ROWS[a, ii]
                s += B[i, a] * MB[i, b]
            M4[a, b] = s
            M4[b, a] = s
    M4[3, 3] = MB[W_UL, 3]
    for a in range(3):
        s = 0.0
        for ii in range(6):
            i = B_ROWS[a, ii]
            s += B[i, a] * r[i]
        F4[a] = s
    F4[3] = r[W_UL]

    status = _accelerations(u, par, M4, F4, acc, work.fidx, work.sol, work.A)
    if status != STATUS_OK:
        return status

    # Derivatives of the state.
    cy = np.cos(y[YAW])
    sy = np.sin(y[YAW])
    dy[X] = cy * w[W_U1] - sy * w[W_U2]
    dy[Y] = sy * w[W_U1] + cy * w[W_U2]
    dy[YAW] = w[W_YAW]
    dy[LEAN] = w[W_LEAN]
    dy[PITCH] = w[W_PITCH]
    dy[REAR_WHEEL] = w[W_RW]
    dy[STEER] = w[W_STEER]
    dy[FRONT_WHEEL] = w[W_FW]
    dy[XI] = w[W_XI]
    dy[LEAN_RATE] = acc[0]
    dy[STEER_RATE] = acc[1]
    dy[REAR_WHEEL_RATE] = acc[2]
    dy[UPPER_LEAN] = w[W_UL]
    dy[UPPER_LEAN_RATE] = acc[3]

    if want_out:
        vertical_row(trig, w, loads, par, work.vrow)
        _outputs(u, par, work, out)
    return STATUS_OK


@njit(**HOT)
def _outputs(u, par, work, out):
    """Multipliers -> contact forces; torques of imposed coordinates;
    energy. Called once per step, from the first RK4 stage."""
    w, M, F, B, ca, acc = (work.w, work.M, work.F, work.B, work.ca,
                           work.acc)
    M4, F4, lam, wd, vrow, c = (work.M4, work.F4, work.lam, work.wd,
                                work.vrow, work.c)
    steer_imposed = u[IN_STEER_MODE] > 0.5
    speed_imposed = u[IN_SPEED_MODE] > 0.5
    # full accelerations w' = B a + c
    for i in range(10):
        wd[i] = (B[i, 0] * acc[0] + B[i, 1] * acc[1] + B[i, 2] * acc[2]
                 + B[i, 3] * acc[3] + ca[i])
    # tau = M4 a - F4: the torque an imposed coordinate needs
    tau = work.sol
    for a in range(1, 4):
        s = -F4[a]
        for b in range(4):
            s += M4[a, b] * acc[b]
        tau[a - 1] = s
    out[OUT_STEER_TORQUE] = tau[0] if steer_imposed else u[IN_STEER_TORQUE]
    out[OUT_DRIVE_TORQUE] = tau[1] if speed_imposed else work.loads[4]
    out[OUT_HIP_TORQUE] = tau[2]
    # T = 1/2 w^T M w with w = B w_i: the reduced matrix gives it directly
    kin = 0.0
    for a in range(4):
        ia = INDEPENDENT[a]
        s = 0.0
        for b in range(4):
            s += M4[a, b] * w[INDEPENDENT[b]]
        kin += 0.5 * w[ia] * s
    # multipliers: D_d^T lambda = (F - M w')_d. With the explicit rear rows
    # this is the transposed front block for the front rows, then the rear
    # ones: lambda_1 = r_u1 - sum D[i, u1] lambda_i, lambda_2 likewise.
    res = work.scratch
    r = work.r
    for ii in range(6):
        i = DEPENDENT[ii]
        s = F[i]
        for j in range(10):
            s -= M[i, j] * wd[j]
        r[i] = s
    rR = par[_P_RR]
    for j in range(4):
        lam[2 + j] = r[FRONT_DEPENDENT[j]]
    lam[3] -= rR * r[W_U1]
    for j in range(4):
        res[j] = lam[2 + j]
    lu_solve_transposed(work.Df, work.pf, res, 4)
    l0 = r[W_U1]
    l1 = r[W_U2]
    for i in range(4):
        lam[2 + i] = res[i]
        l0 -= work.D[2 + i, W_U1] * res[i]
        l1 -= work.D[2 + i, W_U2] * res[i]
    lam[0] = l0
    lam[1] = l1
    # rear normal force: multiplier of the virtual vertical speed u3
    s = vrow[10]
    for j in range(10):
        s -= vrow[j] * wd[j]
    out[OUT_REAR_LONGITUDINAL] = -lam[0]
    out[OUT_REAR_LATERAL] = -lam[1]
    out[OUT_REAR_NORMAL] = s - lam[4]
    # front: heading-frame components -> the front wheel's ground frame
    # (c: contact() at this configuration, left by project())
    fx, fy = c[7], -c[6]
    norm = np.sqrt(fx * fx + fy * fy)
    fx /= norm
    fy /= norm
    Fx, Fy = -lam[2], -lam[3]
    out[OUT_FRONT_LONGITUDINAL] = Fx * fx + Fy * fy
    out[OUT_FRONT_LATERAL] = -Fx * fy + Fy * fx
    out[OUT_FRONT_NORMAL] = lam[4]
    out[OUT_RESIDUAL_HEIGHT] = c[0]
    out[OUT_RESIDUAL_LOWEST] = c[1]
    pot = work.scratch
    potential_energy(work.trig, par, pot)
    out[OUT_KINETIC] = kin
    out[OUT_POTENTIAL] = pot[0]
    out[OUT_ENERGY] = kin + pot[0]
    out[OUT_SPEED] = w[W_U1]
    out[OUT_LATERAL_SPEED] = w[W_U2]
    out[OUT_YAW_RATE] = w[W_YAW]
    out[OUT_PITCH_RATE] = w[W_PITCH]
    out[OUT_FRONT_WHEEL_RATE] = w[W_FW]
    out[OUT_XI_RATE] = w[W_XI]
    out[OUT_LEAN_ACCEL] = acc[0]
    out[OUT_STEER_ACCEL] = acc[1]
    out[OUT_REAR_WHEEL_ACCEL] = acc[2]


@njit(**HOT)
def apply_rheonomic(y, u, par):
    """Imposed coordinates take their commanded values at a step's start."""
    y[UPPER_LEAN] = u[IN_UPPER_LEAN]
    y[UPPER_LEAN_RATE] = u[IN_UPPER_LEAN_RATE]
    if u[IN_STEER_MODE] > 0.5:
        y[STEER] = u[IN_STEER_ANGLE]
        y[STEER_RATE] = u[IN_STEER_RATE]
    if u[IN_SPEED_MODE] > 0.5:
        y[REAR_WHEEL_RATE] = u[IN_SPEED] / par[_P_RR]


@njit(**HOT)
def _all_finite(y):
    for i in range(y.shape[0]):
        if not np.isfinite(y[i]):
            return False
    return True


RK4 = 0
AB4 = 1
INTEGRATORS = {"rk4": RK4, "ab4": AB4}
# hist_info: [valid history entries, dt, (unused), (unused), y is the
# consistent state the last step left (1) or set from outside (0), the
# Newton updates that made the present state consistent, the upper lean and
# heading work.trig0 was computed with, steps since trig0 was fresh]


@njit(**HOT)
def reset_history(work):
    """A state set from outside: no multistep history, and the trig
    refresh counted from here (so that a run's numbers depend only on the
    states and inputs it was given, not on what the work did before)."""
    work.hist_info[0] = 0.0
    work.hist_info[4] = 0.0
    work.hist_info[8] = 0.0


@njit(inline="always", **HOT)
def outputs(y, u, par, out, work):
    """The outputs (contact forces, torques, energy, residuals, derived
    speeds) of a consistent state y: through the full equations, so only
    where they are asked for (log rows, event checks, frames)."""
    q = work.q
    q[0] = y[LEAN]
    q[1] = y[PITCH]
    q[2] = y[STEER]
    q[3] = y[XI]
    q[4] = y[UPPER_LEAN]
    contact(q, par, work.c)             # the residuals as they are now
    return full_rhs(y, u, par, work.dyo, out, True, work)


@njit(inline="always", **HOT)
def step(y, u, par, dt, out, work, method, want_out=True):
    """One step in place: classic RK4, or 4th-order Adams-Bashforth (one RHS
    per step; RK4 until three past derivatives with the same step size and
    the same inputs exist, so AB4 pays off on stretches of held input). With want_out, out describes the state at the step's
    start (after the imposed coordinates took their values); out[OUT_STATUS]
    is set either way. Returns a status.

    The contact constraints are solved (to round-off) at the end of each
    step; at the start only when the state is new (set from outside) or an
    imposed steer angle moved the front frame."""
    k = work.k
    yt = work.yt
    hist = work.hist
    info = work.hist_info
    out[OUT_STATUS] = STATUS_OK
    apply_rheonomic(y, u, par)
    # base (work.trig0) is the trig of y when the last step left y as it is
    # (an imposed upper lean or steer moves an angle: then it is redone)
    fresh = (info[4] > 0.5 and u[IN_STEER_MODE] < 0.5
             and y[UPPER_LEAN] == info[6] and y[YAW] == info[7])
    if info[4] < 0.5 or u[IN_STEER_MODE] > 0.5:
        it = project(y, par, work)
        if it < 0:
            out[OUT_STATUS] = STATUS_NEWTON_FAILED
            return STATUS_NEWTON_FAILED
        if it > 0 or info[4] < 0.5:
            info[5] = it
    out[OUT_NEWTON_ITERATIONS] = info[5]
    n = y.shape[0]
    for i in range(n):
        work.ystart[i] = y[i]
    if want_out:
        status = outputs(y, u, par, out, work)
        if status != STATUS_OK:
            out[OUT_STATUS] = status
            return status
    trig, wi, loads, red, base = work.trig, work.wi, work.loads, work.red, work.trig0
    if not fresh:       # else the last step left base as the trig of y
        fill_trig(y, base)
    status = rhs_of_trig(y, u, par, k[:, 0], base, wi, loads, red)
    if status != STATUS_OK:
        out[OUT_STATUS] = status
        return status
    if method == AB4:
        # the history extrapolates derivatives: it holds only while the
        # step and every input are as they were (a jump in a torque would
        # otherwise leak into the next three steps, a first-order error)
        if info[1] != dt:
            info[0] = 0.0
            info[1] = dt
        u_last = work.u_last
        for j in range(u.shape[0]):
            if u[j] != u_last[j]:
                info[0] = 0.0
                u_last[j] = u[j]
    if method == AB4 and info[0] >= 3.0:
        c = dt / 24.0
        for i in range(n):
            yt[i] = y[i] + c * (55.0 * k[i, 0] - 59.0 * hist[i, 0]
                                + 37.0 * hist[i, 1] - 9.0 * hist[i, 2])
    else:
        for i in range(n):
            yt[i] = y[i] + 0.5 * dt * k[i, 0]
        shift_trig(base, y, yt, trig)
        status = rhs_of_trig(yt, u, par, k[:, 1], trig, wi, loads, red)
        if status == STATUS_OK:
            for i in range(n):
                yt[i] = y[i] + 0.5 * dt * k[i, 1]
            shift_trig(base, y, yt, trig)
            status = rhs_of_trig(yt, u, par, k[:, 2], trig, wi, loads, red)
        if status == STATUS_OK:
            for i in range(n):
                yt[i] = y[i] + dt * k[i, 2]
            shift_trig(base, y, yt, trig)
            status = rhs_of_trig(yt, u, par, k[:, 3], trig, wi, loads, red)
        if status != STATUS_OK:
            out[OUT_STATUS] = status
            return status
        for i in range(n):
            yt[i] = y[i] + dt / 6.0 * (k[i, 0] + 2.0 * k[i, 1]
                                       + 2.0 * k[i, 2] + k[i, 3])
    if method == AB4:
        for i in range(n):
            hist[i, 2] = hist[i, 1]
            hist[i, 1] = hist[i, 0]
            hist[i, 0] = k[i, 0]
        info[0] = min(info[0] + 1.0, 3.0)
    if not _all_finite(yt) or (want_out and not _all_finite(out)):
        out[OUT_STATUS] = STATUS_NOT_FINITE
        return STATUS_NOT_FINITE
    # the integrated pitch and xi are within round-off of the solution:
    # Newton finishes the job (a large first correction means the step
    # crossed a singular configuration and is not trusted)
    # the trig of the new state: rotated from the step's start (a fraction
    # of the sines and cosines), fresh every TRIG_REFRESH steps so that
    # rounding cannot build up
    info[8] += 1.0
    if info[8] >= TRIG_REFRESH:
        info[8] = 0.0
        fill_trig(yt, base)
    else:
        shift_trig(base, y, yt, base)
    it = settle(yt, par, base, work.c, True)
    if it < 0:
        out[OUT_STATUS] = STATUS_NEWTON_FAILED
        return STATUS_NEWTON_FAILED
    for i in range(n):
        y[i] = yt[i]
    info[4] = 1.0
    info[5] = it
    info[6] = y[UPPER_LEAN]       # what base was computed with
    info[7] = y[YAW]
    return STATUS_OK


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
            states[k, i] = work.ystart[i]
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
        q[0] = states[k, LEAN]
        q[1] = states[k, PITCH]
        q[2] = states[k, STEER]
        q[3] = states[k, XI]
        q[4] = states[k, UPPER_LEAN]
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
        q[0] = states[k, LEAN]
        q[1] = states[k, PITCH]
        q[2] = states[k, STEER]
        q[3] = states[k, XI]
        q[4] = states[k, UPPER_LEAN]
        points(q, par, pts)
        low = np.inf
        for i in range(5):
            h = -pts[i, 2]
            if h < low:
                low = h
        out[k] = low
