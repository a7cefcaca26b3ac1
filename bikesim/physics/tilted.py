"""The flat model under tilted gravity (numba): the bicycle on a constant
incline, in the incline's own frame (``bikesim/physics/derive_tilted.py``
states the conventions and derives ``generated_eom/tilted.py``).

The constraints are the flat ones (the slope frame's plane is the ground),
so the state, its layout (``layout``: N_STATE 14, the same X, Y, YAW, ...)
and the numerical partitioning are those of the full equations
(``full_equations``); only the gravity of the generated equations differs.
X and Y are the rear contact's coordinates in the slope frame S (x uphill
along the slope, y level to its right, z down into it), YAW the heading
measured in S's plane from the uphill direction (positive: turned right).
``slope_angle`` (rad) is the rise of S's x axis; 0 gives the flat model.

A reference, not the riding path: no hot-path reduced equations, no trig
rotation; each state derivative takes the full 10x10 equations. It has no
rolling resistance (the flat model couples the rolling couples to the
dynamic normal forces, full_equations._couple_rolling; this reference does
not): compare it with the flat model at zero Crr.
"""

import numpy as np
from numba import njit

from bikesim.physics.core import apply_rheonomic, newton
from bikesim.physics.full_equations import _accelerations, _outputs, _partition, _reduce
from bikesim.physics.layout import (FRONT_WHEEL, HOT, INDEPENDENT, LEAN, LEAN_RATE,
                                    N_STATE, NEWTON_MAX_ITER, OUT_ENERGY, OUT_KINETIC,
                                    OUT_POTENTIAL, OUT_STATUS, PITCH, REAR_WHEEL,
                                    REAR_WHEEL_RATE, STATUS_NOT_FINITE, STATUS_OK, STATUS_SINGULAR,
                                    STEER, STEER_RATE, UPPER_LEAN, UPPER_LEAN_RATE,
                                    W_FW, W_LEAN, W_PITCH, W_RW, W_STEER, W_U1, W_U2,
                                    W_UL, W_XI, W_YAW, XI, X, Y, YAW)
from bikesim.physics.loads import assemble_loads, configuration, eom_loads
from bikesim._data.generated_eom.tilted import (eom_tilted, potential_energy_tilted,
                                                vertical_row_tilted)
from bikesim._data.generated_eom.whipple import contact

# the reference's own functions allocate their few small arrays: numba's
# reference counting on (the hot path's HOT switches it off)
REF = dict(cache=True, error_model="numpy")


@njit(**HOT)
def fill_slope(slope_angle, yaw, slope):
    """slope (4): sin and cos of the slope angle and of the heading, the
    generated functions' slope argument (SLOPE_NAMES)."""
    slope[0] = np.sin(slope_angle)
    slope[1] = np.cos(slope_angle)
    slope[2] = np.sin(yaw)
    slope[3] = np.cos(yaw)


@njit(**HOT)
def _equations(y, u, par, slope, work):
    """The full equations under tilted gravity at y, partitioned and
    reduced, the free accelerations solved (in work.acc, the speeds in
    work.w). Returns a status."""
    q, w, trig = work.q, work.w, work.trig
    configuration(y, q)
    for i in range(5):
        trig[i] = np.sin(q[i])
        trig[5 + i] = np.cos(q[i])
    if not _partition(y, par, work):
        return STATUS_SINGULAR
    assemble_loads(y, u, par, work.loads, np.sin(y[YAW]), np.cos(y[YAW]))
    eom_loads(work.loads, w[W_FW], work.eom_loads)
    eom_tilted(trig, slope, w, work.eom_loads, par, work.M, work.F, work.gamma)
    _reduce(par, work)
    return _accelerations(u, par, work.M4, work.F4, work.acc, work.fidx, work.sol,
                          work.A)


@njit(**REF)
def tilted_rhs(y, u, par, slope_angle, dy, work):
    """Time derivative of the state under tilted gravity.

    Parameters
    ----------
    y : ndarray
        State (N_STATE, layout), consistent (pitch and xi solved: newton()).
    u : ndarray
        Inputs (N_INPUT, layout IN_*), as core.rhs takes them.
    par : ndarray
        The model's parameters (Model.par).
    slope_angle : float
        Rise of the slope frame's x axis (rad).
    dy : ndarray
        Out: dy/dt (N_STATE).
    work : Work
        Scratch (layout.make_work()).

    Returns
    -------
    int
        STATUS_OK, or STATUS_SINGULAR.
    """
    slope = np.empty(4)
    fill_slope(slope_angle, y[YAW], slope)
    status = _equations(y, u, par, slope, work)
    if status != STATUS_OK:
        return status
    w, acc = work.w, work.acc
    cy, sy = np.cos(y[YAW]), np.sin(y[YAW])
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
    return STATUS_OK


@njit(**REF)
def tilted_outputs(y, u, par, slope_angle, out, work):
    """The outputs (N_OUT, layout OUT_*: contact forces, imposed torques,
    energies, speeds) of a consistent state y under tilted gravity. The
    potential is that of the heights above the slope frame's origin
    (generated potential_energy_tilted, with X along the slope). Returns a
    status (also in out[OUT_STATUS])."""
    slope = np.empty(4)
    fill_slope(slope_angle, y[YAW], slope)
    configuration(y, work.q)
    contact(work.q, par, work.c)          # the residuals, for the outputs
    status = _equations(y, u, par, slope, work)
    out[OUT_STATUS] = status
    if status != STATUS_OK:
        return status
    vertical_row_tilted(work.trig, slope, work.w, work.eom_loads, par, work.vrow)
    _outputs(u, par, work, out)
    pot = np.empty(1)
    potential_energy_tilted(work.trig, slope, y[X], par, pot)
    out[OUT_POTENTIAL] = pot[0]
    out[OUT_ENERGY] = out[OUT_KINETIC] + pot[0]
    return STATUS_OK


@njit(**REF)
def tilted_energy(y, u, par, slope_angle, work):
    """(kinetic, potential) energy (J) of a consistent state y under tilted
    gravity: 1/2 w_i' M4 w_i and the generated potential_energy_tilted."""
    slope = np.empty(4)
    fill_slope(slope_angle, y[YAW], slope)
    if _equations(y, u, par, slope, work) != STATUS_OK:
        return np.nan, np.nan
    M4, w = work.M4, work.w
    kin = 0.0
    for a in range(4):
        s = 0.0
        for b in range(4):
            s += M4[a, b] * w[INDEPENDENT[b]]
        kin += 0.5 * w[INDEPENDENT[a]] * s
    pot = np.empty(1)
    potential_energy_tilted(work.trig, slope, y[X], par, pot)
    return kin, pot[0]


@njit(**REF)
def _rk4_step(y, u, par, slope_angle, dt, k, yt, work):
    """One classic RK4 step of tilted_rhs from the consistent y into yt
    (k: N_STATE x 4 stage rates). Returns a status."""
    n = y.shape[0]
    status = tilted_rhs(y, u, par, slope_angle, k[:, 0], work)
    for stage in range(1, 4):
        if status != STATUS_OK:
            return status
        h = dt if stage == 3 else 0.5 * dt
        for i in range(n):
            yt[i] = y[i] + h * k[i, stage - 1]
        status = tilted_rhs(yt, u, par, slope_angle, k[:, stage], work)
    if status != STATUS_OK:
        return status
    for i in range(n):
        yt[i] = y[i] + dt / 6.0 * (k[i, 0] + 2.0 * k[i, 1] + 2.0 * k[i, 2] + k[i, 3])
        if not np.isfinite(yt[i]):
            return STATUS_NOT_FINITE
    return STATUS_OK


@njit(**REF)
def tilted_simulate(y, inputs, par, slope_angle, dt, states, energy, work):
    """RK4 under tilted gravity through inputs (n x N_INPUT) from y (changed
    in place), the contact constraints solved by Newton at every step's
    start and end (as core.step).

    states[k] (n + 1 rows) is the state at the start of step k, the last
    row the final state; energy[k] its total energy (J, kinetic plus
    tilted potential). Returns the steps completed (less than n if one
    failed)."""
    n = inputs.shape[0]
    k = np.empty((N_STATE, 4))
    yt = np.empty(N_STATE)
    for step in range(n + 1):
        u = inputs[min(step, n - 1)]
        if step < n:
            apply_rheonomic(y, u, par)
        if newton(y, par, work.q, work.c, NEWTON_MAX_ITER, False) < 0:
            return step
        for i in range(N_STATE):
            states[step, i] = y[i]
        kin, pot = tilted_energy(y, u, par, slope_angle, work)
        energy[step] = kin + pot
        if step == n:
            break
        if _rk4_step(y, u, par, slope_angle, dt, k, yt, work) != STATUS_OK:
            return step
        for i in range(N_STATE):
            y[i] = yt[i]
    return n

