"""The eigenvalues of many linear bicycles at once, as the roots of their
characteristic quartics.

The eigenvalues of x' = A(v) x (linear.py) are the roots of
det(M s^2 + v C1 s + g K0 + v^2 K2) = a4 s^4 + a3 s^3 + a2 s^2 + a1 s + a0,
whose coefficients follow from the 2x2 matrices in closed form. Ferrari's
solution, vectorised over every bicycle and speed and polished by Newton's
method, costs a sweep's grid a fraction of one LAPACK call per matrix
(about 4 us each here). Every root is checked (its residual, and Vieta's
sum and product of the four); a point that fails any check, a multiple
root's neighbourhood for one, is solved by numpy's eigvals instead. At
standstill (a3 = a1 = 0) the quartic is a quadratic in s^2 and is solved as
one, so the roots come in exact pairs +-s there, as they are.
"""

from __future__ import annotations

import numpy as np

POLISH = 3          # Newton steps on each root
TOLERANCE = 1e-12   # of a root's residual and of Vieta's checks, relative
_UNITY = np.array([1.0, -0.5 + 0.8660254037844386j, -0.5 - 0.8660254037844386j])


def _cross(X, Y):
    """d/dt det(X + t Y) at t = 0, of 2x2 matrices (..., 2, 2)."""
    return (X[..., 0, 0] * Y[..., 1, 1] + X[..., 1, 1] * Y[..., 0, 0]
            - X[..., 0, 1] * Y[..., 1, 0] - X[..., 1, 0] * Y[..., 0, 1])


def _det(X):
    return X[..., 0, 0] * X[..., 1, 1] - X[..., 0, 1] * X[..., 1, 0]


def coefficients(M, C1, K0, K2, g, speeds):
    """(a4, a3, a2, a1, a0), each (bicycles, speeds), of the bicycles'
    matrices (bicycles, 2, 2) and gravities (bicycles,)."""
    v = np.asarray(speeds, dtype=float)[None, :, None, None]
    M = M[:, None]
    C = v * C1[:, None]
    K = g[:, None, None, None] * K0[:, None] + v * v * K2[:, None]
    a4 = np.broadcast_to(_det(M), C.shape[:2])
    return a4, _cross(M, C), _cross(M, K) + _det(C), _cross(C, K), _det(K)


def roots(a4, a3, a2, a1, a0):
    """(roots (..., 4) complex, good (...) bool): the quartics' roots and
    where they passed every check (elsewhere they are not to be used)."""
    b, c, d, e = a3 / a4, a2 / a4, a1 / a4, a0 / a4
    # the depressed quartic y^4 + p y^2 + q y + r, s = y - b / 4
    p = c - 0.375 * b * b
    q = d - 0.5 * b * c + 0.125 * b ** 3
    r = e - 0.25 * b * d + b * b * c / 16.0 - 3.0 * b ** 4 / 256.0
    # Ferrari's resolvent cubic m^3 + p m^2 + (p^2 / 4 - r) m - q^2 / 8,
    # its real root m > 0 (Cardano)
    A2, A1, A0 = p, 0.25 * p * p - r, -0.125 * q * q
    Q = (3.0 * A1 - A2 * A2) / 9.0
    R = (9.0 * A2 * A1 - 27.0 * A0 - 2.0 * A2 ** 3) / 54.0
    S = np.power(R + np.sqrt((Q ** 3 + R * R).astype(complex)), 1.0 / 3.0)
    nonzero = np.abs(S) > 0
    T = np.where(nonzero, -Q / np.where(nonzero, S, 1.0), 0.0)
    ms = S[..., None] * _UNITY + T[..., None] * np.conj(_UNITY) - (A2 / 3.0)[..., None]
    imag = np.abs(ms.imag)
    real = (imag <= 1e-7 * (1.0 + np.abs(ms))) | (imag == imag.min(axis=-1, keepdims=True))
    m = np.maximum(np.where(real, ms.real, -np.inf).max(axis=-1), 0.0)
    root2m = np.sqrt(2.0 * m)
    biquadratic = (q == 0.0) | (root2m == 0.0)
    k = q / np.where(biquadratic, 1.0, 2.0 * root2m)
    y = np.empty(b.shape + (4,), complex)
    for i, sign in enumerate((1.0, -1.0)):      # y^2 + sign root2m y + p/2 + m - sign k
        B, C = sign * root2m, 0.5 * p + m - sign * k
        disc = np.sqrt((B * B - 4.0 * C).astype(complex))
        y[..., 2 * i], y[..., 2 * i + 1] = 0.5 * (-B + disc), 0.5 * (-B - disc)
    if biquadratic.any():                       # y^4 + p y^2 + r: y^2 = z
        pp, rr = p[biquadratic], r[biquadratic]
        z = np.sqrt((pp * pp - 4.0 * rr).astype(complex))
        z1, z2 = np.sqrt(0.5 * (-pp + z)), np.sqrt(0.5 * (-pp - z))
        y[biquadratic] = np.stack([z1, -z1, z2, -z2], axis=-1)
    s = y - (0.25 * b)[..., None]
    b4, c4, d4, e4 = (t[..., None] for t in (b, c, d, e))
    polish = ~biquadratic[..., None]            # the pairs +-s are exact as they are
    for _ in range(POLISH):
        f = (((s + b4) * s + c4) * s + d4) * s + e4
        df = ((4.0 * s + 3.0 * b4) * s + 2.0 * c4) * s + d4
        step = polish & (df != 0)
        s = np.where(step, s - f / np.where(step, df, 1.0), s)
    f = (((s + b4) * s + c4) * s + d4) * s + e4
    size = abs(s)
    bound = (((size + abs(b4)) * size + abs(c4)) * size + abs(d4)) * size + abs(e4)
    scale = 1.0 + size.max(axis=-1)
    good = ((abs(f) <= TOLERANCE * bound).all(axis=-1)
            & (abs(s.sum(axis=-1) + b) <= TOLERANCE * scale)
            & (abs(np.prod(s, axis=-1) - e) <= TOLERANCE * scale ** 4))
    return s, good


def eigenvalues(M, C1, K0, K2, g, speeds, state_matrices):
    """(bicycles, speeds, 4) eigenvalues: the quartics' roots, and numpy's
    eigvals of state_matrices() (its (bicycles, speeds, 4, 4) A) where a
    root failed its checks."""
    s, good = roots(*coefficients(M, C1, K0, K2, g, speeds))
    if not good.all():
        s[~good] = np.linalg.eigvals(state_matrices()[~good])
    return s
