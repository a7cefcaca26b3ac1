"""The linear task: a bicycle's stability over a range of speeds.

From the closed-form Meijaard matrices of the bicycle (physics/closed_form.py;
the tests hold them to the model's own linearisation, which ``bikesim
eig`` uses, for every shipped bicycle), with the rider's upper body held
upright. The eigenvalues on the speed grid find where things change; each
change is then solved for, so a row agrees with ``eig`` on that bicycle.

Figures (m/s; None where the range has no such speed):

* ``weave_speed``: the first speed where the weave's real part changes
  sign (turns negative: the weave becomes stable). At standstill the
  roots come in pairs +-s, so a weave pair there is on the imaginary axis:
  0 where it is stable from rest on, else the search starts at the next
  speed;
* ``capsize_speed``: the first where the capsize root changes sign (turns
  positive);
* ``self_stable_min`` and ``self_stable_max``: the first band of speeds
  where every eigenvalue decays; ``stable_at_top`` is True where that band
  reaches the top of the range (``self_stable_max`` is then the range's
  end, not the band's).

How, fast enough for a sweep of 10,000 bicycles:

* the grid's eigenvalues of a whole chunk of bicycles are the roots of
  their characteristic quartics, solved together (``quartic``), with
  numpy's eigvals wherever a root fails its checks;
* each change is found on a polynomial first (``crossing_polynomials``): a
  real root passes through zero where the quartic's constant term does, a
  complex pair crosses the imaginary axis where the Hurwitz determinant H3
  vanishes (Orlando's formula: H3 is a multiple of the product of every
  two roots' sum; both are quadratics in v^2), and two real roots merge
  into a pair, so the modes' labels move, where the discriminant does. A
  polynomial's root is kept only where the figure itself, on the
  eigenvalues, changes sign within ``CHECK`` m/s of it (one eigenvalue
  call checks them all), then refined by one secant step;
* elsewhere (a label that jumps between two pairs, say) a search on the
  eigenvalues finds the first change (``_sections``).

``stability(..., polynomials=False)`` takes numpy's eigvals and the search
alone: the reference the tests hold the fast path to.
"""

from __future__ import annotations

import math

import numpy as np

from bikesim.physics.closed_form import canonical_matrices
from bikesim.physics.linear import LinearBicycle
from bikesim.sweep import quartic

FIGURES = ("weave_speed", "capsize_speed", "self_stable_min", "self_stable_max",
           "stable_at_top")


def _matrices(lins):
    """The bicycles' M, C1, K0, K2 (bicycles, 2, 2) and g (bicycles,)."""
    return (*(np.array([getattr(lin, k) for lin in lins]) for k in ("M", "C1", "K0", "K2")),
            np.array([lin.g for lin in lins], dtype=float))


def _state_matrices(M, C1, K0, K2, g, speeds):
    """A of x' = A x for each bicycle at each speed: (bicycles, speeds,
    4, 4)."""
    minv = np.linalg.inv(M)[:, None]
    v = np.asarray(speeds, dtype=float)[None, :, None, None]
    A = np.zeros((len(M), v.shape[1], 4, 4))
    A[..., 0, 2] = A[..., 1, 3] = 1.0
    A[..., 2:, :2] = -minv @ (g[:, None, None, None] * K0[:, None] + v * v * K2[:, None])
    A[..., 2:, 2:] = -minv @ (v * C1[:, None])
    return A


def _labels(ev):
    """(weave real part, capsize root, largest real part) of eigenvalues
    ev (..., 4): see mode_table."""
    tol = 1e-9 * np.maximum(1.0, np.abs(ev).max(axis=-1))
    is_complex = np.abs(ev.imag) > tol[..., None]
    n_complex = is_complex.sum(axis=-1)
    fastest = np.argmax(np.abs(ev.imag), axis=-1)[..., None]
    weave = np.where(n_complex >= 2, np.take_along_axis(ev.real, fastest, -1)[..., 0], np.nan)
    reals = np.sort(np.where(is_complex, np.nan, ev.real), axis=-1)   # NaN last
    capsize = np.where(n_complex <= 2, reals[..., 1], np.nan)
    return weave, capsize, ev.real.max(axis=-1)


QUARTICS_FROM = 64   # points: fewer cost less through numpy's eigvals (quartic's fixed cost)


POINTS_AT_ONCE = 40_000   # (bicycle, speed) points a call solves together: tens of MB


def mode_tables(lins, speeds, quartics=True):
    """mode_table of each bicycle, all at once (quartic.eigenvalues from
    QUARTICS_FROM points, unless not quartics), in slices of speeds of at
    most POINTS_AT_ONCE points (a fine grid must not take the memory of a
    chunk times its speeds): three arrays of shape (bicycles, speeds)."""
    speeds = np.asarray(speeds, dtype=float)
    matrices = _matrices(lins)
    step = max(1, POINTS_AT_ONCE // max(1, len(lins)))
    if len(speeds) > step:
        slices = [mode_tables(lins, speeds[i:i + step], quartics)
                  for i in range(0, len(speeds), step)]
        return tuple(np.concatenate(column, axis=1) for column in zip(*slices))
    if not quartics or len(lins) * len(speeds) < QUARTICS_FROM:
        return _labels(np.linalg.eigvals(_state_matrices(*matrices, speeds)))
    return _labels(quartic.eigenvalues(*matrices, speeds,
                                       lambda: _state_matrices(*matrices, speeds)))


def mode_table(lin: LinearBicycle, speeds):
    """(weave real part, capsize root, largest real part) at each speed,
    labelled as LinearBicycle.modes labels them: weave the complex pair
    oscillating fastest (NaN below its bifurcation), capsize the larger of
    the other two real roots (NaN where capsize and castor merge)."""
    return tuple(t[0] for t in mode_tables([lin], speeds))


CHECK = 1e-10   # m/s: a polynomial's root is kept where the eigenvalues change sign this near
WEAVE_ZERO = 5e-13   # 1/s: a real part this small is zero (LinearBicycle.modes rounds to 12 decimals)


def crossing_polynomials(lin: LinearBicycle):
    """(pair_sum, constant, discriminant) as functions of the speed v: zero
    where two eigenvalues sum to zero (a complex pair on the imaginary axis:
    H3 / v^2 of the characteristic polynomial a4 s^4 + ... + a0, by
    Orlando's formula a multiple of the product of s_i + s_j over every two
    roots), where one eigenvalue is zero (a0; both quadratics in v^2), and
    where two are equal (the quartic's discriminant, a multiple of the
    product of (s_i - s_j)^2: where two real roots merge into a pair, and
    the modes' labels move)."""
    M, C1, K0, K2, g = lin.M, lin.C1, lin.K0, lin.K2, lin.g

    def cross(X, Y):            # d/dt det(X + t Y) at t = 0, of 2x2 matrices
        return float(X[0, 0] * Y[1, 1] + X[1, 1] * Y[0, 0] - X[0, 1] * Y[1, 0]
                     - X[1, 0] * Y[0, 1])

    def det(X):
        return float(X[0, 0] * X[1, 1] - X[0, 1] * X[1, 0])

    a4 = det(M)
    c3 = cross(M, C1)                                    # a3 = v c3
    a2_0, a2_u = g * cross(M, K0), cross(M, K2) + det(C1)
    c1_0, c1_u = g * cross(C1, K0), cross(C1, K2)        # a1 = v c1
    a0_0, a0_u, a0_uu = g * g * det(K0), g * cross(K0, K2), det(K2)

    def constant(v):
        u = v * v
        return a0_0 + u * (a0_u + u * a0_uu)

    def pair_sum(v):
        u = v * v
        c1 = c1_0 + u * c1_u
        return c3 * (a2_0 + u * a2_u) * c1 - a4 * c1 * c1 - c3 * c3 * constant(v)

    def discriminant(v):
        u = v * v
        a, b, c, d, e = a4, v * c3, a2_0 + u * a2_u, v * (c1_0 + u * c1_u), constant(v)
        return (256 * a**3 * e**3 - 192 * a**2 * b * d * e**2 - 128 * a**2 * c**2 * e**2
                + 144 * a**2 * c * d**2 * e - 27 * a**2 * d**4 + 144 * a * b**2 * c * e**2
                - 6 * a * b**2 * d**2 * e - 80 * a * b * c**2 * d * e + 18 * a * b * c * d**3
                + 16 * a * c**4 * e - 4 * a * c**3 * d**2 - 27 * b**4 * e**2
                + 18 * b**3 * c * d * e - 4 * b**3 * d**3 - 4 * b**2 * c**3 * e
                + b**2 * c**2 * d**2)

    return pair_sum, constant, discriminant


SECTIONS = 16       # speeds a step of the search on the eigenvalues looks at
RESOLUTION = 1e-13  # m/s: where that search stops


def _sections(figure, a, b, fa, fb):
    """The first speed in [a, b] where figure (its values at an array of
    speeds) changes sign, fa and fb its values at a and b (finite, of
    opposite signs): each step evaluates SECTIONS - 1 speeds inside in one
    eigenvalue call and keeps the first part where it changes sign (a
    speed where it is NaN, undefined, is passed over), down to RESOLUTION;
    a jump of a mode's label is found as a root is. Then one secant step
    between the two values left."""
    while b - a > RESOLUTION:
        xs = np.linspace(a, b, SECTIONS + 1)[1:-1]
        fs = figure(xs)
        keep = np.isfinite(fs)
        X = np.concatenate(([a], xs[keep], [b]))
        F = np.concatenate(([fa], fs[keep], [fb]))
        if (F[1:-1] == 0.0).any():
            return float(X[1 + int(np.argmax(F[1:-1] == 0.0))])
        k = int(np.argmax((F[:-1] > 0) != (F[1:] > 0)))
        if X[k] == a and X[k + 1] == b:        # undefined in between: no nearer
            break
        a, b, fa, fb = X[k], X[k + 1], F[k], F[k + 1]
    return float(a - fa * (b - a) / (fb - fa))


def _first_part(values):
    """k of the first part [k, k + 1] of the grid where values change sign
    (or values[k] is 0; NaN: undefined); None if none."""
    a, b = values[:-1], values[1:]
    hits = np.flatnonzero((a == 0.0) | (np.isfinite(a) & np.isfinite(b) & ((a > 0) != (b > 0))))
    return int(hits[0]) if len(hits) else None


def _solve(lin, speeds, table, parts, polynomials) -> dict:
    """{figure: the speed} of parts {figure: (column of mode_table, k,
    polynomials)}, each the part [k, k + 1] of the grid where that column
    of table (mode_table on the grid) changes sign: on a polynomial that
    changes sign there, kept where the column changes sign within CHECK of
    its root (all of them checked in one eigenvalue call, then one secant
    step on the two values), else by _sections on the eigenvalues."""
    from scipy.optimize import brentq
    tried = []                                     # (figure, lo, hi)
    for name, (column, k, polys) in parts.items():
        a, b = speeds[k], speeds[k + 1]
        for p in polys if polynomials else ():
            if p(a) * p(b) < 0.0:
                r = brentq(p, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
                tried.append((name, max(a, r - CHECK), min(b, r + CHECK)))
    found = {}
    if tried:
        checks = mode_table(lin, [v for _, lo, hi in tried for v in (lo, hi)])
        for j, (name, lo, hi) in enumerate(tried):
            f_lo, f_hi = checks[parts[name][0]][2 * j:2 * j + 2]
            if (name not in found and math.isfinite(f_lo) and math.isfinite(f_hi)
                    and (f_lo > 0) != (f_hi > 0)):
                found[name] = float(lo - f_lo * (hi - lo) / (f_hi - f_lo))
    for name, (column, k, _) in parts.items():
        if name not in found:
            def figure(vs, column=column):
                return mode_table(lin, vs)[column]
            found[name] = _sections(figure, speeds[k], speeds[k + 1],
                                    table[column][k], table[column][k + 1])
    return found


def stability(bicycle, speeds, polynomials=True) -> dict:
    """The figures of one bicycle (a physics.parameters.Bicycle);
    ``polynomials=False`` uses numpy's eigvals alone, on the grid too (the
    reference the tests hold the polynomials and quartics to)."""
    return stability_many([bicycle], speeds, polynomials)[0]


def stability_many(bicycles, speeds, polynomials=True) -> list:
    """stability of each bicycle, the eigenvalues on the grid of them all
    in one call (a sweep's chunk: the same figures, bit for bit, as one at
    a time)."""
    lins = [LinearBicycle(*canonical_matrices(b), g=b.g) for b in bicycles]
    speeds = np.asarray(speeds, dtype=float)
    tables = mode_tables(lins, speeds, quartics=polynomials)
    return [_figures(lin, speeds, [t[i] for t in tables], polynomials)
            for i, lin in enumerate(lins)]


def _figures(lin, speeds, table, polynomials) -> dict:
    weave, capsize, largest = table
    pair_sum, constant, discriminant = crossing_polynomials(lin)
    out = dict(weave_speed=None, capsize_speed=None, self_stable_min=None,
               self_stable_max=None, stable_at_top=False)
    parts = {}
    if speeds[0] == 0.0 and abs(weave[0]) <= WEAVE_ZERO and len(speeds) > 1:
        # at standstill the roots come in pairs +-s, so a weave pair is on
        # the imaginary axis: its real part is zero there, and the sign it
        # leaves with is the next speed's (stable from rest: 0; unstable:
        # the search starts at the next speed), as LinearBicycle.weave_speed
        weave = weave.copy()
        weave[0] = 0.0 if weave[1] < 0.0 else np.nan
    for name, values, column, polys in (
            ("weave_speed", weave, 0, (pair_sum,)),
            ("capsize_speed", capsize, 1, (constant, discriminant))):
        k = _first_part(values)
        if k is None:
            continue
        if values[k] == 0.0 or values[k + 1] == 0.0:
            out[name] = float(speeds[k if values[k] == 0.0 else k + 1])
        else:
            parts[name] = (column, k, polys)
    stable = largest < 0.0
    if stable.any():
        first = int(np.argmax(stable))
        last = first
        while last + 1 < len(speeds) and stable[last + 1]:
            last += 1
        band = (pair_sum, constant)
        if first == 0:
            out["self_stable_min"] = float(speeds[0])
        else:
            parts["self_stable_min"] = (2, first - 1, band)
        if last == len(speeds) - 1:
            out["self_stable_max"], out["stable_at_top"] = float(speeds[-1]), True
        else:
            parts["self_stable_max"] = (2, last, band)
    out.update(_solve(lin, speeds, table, parts, polynomials))
    return out
