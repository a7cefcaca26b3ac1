"""Rolling resistance at the dynamic normal forces (numba).

Each wheel's rolling couple is ``C = k N`` with ``k = Crr r fade(rate)``
(m: the arm ``Crr r`` times the fade that lets a stopped wheel stay
stopped) and ``N`` the wheel's instantaneous normal force, which itself
depends on the accelerations. Everything is linear, so the coupling is
solved exactly, not lagged. The generated reduced equations give, beside
``M4 a = F4`` (a: the accelerations of the independent speeds; the
rolling couples NOT in F4):

* ``G`` (4x2): the generalised forces of a unit couple on each wheel
  (column 0 rear, 1 front) on the four independent speeds;
* the normal forces as affine functions of the accelerations, ``N = Nrow a
  + N0 + Ng C`` (Nrow 2x4, N0 2, Ng 2x2: rows rear, front; N in newtons,
  positive pressing the wheel on the ground).

With ``K = diag(k_rear, k_front)`` and ``A = I - Ng K``: ``N = A^-1 (Nrow a
+ N0)`` and the equations become ``(M4 - G K A^-1 Nrow) a = F4 + G K A^-1
N0`` (no longer symmetric). ``couple_rolling`` rewrites M4 and F4 so;
``normal_forces`` gives N once a is known.
"""

import numpy as np
from numba import njit

from bikesim._data.generated_eom.whipple import ROLLING_SLIP_RATE
from bikesim.physics.layout import HOT
from bikesim.physics.loads import saturate


@njit(inline="always", **HOT)
def rolling_gain(arm, rate):
    """k = arm fade(rate) (m): the couple per newton of normal force,
    faded in below ROLLING_SLIP_RATE of the wheel's rate relative to its
    frame (rad/s), as derive.py's fade, so a stopped wheel stays stopped."""
    return arm * saturate(rate / ROLLING_SLIP_RATE)


@njit(inline="always", **HOT)
def gain(ng00, ng01, ng10, ng11, k_rear, k_front):
    """H = K A^-1 (2x2, row-major h00, h01, h10, h11), A = I - Ng K, from
    Ng's entries (row-major): the coupling's one small inverse, in
    scalars (the flat hot path's rolling_flat.couple_rows takes it too)."""
    a00 = 1.0 - ng00 * k_rear
    a01 = -ng01 * k_front
    a10 = -ng10 * k_rear
    a11 = 1.0 - ng11 * k_front
    inv = 1.0 / (a00 * a11 - a01 * a10)
    # A^-1 = [a11 -a01; -a10 a00] / det, then rows scaled by K
    return (k_rear * a11 * inv, -k_rear * a01 * inv,
            -k_front * a10 * inv, k_front * a00 * inv)


@njit(**HOT)
def couple_rolling(M4, F4, G, Nrow, N0, Ng, k_rear, k_front):
    """M4 (4x4, both triangles) and F4 (4) in place: the equations with the
    rolling couples k N at the dynamic normal forces (module docstring)."""
    if k_rear == 0.0 and k_front == 0.0:
        return
    h00, h01, h10, h11 = gain(Ng[0, 0], Ng[0, 1], Ng[1, 0], Ng[1, 1], k_rear, k_front)
    for i in range(4):
        # (G K A^-1)[i, :]
        p0 = G[i, 0] * h00 + G[i, 1] * h10
        p1 = G[i, 0] * h01 + G[i, 1] * h11
        F4[i] += p0 * N0[0] + p1 * N0[1]
        for j in range(4):
            M4[i, j] -= p0 * Nrow[0, j] + p1 * Nrow[1, j]


@njit(**HOT)
def normal_forces(Nrow, N0, Ng, k_rear, k_front, acc, out):
    """out[0:2]: the rear and front normal forces (N) at the accelerations
    acc (4) of the independent speeds, with the couples they carry."""
    r0 = N0[0]
    r1 = N0[1]
    for j in range(4):
        r0 += Nrow[0, j] * acc[j]
        r1 += Nrow[1, j] * acc[j]
    a00 = 1.0 - Ng[0, 0] * k_rear
    a01 = -Ng[0, 1] * k_front
    a10 = -Ng[1, 0] * k_rear
    a11 = 1.0 - Ng[1, 1] * k_front
    inv = 1.0 / (a00 * a11 - a01 * a10)
    out[0] = (a11 * r0 - a01 * r1) * inv
    out[1] = (a00 * r1 - a10 * r0) * inv


def dense_reference(M4, F4, G, Nrow, N0, Ng, k_rear, k_front):
    """The same problem as one 6x6 dense solve in (a, N) (numpy; for the
    tests): returns (a, N)."""
    K = np.diag([k_rear, k_front])
    top = np.hstack([M4, -G @ K])
    bottom = np.hstack([-Nrow, np.eye(2) - Ng @ K])
    sol = np.linalg.solve(np.vstack([top, bottom]), np.concatenate([F4, N0]))
    return sol[:4], sol[4:]
