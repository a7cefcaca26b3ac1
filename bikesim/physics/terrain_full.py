"""The terrain equations by the numeric path (numba): D and the LU of its
dependent columns, B and w (``_partition``), the generated 11x11 ``eom``
and its numeric reduction (``_reduce``). The outputs' multipliers need M,
F and the LU; the hot path (``terrain.terrain_rhs``) uses the generated
``reduced`` instead, and the tests hold the two to round-off."""

from numba import njit

from bikesim.physics.full_equations import _accelerations
from bikesim.physics.layout import (HOT, IN_SPEED_MODE, IN_STEER_MODE, IN_STEER_TORQUE,
                                    LEAN_RATE, LOAD_REAR_WHEEL, OUT_DRIVE_TORQUE,
                                    OUT_FRONT_LATERAL, OUT_FRONT_LONGITUDINAL,
                                    OUT_FRONT_NORMAL, OUT_HIP_TORQUE, OUT_REAR_LATERAL,
                                    OUT_REAR_LONGITUDINAL, OUT_REAR_NORMAL, OUT_STEER_TORQUE,
                                    REAR_WHEEL_RATE, STATUS_SINGULAR, STEER_RATE,
                                    UPPER_LEAN_RATE)
from bikesim.physics.linalg import lu_factor, lu_solve, lu_solve_transposed
from bikesim.physics.loads import eom_loads
from bikesim._data.generated_eom.terrain import constraint_jacobian, eom, vertical_row
from bikesim.physics.terrain_outputs import (L_FRONT_HEIGHT, L_FRONT_X, L_FRONT_Y, L_REAR_X,
                                             L_REAR_Y, _state_outputs, resolve_force)
from bikesim.physics.terrain_layout import N_ROWS, N_SPEEDS, T_DEPENDENT, T_FW, T_INDEPENDENT


@njit(**HOT)
def _partition(y, par, work):
    """D at the configuration (trig and jets filled), the LU of its
    dependent columns (work.Dd), B (w = B w_i) and w. False if singular."""
    D, Dd, piv, B, w, b = work.D, work.Dd, work.piv, work.B, work.w, work.scratch
    constraint_jacobian(work.trig, work.jc, work.jp, par, D)
    for i in range(N_ROWS):
        for j in range(N_ROWS):
            Dd[i, j] = D[i, T_DEPENDENT[j]]
    if not lu_factor(Dd, piv, N_ROWS):
        return False
    for j in range(4):
        col = T_INDEPENDENT[j]
        for i in range(N_ROWS):
            b[i] = -D[i, col]
        lu_solve(Dd, piv, b, N_ROWS)
        for i in range(N_SPEEDS):
            B[i, j] = 0.0
        B[col, j] = 1.0
        for i in range(N_ROWS):
            B[T_DEPENDENT[i], j] = b[i]
    wi0, wi1, wi2, wi3 = y[LEAN_RATE], y[STEER_RATE], y[REAR_WHEEL_RATE], y[UPPER_LEAN_RATE]
    for i in range(N_SPEEDS):
        w[i] = B[i, 0] * wi0 + B[i, 1] * wi1 + B[i, 2] * wi2 + B[i, 3] * wi3
    return True


@njit(**HOT)
def _reduce(work):
    """ca (w' = B w_i' + ca), M4 = B^T M B and F4 = B^T (F - M ca), using
    B's unit rows (the independent speeds), ca's zeros there and M's
    symmetry (B^T M ca = (M B)^T ca)."""
    M, F, B, ca, b, MB = work.M, work.F, work.B, work.ca, work.scratch, work.MB
    for i in range(N_ROWS):
        b[i] = -work.gamma[i]
    lu_solve(work.Dd, work.piv, b, N_ROWS)
    for i in range(N_SPEEDS):
        ca[i] = 0.0
    for i in range(N_ROWS):
        ca[T_DEPENDENT[i]] = b[i]
    for i in range(N_SPEEDS):
        for c in range(4):
            t = M[i, T_INDEPENDENT[c]]
            for k in range(N_ROWS):
                t += M[i, T_DEPENDENT[k]] * B[T_DEPENDENT[k], c]
            MB[i, c] = t
    for a in range(4):
        s = F[T_INDEPENDENT[a]]
        for k in range(N_ROWS):
            d = T_DEPENDENT[k]
            s += B[d, a] * F[d] - MB[d, a] * ca[d]
        work.F4[a] = s
        for c in range(a, 4):
            s = MB[T_INDEPENDENT[a], c]
            for k in range(N_ROWS):
                s += B[T_DEPENDENT[k], a] * MB[T_DEPENDENT[k], c]
            work.M4[a, c] = s
            work.M4[c, a] = s


@njit(**HOT)
def terrain_full_equations(y, u, par, work):
    """The full equations of y (trig, jets and loads filled, as
    terrain_rhs leaves them): D and its dependent LU, B and w
    (_partition), the 11x11 eom (M, F, gamma), ca, M4, F4 (_reduce) and
    the accelerations work.acc: the numeric path the outputs' multipliers
    need and the reduced equations' independent check. A status code."""
    if not _partition(y, par, work):
        return STATUS_SINGULAR
    w = work.w
    eom_loads(work.loads, w[T_FW], work.eom_loads)
    eom(work.trig, work.jc, work.jp, w, work.eom_loads, par, work.M, work.F, work.gamma)
    _reduce(work)
    return _accelerations(u, par, work.M4, work.F4, work.acc, work.fidx, work.sol, work.A)




@njit(**HOT)
def contact_forces_full(par, work, out):
    """The multipliers from the full accelerations work.wd (D_d^T lambda =
    (F - M w')_d, the u3 row for the rear's vertical), as contact forces."""
    M, F, wd, lam, r = work.M, work.F, work.wd, work.lam, work.r
    for i in range(N_SPEEDS):
        s = F[i]
        for j in range(N_SPEEDS):
            s -= M[i, j] * wd[j]
        r[i] = s
    for i in range(N_ROWS):
        lam[i] = r[T_DEPENDENT[i]]
    lu_solve_transposed(work.Dd, work.piv, lam, N_ROWS)
    vrow = work.vrow
    vertical_row(work.trig, work.jc, work.jp, work.w, work.eom_loads, par, vrow)
    s = vrow[N_SPEEDS]
    for j in range(N_SPEEDS):
        s -= vrow[j] * wd[j]
    jc, jp, pc = work.jc, work.jp, work.pc
    fz = -(s - lam[L_FRONT_HEIGHT])
    lo, la, no = resolve_force(-lam[L_REAR_X] + jc[1] * fz, -lam[L_REAR_Y] + jc[2] * fz, fz,
                               jc[1], jc[2], 1.0, 0.0)
    out[OUT_REAR_LONGITUDINAL], out[OUT_REAR_LATERAL], out[OUT_REAR_NORMAL] = lo, la, no
    fz = -lam[L_FRONT_HEIGHT]
    lo, la, no = resolve_force(-lam[L_FRONT_X] + jp[1] * fz, -lam[L_FRONT_Y] + jp[2] * fz,
                               fz, jp[1], jp[2], pc[4], -pc[3])
    out[OUT_FRONT_LONGITUDINAL], out[OUT_FRONT_LATERAL], out[OUT_FRONT_NORMAL] = lo, la, no


@njit(**HOT)
def terrain_outputs_full(y, u, par, out, work):
    """terrain_outputs by the numeric path (terrain_full_equations, the
    multipliers from D_d^T lambda = (F - M w')_d): the reference."""
    terrain_full_equations(y, u, par, work)
    w, B, ca, acc, M4, F4, wd = work.w, work.B, work.ca, work.acc, work.M4, work.F4, work.wd
    for i in range(N_SPEEDS):
        wd[i] = (B[i, 0] * acc[0] + B[i, 1] * acc[1] + B[i, 2] * acc[2]
                 + B[i, 3] * acc[3] + ca[i])
    tau = work.sol
    for a in range(1, 4):
        s = -F4[a]
        for b in range(4):
            s += M4[a, b] * acc[b]
        tau[a - 1] = s
    out[OUT_STEER_TORQUE] = tau[0] if u[IN_STEER_MODE] > 0.5 else u[IN_STEER_TORQUE]
    out[OUT_DRIVE_TORQUE] = tau[1] if u[IN_SPEED_MODE] > 0.5 else work.loads[LOAD_REAR_WHEEL]
    out[OUT_HIP_TORQUE] = tau[2]
    kin = 0.0
    for i in range(N_SPEEDS):
        s = 0.0
        for j in range(N_SPEEDS):
            s += work.M[i, j] * w[j]
        kin += 0.5 * w[i] * s
    contact_forces_full(par, work, out)
    _state_outputs(par, out, work, kin)
