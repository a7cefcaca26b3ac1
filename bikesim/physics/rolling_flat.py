"""Rolling resistance at the dynamic normal forces on flat ground: the
hot path's coupling in scalars (numba).

``core.rhs_of_trig`` takes the generated ``reduced_rolling`` where an arm
is nonzero (its out[24:46]: G, Nrow, N0, Ng, derive_rolling.py) and rewrites the reduced
equations as ``rolling.couple_rolling`` does (the couples ``k N``, ``k =
Crr r fade(rate)``, at the normal forces they themselves change), here on
the rows of the free accelerations only and in scalars, so that the small
solve stays in registers. The coupled matrix is not symmetric.
"""

from numba import njit

from bikesim.physics.layout import HOT
from bikesim.physics.rolling import gain

G_AT, NROW_AT, N0_AT, NG_AT = 24, 32, 40, 42   # derive_rolling.py


@njit(inline="always", **HOT)
def _row(red, i, h00, h01, h10, h11):
    """Row i of G K A^-1 (rolling.py's module docstring): (p0, p1)."""
    g0 = red[G_AT + 2 * i]
    g1 = red[G_AT + 2 * i + 1]
    return g0 * h00 + g1 * h10, g0 * h01 + g1 * h11


@njit(inline="always", **HOT)
def couple_rows(red, k_rear, k_front):
    """The change of rows 0-2 of M4 (all four columns) and of F4[0:3] that
    the rolling couples k N bring (red: reduced()'s out with rolling):
    returns (d00, d01, d02, d03, d10, ..., d23, e0, e1, e2) with M4 -= d,
    F4 += e."""
    h00, h01, h10, h11 = gain(red[NG_AT], red[NG_AT + 1], red[NG_AT + 2], red[NG_AT + 3],
                              k_rear, k_front)
    n0, n1 = red[N0_AT], red[N0_AT + 1]
    r0 = NROW_AT
    r1 = NROW_AT + 4
    p0, p1 = _row(red, 0, h00, h01, h10, h11)
    q0, q1 = _row(red, 1, h00, h01, h10, h11)
    s0, s1 = _row(red, 2, h00, h01, h10, h11)
    return (p0 * red[r0] + p1 * red[r1], p0 * red[r0 + 1] + p1 * red[r1 + 1],
            p0 * red[r0 + 2] + p1 * red[r1 + 2], p0 * red[r0 + 3] + p1 * red[r1 + 3],
            q0 * red[r0] + q1 * red[r1], q0 * red[r0 + 1] + q1 * red[r1 + 1],
            q0 * red[r0 + 2] + q1 * red[r1 + 2], q0 * red[r0 + 3] + q1 * red[r1 + 3],
            s0 * red[r0] + s1 * red[r1], s0 * red[r0 + 1] + s1 * red[r1 + 1],
            s0 * red[r0 + 2] + s1 * red[r1 + 2], s0 * red[r0 + 3] + s1 * red[r1 + 3],
            p0 * n0 + p1 * n1, q0 * n0 + q1 * n1, s0 * n0 + s1 * n1)
