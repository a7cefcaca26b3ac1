"""The full equations (numba): the mass matrix, the constraint Jacobian and
a numerical partitioning, then the multipliers: what the outputs (contact
forces, the torques of imposed coordinates, energy) need. The stepping
loop's hot path is the generated reduced equations (``core.rhs``); this
path is evaluated only where outputs are asked for, and a test holds the
two to round-off of each other. The rolling couples at the dynamic normal
forces are solved here on their own (``_couple_rolling``: the multipliers'
normal forces and superposition), not with the reduced path's terms."""

import numpy as np
from numba import njit

from bikesim.physics.compiled_only import compiled_only
from bikesim.physics.layout import *  # noqa: F401,F403  (the array layouts)
from bikesim.physics.layout import (CA_ROWS, DEPENDENT, FRONT_DEPENDENT, HOT,
                                    INDEPENDENT, B_ROWS, P_ROLLING_FRONT,
                                    P_ROLLING_REAR, P_RR)
from bikesim.physics.linalg import lu_factor, lu_solve, lu_solve_transposed, solve_small
from bikesim.physics.loads import assemble_loads, configuration, eom_loads
from bikesim.physics.rolling import rolling_gain
from bikesim._data.generated_eom.whipple import (constraint_jacobian, eom, potential_energy,
                                                rolling_jacobian, vertical_row)


@compiled_only
def _accelerations(u, par, M4, F4, acc, fidx, sol, A):
    """Imposed accelerations, then M4 acc = F4 for the free ones (lean
    always, steer and rear wheel unless imposed; upper lean is always
    imposed): the outputs' path (rhs solves in scalars)."""
    steer_imposed = u[IN_STEER_MODE] > 0.5
    speed_imposed = u[IN_SPEED_MODE] > 0.5
    acc[0] = 0.0
    acc[1] = u[IN_STEER_ACCEL] if steer_imposed else 0.0
    acc[2] = u[IN_SPEED_RATE] / par[P_RR] if speed_imposed else 0.0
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


@compiled_only
def _partition(y, par, work):
    """B and w (w = B w_i) at y, with the front block's LU in work.Df.
    The rear rows are explicit (u2 = 0, u1 = rR (rear_wheel' - pitch')),
    so only the front block (4x4 in yaw', pitch', front_wheel', xi') needs
    a factorisation. D has no upper-lean column (the upper body touches no
    contact): B[:, 3] = e_upper_lean. False if the block is singular."""
    D, B, w, scratch, trig = work.D, work.B, work.w, work.scratch, work.trig
    constraint_jacobian(trig, par, D)
    rR = par[P_RR]
    Df, pf = work.Df, work.pf
    for i in range(4):
        row = 2 + i
        du1 = D[row, W_U1]
        for j in range(4):
            Df[i, j] = D[row, FRONT_DEPENDENT[j]]
        Df[i, 1] -= rR * du1
    if not lu_factor(Df, pf, 4):
        return False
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
    return True


@compiled_only
def _reduce(par, work):
    """ca (the dependent accelerations' part that does not depend on
    w_i') and the reduced system M4 a = F4 + tau, with r = F - M ca.
    Columns 0..2 of B are nonzero only on the rows in B_ROWS; column 3 is
    e_upper_lean."""
    M, F, B, ca, M4, F4 = work.M, work.F, work.B, work.ca, work.M4, work.F4
    scratch = work.scratch
    for i in range(4):
        scratch[i] = -work.gamma[2 + i]
    lu_solve(work.Df, work.pf, scratch, 4)
    for i in range(10):
        ca[i] = 0.0
    for i in range(4):
        ca[FRONT_DEPENDENT[i]] = scratch[i]
    ca[W_U1] = -par[P_RR] * ca[W_PITCH]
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


@njit(**HOT)
def full_rhs(y, u, par, dy, out, want_out, work):
    """Time derivative dy of the state y under inputs u, through the full
    mass matrix and a numerical partitioning: what the outputs need.

    With want_out, also fills out (torques, contact forces, energy...);
    that needs work.c from project() at this y. Returns a status code
    (STATUS_OK when the solve succeeded)."""
    q, w, acc, loads, trig = work.q, work.w, work.acc, work.loads, work.trig
    configuration(y, q)
    for i in range(5):
        trig[i] = np.sin(q[i])
        trig[5 + i] = np.cos(q[i])
    if not _partition(y, par, work):
        return STATUS_SINGULAR
    # the loads, and the front brake as a torque (the front wheel's rate
    # is in w now) for the generated full equations
    cy = np.cos(y[YAW])
    sy = np.sin(y[YAW])
    assemble_loads(y, u, par, loads, sy, cy)
    torques = work.eom_loads
    eom_loads(loads, w[W_FW], torques)
    eom(trig, w, torques, par, work.M, work.F, work.gamma)
    rolling = par[P_ROLLING_REAR] != 0.0 or par[P_ROLLING_FRONT] != 0.0
    if want_out or rolling:
        vertical_row(trig, w, torques, par, work.vrow)
    _reduce(par, work)
    if rolling:
        status = _couple_rolling(u, par, work)
    else:
        status = _accelerations(u, par, work.M4, work.F4, acc, work.fidx, work.sol, work.A)
    if status != STATUS_OK:
        return status

    # Derivatives of the state.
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
        _outputs(u, par, work, out)
    return STATUS_OK


@compiled_only
def _full_accelerations(work):
    """work.wd: the full accelerations w' = B acc + ca."""
    B, acc, ca, wd = work.B, work.acc, work.ca, work.wd
    for i in range(10):
        wd[i] = (B[i, 0] * acc[0] + B[i, 1] * acc[1] + B[i, 2] * acc[2]
                 + B[i, 3] * acc[3] + ca[i])


@compiled_only
def _solved_normal_forces(u, par, work, extra_rear, extra_front):
    """The normal forces (N: rear, front) with the generalised forces of
    rolling couples extra_rear, extra_front (N m; work.rolling[0:20] their
    unit forces) added to work.F, which keeps them: the reduced system
    again, its accelerations (work.acc) and the multipliers (work.lam).
    Returns (status, rear, front)."""
    F, jac = work.F, work.rolling
    for i in range(10):
        F[i] += jac[i] * extra_rear + jac[10 + i] * extra_front
    _reduce(par, work)
    status = _accelerations(u, par, work.M4, work.F4, work.acc, work.fidx, work.sol, work.A)
    if status != STATUS_OK:
        return status, 0.0, 0.0
    _full_accelerations(work)
    return status, _multipliers(par, work), work.lam[4]


@compiled_only
def _couple_rolling(u, par, work):
    """The rolling couples C = k N at the normal forces N they change
    (physics/rolling.py), on the full equations: N is affine in C, so
    three solves at C = 0, (1, 0), (0, 1) (each leaves its couples in F;
    the next takes them back out) give N = N(0) + T C, then (I - K T) C =
    K N(0) and a last solve with those couples in F (work.F keeps them:
    the outputs' multipliers are at them)."""
    rolling_jacobian(work.trig, par, work.rolling)
    k_rear = rolling_gain(par[P_ROLLING_REAR], work.w[W_RW])
    k_front = rolling_gain(par[P_ROLLING_FRONT], work.w[W_FW])
    status, n_rear, n_front = _solved_normal_forces(u, par, work, 0.0, 0.0)
    if status != STATUS_OK:
        return status
    status, t00, t10 = _solved_normal_forces(u, par, work, 1.0, 0.0)
    status, t01, t11 = _solved_normal_forces(u, par, work, -1.0, 1.0)
    if status != STATUS_OK:
        return status
    t00, t10, t01, t11 = t00 - n_rear, t10 - n_front, t01 - n_rear, t11 - n_front
    a00, a01 = 1.0 - k_rear * t00, -k_rear * t01
    a10, a11 = -k_front * t10, 1.0 - k_front * t11
    det = a00 * a11 - a01 * a10
    c_rear = (a11 * k_rear * n_rear - a01 * k_front * n_front) / det
    c_front = (a00 * k_front * n_front - a10 * k_rear * n_rear) / det
    work.rolling[20] = c_rear
    work.rolling[21] = c_front
    return _solved_normal_forces(u, par, work, c_rear, c_front - 1.0)[0]


@compiled_only
def _multipliers(par, work):
    """The multipliers (work.lam), from work.wd (the full accelerations)
    and work.F; returns the rear normal force (N)."""
    lam, wd, vrow, M, F = work.lam, work.wd, work.vrow, work.M, work.F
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
    rR = par[P_RR]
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
    return s - lam[4]


@compiled_only
def _contact_forces(par, work, out):
    """The multipliers, from work.wd (the full accelerations), as the
    contact forces of out (N)."""
    lam, c = work.lam, work.c
    out[OUT_REAR_NORMAL] = _multipliers(par, work)
    out[OUT_REAR_LONGITUDINAL] = -lam[0]
    out[OUT_REAR_LATERAL] = -lam[1]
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


@compiled_only
def _outputs(u, par, work, out):
    """Multipliers -> contact forces; torques of imposed coordinates;
    energy. Called once per step, from the first RK4 stage."""
    w, acc = work.w, work.acc
    M4, F4, c = work.M4, work.F4, work.c
    steer_imposed = u[IN_STEER_MODE] > 0.5
    speed_imposed = u[IN_SPEED_MODE] > 0.5
    _full_accelerations(work)
    # tau = M4 a - F4: the torque an imposed coordinate needs
    tau = work.sol
    for a in range(1, 4):
        s = -F4[a]
        for b in range(4):
            s += M4[a, b] * acc[b]
        tau[a - 1] = s
    out[OUT_STEER_TORQUE] = tau[0] if steer_imposed else u[IN_STEER_TORQUE]
    out[OUT_DRIVE_TORQUE] = tau[1] if speed_imposed else work.loads[LOAD_REAR_WHEEL]
    out[OUT_HIP_TORQUE] = tau[2]
    # T = 1/2 w^T M w with w = B w_i: the reduced matrix gives it directly
    kin = 0.0
    for a in range(4):
        ia = INDEPENDENT[a]
        s = 0.0
        for b in range(4):
            s += M4[a, b] * w[INDEPENDENT[b]]
        kin += 0.5 * w[ia] * s
    _contact_forces(par, work, out)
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

