"""The terrain model's outputs (numba): contact forces from the
multipliers (the generated reduced()'s rows of them, affine in the
accelerations), the torques of imposed coordinates, energy at the
terrain's height and the contact residuals, from the equations
``terrain_rhs`` left in the work. ``terrain_full.terrain_outputs_full`` is
the numeric path's (the tests' reference)."""

import numpy as np
from numba import njit

from bikesim.physics.layout import (HOT, IN_SPEED_MODE, IN_STEER_MODE, IN_STEER_TORQUE,
                                    LOAD_REAR_WHEEL, OUT_DRIVE_TORQUE, OUT_ENERGY,
                                    OUT_FRONT_LATERAL, OUT_FRONT_LONGITUDINAL,
                                    OUT_FRONT_NORMAL, OUT_FRONT_WHEEL_RATE, OUT_HIP_TORQUE,
                                    OUT_KINETIC, OUT_LATERAL_SPEED, OUT_LEAN_ACCEL,
                                    OUT_NEWTON_ITERATIONS, OUT_PITCH_RATE, OUT_POTENTIAL,
                                    OUT_REAR_LATERAL, OUT_REAR_LONGITUDINAL, OUT_REAR_NORMAL,
                                    OUT_REAR_WHEEL_ACCEL, OUT_RESIDUAL_HEIGHT,
                                    OUT_RESIDUAL_LOWEST, OUT_SPEED, OUT_STEER_ACCEL,
                                    OUT_STEER_TORQUE, OUT_XI_RATE, OUT_YAW_RATE)
from bikesim._data.generated_eom.terrain import contact, potential_energy, reduced
from bikesim.physics.terrain_rolling import has_rolling, rolling_couples
from bikesim.physics.terrain_layout import (T_FW, T_PITCH, T_U1, T_U2, T_XI, T_YAW,
                                            TH_NEWTON_UPDATES)

# slots of the multipliers (generated CONSTRAINT_NAMES)
L_REAR_X, L_REAR_Y, L_FRONT_X, L_FRONT_Y, L_REAR_TANGENT, L_FRONT_HEIGHT, \
    L_FRONT_TANGENT = range(7)


@njit(**HOT)
def resolve_force(fx, fy, fz, hx, hy, dx, dy):
    """A contact force on a wheel (A comps, N) at a surface point of
    gradient (hx, hy) (A axes) as (longitudinal, lateral, normal): the
    normal along the surface's upward normal (negative: the ground would
    have to pull, the wheel lifts off), the others in the tangent plane,
    longitudinal along the wheel's heading (dx, dy) (horizontal, A comps)
    lifted into it, lateral to its right."""
    nn = 1.0 / np.sqrt(hx * hx + hy * hy + 1.0)
    nx, ny, nz = hx * nn, hy * nn, nn          # unit normal, into the ground
    tz = -(hx * dx + hy * dy)
    tn = 1.0 / np.sqrt(dx * dx + dy * dy + tz * tz)
    tx, ty, tz = dx * tn, dy * tn, tz * tn
    lx, ly, lz = ny * tz - nz * ty, nz * tx - nx * tz, nx * ty - ny * tx
    return (fx * tx + fy * ty + fz * tz, fx * lx + fy * ly + fz * lz,
            -(fx * nx + fy * ny + fz * nz))


# reduced()'s rows of them (derive_terrain_reduced.LAM_ROWS): the contact
# forces' six, then the tangency rows' two (only in an 8-row array)
R_REAR_X, R_REAR_Y, R_FRONT_X, R_FRONT_Y, R_FRONT_HEIGHT, R_REAR_VERTICAL, \
    R_REAR_TANGENT, R_FRONT_TANGENT = range(8)
ROW_OF_MULTIPLIER = (R_REAR_X, R_REAR_Y, R_FRONT_X, R_FRONT_Y, R_REAR_TANGENT,
                     R_FRONT_HEIGHT, R_FRONT_TANGENT)


@njit(inline="always", **HOT)
def _row_value(L, i, acc, C):
    """Row i of L at the accelerations acc and couples C (0 beyond L)."""
    if i >= L.shape[0]:
        return 0.0
    return (L[i, 0] * acc[0] + L[i, 1] * acc[1] + L[i, 2] * acc[2] + L[i, 3] * acc[3]
            + L[i, 4] + L[i, 5] * C[0] + L[i, 6] * C[1])


@njit(**HOT)
def _contact_forces(work, out, L):
    """The contact forces from the multipliers' rows L (work.lamrows or
    work.lamstep: affine in the accelerations work.acc and the rolling
    couples; reduced()'s virtual columns): work.lam the seven multipliers
    in CONSTRAINT_NAMES' order (the tangency rows' zero where L has only
    the six rows of the contact forces: they vanish, moving no mass)."""
    acc, lam, C = work.acc, work.lam, work.couples
    rolling_couples(work, acc, C)
    for i in range(7):
        lam[i] = _row_value(L, ROW_OF_MULTIPLIER[i], acc, C)
    rear_vertical = _row_value(L, R_REAR_VERTICAL, acc, C)
    jc, jp, pc = work.jc, work.jp, work.pc
    fz = -rear_vertical
    lo, la, no = resolve_force(-lam[L_REAR_X] + jc[1] * fz, -lam[L_REAR_Y] + jc[2] * fz, fz,
                               jc[1], jc[2], 1.0, 0.0)
    out[OUT_REAR_LONGITUDINAL], out[OUT_REAR_LATERAL], out[OUT_REAR_NORMAL] = lo, la, no
    fz = -lam[L_FRONT_HEIGHT]
    lo, la, no = resolve_force(-lam[L_FRONT_X] + jp[1] * fz, -lam[L_FRONT_Y] + jp[2] * fz,
                               fz, jp[1], jp[2], pc[4], -pc[3])
    out[OUT_FRONT_LONGITUDINAL], out[OUT_FRONT_LATERAL], out[OUT_FRONT_NORMAL] = lo, la, no


@njit(**HOT)
def outputs_of_equations(y, u, par, out, work, L):
    """out (N_OUT) of the state y from the reduced equations and the
    multipliers' rows L reduced() left in work (lamrows or lamstep), the
    accelerations in work.acc: torques of the imposed coordinates, contact
    forces, energy (kinetic 0.5 wi' M4 wi + potential at the terrain's
    height), residuals."""
    acc, M4, M4c, F4c = work.acc, work.M4, work.M4c, work.F4c
    tau = work.sol
    for a in range(1, 4):
        s = -F4c[a]
        for b in range(4):
            s += M4c[a, b] * acc[b]
        tau[a - 1] = s
    out[OUT_STEER_TORQUE] = tau[0] if u[IN_STEER_MODE] > 0.5 else u[IN_STEER_TORQUE]
    out[OUT_DRIVE_TORQUE] = tau[1] if u[IN_SPEED_MODE] > 0.5 else work.loads[LOAD_REAR_WHEEL]
    out[OUT_HIP_TORQUE] = tau[2]
    wi = work.wi
    kin = 0.0
    for i in range(4):
        s = 0.0
        for j in range(4):
            s += M4[i, j] * wi[j]
        kin += 0.5 * wi[i] * s
    _contact_forces(work, out, L)
    _state_outputs(par, out, work, kin)


@njit(**HOT)
def _state_outputs(par, out, work, kin):
    """The residuals, energy, Newton count and speeds' outputs."""
    w, acc = work.w, work.acc
    con = work.con
    contact(work.trig, work.jc, work.jp, par, con)
    out[OUT_RESIDUAL_HEIGHT] = con[1]
    out[OUT_RESIDUAL_LOWEST] = con[0] if abs(con[0]) >= abs(con[2]) else con[2]
    pot = work.res
    potential_energy(work.trig, work.jc, par, pot)
    out[OUT_KINETIC] = kin
    out[OUT_POTENTIAL] = pot[0]
    out[OUT_ENERGY] = kin + pot[0]
    out[OUT_NEWTON_ITERATIONS] = work.history[TH_NEWTON_UPDATES]
    out[OUT_SPEED] = w[T_U1]
    out[OUT_LATERAL_SPEED] = w[T_U2]
    out[OUT_YAW_RATE] = w[T_YAW]
    out[OUT_PITCH_RATE] = w[T_PITCH]
    out[OUT_FRONT_WHEEL_RATE] = w[T_FW]
    out[OUT_XI_RATE] = w[T_XI]
    out[OUT_LEAN_ACCEL] = acc[0]
    out[OUT_STEER_ACCEL] = acc[1]
    out[OUT_REAR_WHEEL_ACCEL] = acc[2]


@njit(**HOT)
def terrain_outputs(y, u, par, out, work):
    """out (N_OUT) of the state y, right after terrain_rhs(y, ...) left its
    trig, jets, loads, speeds and accelerations in work: the reduced
    equations again with the multipliers' rows (and the rolling rows) (terrain_step's own start
    asks for them in its first stage instead), then outputs_of_equations."""
    nrm = work.nrm if has_rolling(par) else work.no_nrm
    reduced(work.trig, work.jc, work.jp, work.wi, work.loads, par, work.M4, work.F4, work.w,
            work.ca, work.B, nrm, work.lamrows)
    outputs_of_equations(y, u, par, out, work, work.lamrows)
