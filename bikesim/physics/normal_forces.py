"""The wheels' normal forces of a state from the reduced equations (numba):
what the environments watch for a wheel lifting, at a sixth of the cost of
the outputs (core.outputs: the full equations and every multiplier).

The generated ``reduced_rolling`` gives, beside the reduced equations, the
normal forces as affine functions of the independent accelerations (``N =
Nrow a + N0 + Ng C``, rolling.py). It is taken for every bicycle here, a
tyre with no rolling arm included (its couple is zero, and reduced_rolling
is reduced() then those rows), the accelerations are the step's own
(core.rhs_of_reduced, with the rolling coupling where an arm is nonzero),
and rolling.normal_forces solves for N with the couples it carries. The
same forces as the outputs' OUT_REAR_NORMAL, OUT_FRONT_NORMAL to round-off
(reduced_rolling's sums contract to fused multiply-adds; a test holds them
to 1e-9 relative), N positive pressing the wheel on the ground.
"""

import numpy as np
from numba import njit

from bikesim._data.generated_eom.whipple import reduced_rolling
from bikesim.physics.core import fill_trig, rhs_inputs, rhs_of_reduced
from bikesim.physics.layout import (HOT, LEAN_RATE, P_ROLLING_FRONT, P_ROLLING_REAR,
                                    REAR_WHEEL_RATE, STATUS_OK, STEER_RATE, UPPER_LEAN_RATE)
from bikesim.physics.rolling import rolling_gain
from bikesim.physics.rolling_flat import N0_AT, NG_AT, NROW_AT


@njit(**HOT)
def normal_forces_of_state(y, u, par, trig, wi, loads, red, dy, out):
    """out[0:2]: the rear and front normal forces (N) of the state y under
    inputs u (work's trig, wi, loads, red and dy_outputs as scratch).
    Returns a status (a singular state leaves out NaN)."""
    fill_trig(y, trig)
    rhs_inputs(y, u, par, trig, wi, loads)
    reduced_rolling(trig, wi, loads, par, red)
    status = rhs_of_reduced(y, u, par, dy, trig, wi, red)
    if status != STATUS_OK:
        out[0] = np.nan
        out[1] = np.nan
        return status
    k_rear = rolling_gain(par[P_ROLLING_REAR], wi[2])
    k_front = rolling_gain(par[P_ROLLING_FRONT], red[21])
    a0, a1, a2, a3 = dy[LEAN_RATE], dy[STEER_RATE], dy[REAR_WHEEL_RATE], dy[UPPER_LEAN_RATE]
    r0 = (red[N0_AT] + red[NROW_AT] * a0 + red[NROW_AT + 1] * a1 + red[NROW_AT + 2] * a2
          + red[NROW_AT + 3] * a3)
    r1 = (red[N0_AT + 1] + red[NROW_AT + 4] * a0 + red[NROW_AT + 5] * a1
          + red[NROW_AT + 6] * a2 + red[NROW_AT + 7] * a3)
    # N = A^-1 (Nrow a + N0), A = I - Ng K (rolling.normal_forces, in scalars)
    a00 = 1.0 - red[NG_AT] * k_rear
    a01 = -red[NG_AT + 1] * k_front
    a10 = -red[NG_AT + 2] * k_rear
    a11 = 1.0 - red[NG_AT + 3] * k_front
    inv = 1.0 / (a00 * a11 - a01 * a10)
    out[0] = (a11 * r0 - a01 * r1) * inv
    out[1] = (a00 * r1 - a10 * r0) * inv
    return STATUS_OK
