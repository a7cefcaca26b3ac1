"""Interpolating cubic splines, natural or periodic, in numpy.

The same splines as ``scipy.interpolate.CubicSpline(t, y, bc_type="natural"
| "periodic")`` (tests/test_course.py holds them to 1e-12 of it). They are
here because importing scipy.interpolate costs about 0.5 s, the whole of a
course's load-time budget, for a tridiagonal solve.

The spline is written with its second derivatives M at the knots: on
[t_i, t_i+1], with h = t_i+1 - t_i, a = (t_i+1 - u)/h and b = 1 - a,

    S(u) = a y_i + b y_i+1 + ((a^3 - a) M_i + (b^3 - b) M_i+1) h^2 / 6

and continuity of S' gives the tridiagonal (cyclic, when periodic) system
for M. Natural: M = 0 at both ends. Periodic: y[-1] == y[0].
"""

from __future__ import annotations

import numpy as np


def _thomas(lower, diag, upper, rhs):
    """Solve a tridiagonal system (lower[0] and upper[-1] unused)."""
    n = len(diag)
    c = np.empty(n)
    d = np.empty(n)
    c[0] = upper[0] / diag[0]
    d[0] = rhs[0] / diag[0]
    for i in range(1, n):
        m = diag[i] - lower[i] * c[i - 1]
        c[i] = upper[i] / m if i < n - 1 else 0.0
        d[i] = (rhs[i] - lower[i] * d[i - 1]) / m
    x = np.empty(n)
    x[-1] = d[-1]
    for i in range(n - 2, -1, -1):
        x[i] = d[i] - c[i] * x[i + 1]
    return x


class CubicSpline:
    """S(u) and its first two derivatives: ``spline(u, nu)``, nu in 0, 1, 2."""

    def __init__(self, t, y, bc_type="natural"):
        t = np.asarray(t, dtype=float)
        y = np.asarray(y, dtype=float)
        h = np.diff(t)
        if len(t) < 2 or len(t) != len(y) or np.any(h <= 0):
            raise ValueError("a spline needs increasing knots and one value each")
        slope = np.diff(y) / h
        if bc_type == "natural":
            m = np.zeros(len(t))
            if len(t) > 2:
                lower = h[:-1].copy()
                upper = h[1:].copy()
                diag = 2.0 * (h[:-1] + h[1:])
                m[1:-1] = _thomas(lower, diag, upper, 6.0 * np.diff(slope))
        elif bc_type == "periodic":
            if y[-1] != y[0]:
                raise ValueError("a periodic spline needs y[-1] == y[0]")
            # unknowns M_0 .. M_n-1 (M_n = M_0), row i couples i-1, i, i+1 mod n
            n = len(h)
            h_prev = np.roll(h, 1)
            diag = 2.0 * (h_prev + h)
            rhs = 6.0 * (slope - np.roll(slope, 1))
            if n == 2:
                a = np.array([[diag[0], h_prev[0] + h[0]], [h_prev[1] + h[1], diag[1]]])
                m = np.linalg.solve(a, rhs)
            else:
                # Sherman-Morrison: the corners h_prev[0] (row 0, col n-1) and
                # h[n-1] (row n-1, col 0) as a rank-one update of a tridiagonal
                gamma = -diag[0]
                d = diag.copy()
                d[0] -= gamma
                d[-1] -= h[-1] * h_prev[0] / gamma
                x = _thomas(h_prev, d, h, rhs)
                u = np.zeros(n)
                u[0], u[-1] = gamma, h[-1]
                z = _thomas(h_prev, d, h, u)
                v0, vn = 1.0, h_prev[0] / gamma
                m = x - z * (v0 * x[0] + vn * x[-1]) / (1.0 + v0 * z[0] + vn * z[-1])
            m = np.append(m, m[0])
        else:
            raise ValueError(f"bc_type must be 'natural' or 'periodic', not {bc_type!r}")
        self.t, self.y, self.h, self.m = t, y, h, m

    def __call__(self, u, nu=0):
        u = np.asarray(u, dtype=float)
        t, y, h, m = self.t, self.y, self.h, self.m
        i = np.clip(np.searchsorted(t, u, side="right") - 1, 0, len(h) - 1)
        hi = h[i]
        a = (t[i + 1] - u) / hi
        b = (u - t[i]) / hi
        if nu == 0:
            return (a * y[i] + b * y[i + 1]
                    + ((a ** 3 - a) * m[i] + (b ** 3 - b) * m[i + 1]) * hi * hi / 6.0)
        if nu == 1:
            return ((y[i + 1] - y[i]) / hi
                    + (-(3.0 * a * a - 1.0) * m[i] + (3.0 * b * b - 1.0) * m[i + 1]) * hi / 6.0)
        if nu == 2:
            return a * m[i] + b * m[i + 1]
        raise ValueError(f"nu must be 0, 1 or 2, not {nu!r}")
