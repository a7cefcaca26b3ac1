"""The sines and cosines a step needs (numba): computed once, then rotated
by the small changes of the angles within and between steps (a rotation
costs a fraction of a sine and cosine)."""

import numpy as np
from numba import njit

from bikesim.physics.layout import HOT, LEAN, PITCH, STEER, UPPER_LEAN, XI, YAW

# the angles whose sines and cosines an RHS needs, in trig's order
# (generated TRIG_NAMES, then the heading for the position rates)
TRIG_ANGLES = np.array([LEAN, PITCH, STEER, XI, UPPER_LEAN])
SMALL_SHIFT = 0.1       # rad: below it sin/cos of a shift come from their series
TRIG_REFRESH = 64       # steps between fresh sines and cosines of the state
# the series of sin d and cos d (through d^9, d^8) as products with the
# coefficients: the quotients it had (d^2 / 6 ...) were eight divisions a
# rotation, and a core divides several times slower than it multiplies
# (shift_trig, six rotations: 0.057 -> 0.026 us)
S1, S2, S3, S4 = 1.0 / 6.0, 1.0 / 120.0, 1.0 / 5040.0, 1.0 / 362880.0
C1, C2, C3, C4 = 1.0 / 2.0, 1.0 / 24.0, 1.0 / 720.0, 1.0 / 40320.0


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
def rotate(s0, c0, d):
    """(sin, cos) of a + d from those of a: the angle-addition formulas
    with the series of sin d and cos d (to round-off for |d| < 0.1; a
    larger d is rare and gets its own sin and cos)."""
    if abs(d) >= SMALL_SHIFT:
        sd, cd = np.sin(d), np.cos(d)
    else:
        d2 = d * d
        sd = d - d * d2 * (S1 - d2 * (S2 - d2 * (S3 - d2 * S4)))
        cd = 1.0 - d2 * (C1 - d2 * (C2 - d2 * (C3 - d2 * C4)))
    return s0 * cd + c0 * sd, c0 * cd - s0 * sd


@njit(**HOT)
def shift_trig(base, y, yt, trig):
    """trig of the state yt from base, the trig of y: within a step the
    angles move little, and a rotation costs a fraction of a sin/cos."""
    for i in range(5):
        a = TRIG_ANGLES[i]
        trig[i], trig[5 + i] = rotate(base[i], base[5 + i], yt[a] - y[a])
    trig[10], trig[11] = rotate(base[10], base[11], yt[YAW] - y[YAW])
