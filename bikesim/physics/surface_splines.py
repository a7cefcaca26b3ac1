"""Road profiles and height grids as smooth surfaces, in numba.

Two kinds of the surface interface (COMMON: a surface is a flat float64
array, ``surface[0]`` its kind; a jet function fills ``jet[0:10] = [h,
h_x, h_y, h_xx, h_xy, h_yy, h_xxx, h_xxy, h_xyy, h_yyy]`` at ground point
(x, y), m, frame N: x forward, y right, h the height above the datum, up
positive, the surface being z = -h):

PROFILE (3)
    A road along a straight line from ``origin`` with ``heading`` (rad,
    as yaw: 0 along x, positive turning right). At distance s along the
    line and r to its right, ``h = P(s) + cross_fall * r + sum of bumps(s)``.
    P is a uniform quintic B-spline (C4) in s; a speed bump is
    ``height * (1 - u^2)^4`` with ``u = (s - at) / (length / 2)`` inside
    ``|u| < 1`` and 0 outside, C3 at its ends (its first three
    derivatives vanish there). Before the first and past the last spline
    coefficient P is constant, smoothly: the coefficients are clamped.

GRID (4)
    A tensor-product quintic B-spline (C4 in x and y) with one coefficient
    per node of a regular grid (origin, spacing dx, dy). Outside the grid
    the coefficients are clamped to the edge's, so the surface goes on
    smoothly, constant across the edge (beyond a side, the height along
    that side; beyond a corner, the corner's).

Both are Schoenberg splines: the coefficients are the samples (of the
profile, of the grid's heights). That smooths (a kink of a piecewise
linear profile is rounded over three spacings either side, with no
overshoot), reproduces any straight line (PROFILE) and plane (GRID)
exactly (three spacings inside the ends, where no clamped
coefficient reaches), and departs from a smooth f by about ``0.25 * spacing^2 * f''``.

Array layouts (read by ``profile_jet``/``grid_jet``, built by
``profile``/``grid``)::

    PROFILE: [3, x0, y0, heading, cross_fall, s0, ds, n, cos(heading),
              sin(heading), 1/ds, c_0..c_n-1, m, (at, half_length, height) * m]
    GRID:    [4, x0, y0, dx, dy, nx, ny, c[0, 0], c[0, 1], .., c[nx-1, ny-1]]

(grid coefficients row by row: node (i, j) at (x0 + i dx, y0 + j dy)).
A profile carries its heading's cosine and sine and its spacing's
reciprocal: each jet would otherwise take a sine, a cosine and four
divisions, and a terrain step takes ten jets.
Imports nothing of the project but the numba options (layout.HOT).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numba
import numpy as np

from bikesim.physics.layout import HOT

PROFILE = 3
GRID = 4
JET_SIZE = 10
PROFILE_HEADER = 11       # kind, x0, y0, heading, cross_fall, s0, ds, n, cos, sin, 1/ds
GRID_HEADER = 7           # kind, x0, y0, dx, dy, nx, ny
MAX_COEFFICIENTS = 4_000_000   # one array's spline coefficients (32 MB)


def _quintic_basis_matrix() -> np.ndarray:
    """M[k, p]: on a cell, t in [0, 1), the weight of its k-th coefficient
    (k = 0..5, the coefficients i-2 .. i+3 of cell i) is sum_p M[k, p] t^p.

    From the centred cardinal quintic B-spline beta5(x) = 1/120 sum_q
    (-1)^q C(6, q) (x + 3 - q)_+^5, weight_k(t) = beta5(t + 2 - k), each
    expanded exactly in rationals."""
    out = np.zeros((6, 6))
    for k in range(6):
        coeff = [Fraction(0)] * 6
        for q in range(7):
            shift = Fraction(2 - k + 3 - q)       # (t + shift)_+^5 on the cell
            if shift < 0:
                continue                          # zero on all of t in [0, 1)
            sign = (-1) ** q * math.comb(6, q)
            for p in range(6):                    # binomial expansion of (t + shift)^5
                coeff[p] += sign * math.comb(5, p) * shift ** (5 - p)
        out[k] = [float(c / 120) for c in coeff]
    return out


BASIS = _quintic_basis_matrix()


@numba.njit(inline="always", **HOT)
def _weights(t, k):
    """(w, w', w'', w''') of the k-th coefficient's B-spline at t in
    [0, 1) of its cell, derivatives in t."""
    m0, m1, m2, m3, m4, m5 = (BASIS[k, 0], BASIS[k, 1], BASIS[k, 2], BASIS[k, 3],
                              BASIS[k, 4], BASIS[k, 5])
    w0 = m0 + t * (m1 + t * (m2 + t * (m3 + t * (m4 + t * m5))))
    w1 = m1 + t * (2.0 * m2 + t * (3.0 * m3 + t * (4.0 * m4 + t * 5.0 * m5)))
    w2 = 2.0 * m2 + t * (6.0 * m3 + t * (12.0 * m4 + t * 20.0 * m5))
    w3 = 6.0 * m3 + t * (24.0 * m4 + t * 60.0 * m5)
    return w0, w1, w2, w3


@numba.njit(inline="always", **HOT)
def _cell(u, n):
    """The cell index and the offset in it of u (coefficient units); far
    outside the coefficients the cell is clamped where the spline is
    already constant (t = 0 there), so a huge u costs nothing."""
    if u < -4.0:
        return -4, 0.0
    if u > n + 3.0:
        return n + 3, 0.0
    i = int(math.floor(u))
    return i, u - i


@numba.njit(inline="always", **HOT)
def _clamp(j, n):
    return 0 if j < 0 else (n - 1 if j > n - 1 else j)


@numba.njit(**HOT)
def spline_derivatives(surface, start, n, s0, inv_ds, s):
    """(P, P', P'', P''') at s of the uniform quintic B-spline whose n
    coefficients are surface[start:start + n], coefficient j at s0 + j ds
    (m; derivatives per m; inv_ds = 1 / ds), clamped beyond the ends."""
    i, t = _cell((s - s0) * inv_ds, n)
    # the cell's polynomial sum_p a_p t^p first (36 multiply-adds), then
    # it and its derivatives by Horner: fewer operations than the six
    # coefficients' four weights each (_weights)
    a0 = a1 = a2 = a3 = a4 = a5 = 0.0
    for k in range(6):
        c = surface[start + _clamp(i - 2 + k, n)]
        a0 += BASIS[k, 0] * c
        a1 += BASIS[k, 1] * c
        a2 += BASIS[k, 2] * c
        a3 += BASIS[k, 3] * c
        a4 += BASIS[k, 4] * c
        a5 += BASIS[k, 5] * c
    p0 = a0 + t * (a1 + t * (a2 + t * (a3 + t * (a4 + t * a5))))
    p1 = a1 + t * (2.0 * a2 + t * (3.0 * a3 + t * (4.0 * a4 + t * 5.0 * a5)))
    p2 = 2.0 * a2 + t * (6.0 * a3 + t * (12.0 * a4 + t * 20.0 * a5))
    p3 = 6.0 * a3 + t * (24.0 * a4 + t * 60.0 * a5)
    return p0, p1 * inv_ds, p2 * (inv_ds * inv_ds), p3 * (inv_ds * inv_ds * inv_ds)


@numba.njit(**HOT)
def bump_derivatives(at, half_length, height, s):
    """(b, b', b'', b''') at s of the speed bump height (1 - u^2)^4, u =
    (s - at) / half_length (m; derivatives per m); zero outside |u| < 1."""
    if not abs(s - at) < half_length:     # outside (no division for a bump far off)
        return 0.0, 0.0, 0.0, 0.0
    a = 1.0 / half_length
    u = (s - at) * a
    w = 1.0 - u * u
    w2 = w * w
    d0 = w2 * w2
    d1 = -8.0 * u * w2 * w
    d2 = -8.0 * w2 * w + 48.0 * u * u * w2
    d3 = 144.0 * u * w2 - 192.0 * u * u * u * w
    return height * d0, height * d1 * a, height * d2 * a * a, height * d3 * a * a * a


@numba.njit(**HOT)
def profile_jet(surface, x, y, jet):
    """The PROFILE surface's height and its derivatives to third order at
    (x, y) (m, frame N) into jet[0:10] (see the module's docstring)."""
    x0, y0, cross_fall = surface[1], surface[2], surface[4]
    s0, n = surface[5], int(surface[7])
    c, sn, inv_ds = surface[8], surface[9], surface[10]
    dx, dy = x - x0, y - y0
    s = c * dx + sn * dy              # along the road
    r = -sn * dx + c * dy             # to its right
    p0, p1, p2, p3 = spline_derivatives(surface, PROFILE_HEADER, n, s0, inv_ds, s)
    at = PROFILE_HEADER + n
    for b in range(int(surface[at])):
        q = at + 1 + 3 * b
        b0, b1, b2, b3 = bump_derivatives(surface[q], surface[q + 1], surface[q + 2], s)
        p0 += b0
        p1 += b1
        p2 += b2
        p3 += b3
    # h(s(x, y), r(x, y)) with s, r linear: ds/dx = c, ds/dy = sn,
    # dr/dx = -sn, dr/dy = c; the cross-fall is linear in r
    jet[0] = p0 + cross_fall * r
    jet[1] = p1 * c - cross_fall * sn
    jet[2] = p1 * sn + cross_fall * c
    jet[3] = p2 * c * c
    jet[4] = p2 * c * sn
    jet[5] = p2 * sn * sn
    jet[6] = p3 * c * c * c
    jet[7] = p3 * c * c * sn
    jet[8] = p3 * c * sn * sn
    jet[9] = p3 * sn * sn * sn


@numba.njit(**HOT)
def grid_jet(surface, x, y, jet):
    """The GRID surface's height and its derivatives to third order at
    (x, y) (m, frame N) into jet[0:10] (see the module's docstring)."""
    x0, y0, dx, dy = surface[1], surface[2], surface[3], surface[4]
    nx, ny = int(surface[5]), int(surface[6])
    i, tx = _cell((x - x0) / dx, nx)
    j, ty = _cell((y - y0) / dy, ny)
    # the six y weights (and derivatives) once, not once per row
    wy = (_weights(ty, 0), _weights(ty, 1), _weights(ty, 2), _weights(ty, 3),
          _weights(ty, 4), _weights(ty, 5))
    h00 = h10 = h01 = h20 = h11 = h02 = h30 = h21 = h12 = h03 = 0.0
    for k in range(6):
        a0, a1, a2, a3 = _weights(tx, k)
        row = GRID_HEADER + _clamp(i - 2 + k, nx) * ny
        # this row's sums over y: the weights of y and their derivatives
        r0 = r1 = r2 = r3 = 0.0
        for m in range(6):
            cv = surface[row + _clamp(j - 2 + m, ny)]
            b0, b1, b2, b3 = wy[m]
            r0 += b0 * cv
            r1 += b1 * cv
            r2 += b2 * cv
            r3 += b3 * cv
        h00 += a0 * r0
        h10 += a1 * r0
        h01 += a0 * r1
        h20 += a2 * r0
        h11 += a1 * r1
        h02 += a0 * r2
        h30 += a3 * r0
        h21 += a2 * r1
        h12 += a1 * r2
        h03 += a0 * r3
    ix, iy = 1.0 / dx, 1.0 / dy
    jet[0] = h00
    jet[1] = h10 * ix
    jet[2] = h01 * iy
    jet[3] = h20 * ix * ix
    jet[4] = h11 * ix * iy
    jet[5] = h02 * iy * iy
    jet[6] = h30 * ix * ix * ix
    jet[7] = h21 * ix * ix * iy
    jet[8] = h12 * ix * iy * iy
    jet[9] = h03 * iy * iy * iy


# --- constructors (Python)

def speed_bump(at: float, length: float, height: float) -> tuple:
    """A speed bump for ``profile``: centred ``at`` m along the road,
    ``length`` m long (where it is not zero) and ``height`` m high."""
    if not (length > 0 and math.isfinite(at) and math.isfinite(height)):
        raise ValueError("a speed bump needs a finite place and height and a length > 0")
    return (float(at), 0.5 * float(length), float(height))


def profile(origin, heading, s0, spacing, coefficients, cross_fall=0.0,
            bumps=()) -> np.ndarray:
    """A PROFILE surface array.

    Parameters
    ----------
    origin : (float, float)
        Where s = 0 and r = 0 is, m, frame N.
    heading : float
        The road line's direction, rad (as yaw).
    s0, spacing : float
        Where the first coefficient sits (m along the line) and the
        spacing of the coefficients (m, > 0).
    coefficients : array_like
        The quintic B-spline's coefficients, m (the profile's heights
        sampled at s0 + j spacing: see ``profile_from_points``).
    cross_fall : float
        Height change per metre to the road's right (m/m; 0.02 = 2 %
        falling to the left).
    bumps : sequence of tuple
        ``speed_bump(...)`` tuples.

    Returns
    -------
    numpy.ndarray (float64)
    """
    c = np.asarray(coefficients, float).ravel()
    if not (spacing > 0 and 1 <= len(c) <= MAX_COEFFICIENTS and np.all(np.isfinite(c))):
        raise ValueError("a profile needs 1 to MAX_COEFFICIENTS finite coefficients "
                         "and a spacing > 0")
    head = [PROFILE, origin[0], origin[1], heading, cross_fall, s0, spacing, len(c),
            math.cos(heading), math.sin(heading), 1.0 / spacing]
    b = np.asarray(bumps, float).reshape(-1, 3)
    return np.concatenate([np.array(head, float), c, [len(b)], b.ravel()])


def profile_from_points(distances, heights, spacing=2.0, origin=(0.0, 0.0),
                        heading=0.0, cross_fall=0.0, bumps=()) -> np.ndarray:
    """The PROFILE of a road through (distance, height) points, smoothed.

    The points are joined by straight lines (held level before the first
    and past the last), sampled every ``spacing`` m from three spacings
    before the first to three past the last, and the samples are the
    quintic B-spline's coefficients: the profile follows every straight
    stretch exactly and rounds each change of grade over about
    ``3 * spacing`` either side.

    Parameters
    ----------
    distances, heights : array_like
        m along the road (increasing) and m up.
    spacing : float
        The spline's knot spacing, m: the smoothing length.
    origin, heading, cross_fall, bumps
        As for ``profile``.
    """
    s = np.asarray(distances, float)
    h = np.asarray(heights, float)
    if len(s) < 1 or len(s) != len(h) or np.any(np.diff(s) <= 0):
        raise ValueError("a profile needs increasing distances, one height each")
    n = int(math.ceil((s[-1] - s[0]) / spacing)) + 7
    knots = s[0] - 3 * spacing + spacing * np.arange(n)
    return profile(origin, heading, knots[0], spacing, np.interp(knots, s, h),
                   cross_fall, bumps)


def grid(origin, spacing, heights) -> np.ndarray:
    """A GRID surface array.

    Parameters
    ----------
    origin : (float, float)
        Node (0, 0), m, frame N.
    spacing : float or (float, float)
        dx, dy between nodes, m (> 0).
    heights : array_like, shape (nx, ny)
        m up at node (i, j) = (x0 + i dx, y0 + j dy): the spline's
        coefficients (it passes near them, and through any plane exactly).
    """
    dx, dy = (spacing, spacing) if np.ndim(spacing) == 0 else spacing
    c = np.asarray(heights, float)
    if not (c.ndim == 2 and c.size <= MAX_COEFFICIENTS and min(c.shape) >= 1
            and dx > 0 and dy > 0 and np.all(np.isfinite(c))):
        raise ValueError("a grid needs a 2-D array of finite heights (at most "
                         "MAX_COEFFICIENTS) and spacings > 0")
    head = [GRID, origin[0], origin[1], dx, dy, c.shape[0], c.shape[1]]
    return np.concatenate([np.array(head, float), c.ravel()])


@numba.njit(**HOT)
def spline_jets(surface, xs, ys, out):
    """The jets of a PROFILE or GRID surface at many points: out[k, 0:10]
    at (xs[k], ys[k]) (for the scene and the course's builder: one call,
    not one per point)."""
    jet = out[0]
    for k in range(len(xs)):
        jet = out[k]
        if surface[0] == PROFILE:
            profile_jet(surface, xs[k], ys[k], jet)
        else:
            grid_jet(surface, xs[k], ys[k], jet)


def jets(surface, xs, ys) -> np.ndarray:
    """(n, 10) jets of a PROFILE or GRID surface at points (xs, ys), m."""
    xs = np.ascontiguousarray(xs, float).ravel()
    ys = np.ascontiguousarray(ys, float).ravel()
    if surface[0] not in (PROFILE, GRID):
        raise ValueError(f"surface kind {surface[0]:g}: jets() evaluates PROFILE and GRID")
    out = np.empty((len(xs), JET_SIZE))
    if len(xs):
        spline_jets(np.ascontiguousarray(surface, float), xs, ys, out)
    return out
