"""Ground surfaces z = -h(x, y) for the terrain model (numba): each a flat
float64 array whose slot 0 is its kind code, evaluated by ``height_jet``.

``height_jet(surface, x, y, jet)`` fills jet[0:10] = [h, h_x, h_y, h_xx,
h_xy, h_yy, h_xxx, h_xxy, h_xyy, h_yyy] at the ground point (x, y) (m,
frame N: x forward at zero heading, y right): h is the height above the
datum (m, up positive), the derivatives are with respect to N's x and y.
The terrain equations need up to the third derivatives (the acceleration
of a rolling contact follows the surface's curvature's rate).

Kinds (the array layout after the kind code):

* FLAT = 0: h = 0; no data.
* INCLINE = 1: [angle, direction, h_x, h_y]: h = tan(angle) (cos(b) x +
  sin(b) y), a plane rising at ``angle`` (rad) towards the heading ``b``
  (rad); h_x, h_y = tan(angle) (cos(b), sin(b)), its gradient, computed
  once (a jet is asked for twice an RHS).
* BUMPS = 2: [n, power, reach, (x, y, height, radius) * n]: a sum of
  compact bumps height (1 - r^2 / radius^2)^power for r < radius (r the
  distance to the bump's centre), zero beyond: C^(power - 1) across the
  rim, so power >= 4 for the C3 the equations need. The bumps are sorted
  by x and reach is the largest radius, so an evaluation visits only those
  within reach of its x (a bisection), not every bump.

PROFILE = 3 (a road profile with cross-fall and speed bumps) and GRID = 4
(a height grid) are ``surface_splines``'s (their layouts are documented
there); height_jet dispatches to them.
"""

import numpy as np
from numba import njit

from bikesim.physics.surface_splines import grid_jet, profile_jet

FLAT, INCLINE, BUMPS, PROFILE, GRID = 0, 1, 2, 3, 4
N_JET = 10
BUMP_FIELDS = 4          # x, y, height, radius per bump
BUMPS_DATA = 4           # where the bumps' fields start (after kind, n, power, reach)
MIN_BUMP_POWER = 4       # C3: the equations use third derivatives


@njit(cache=True, _nrt=False, error_model="numpy")
def _incline_jet(surface, x, y, jet):
    hx, hy = surface[3], surface[4]
    for k in range(N_JET):
        jet[k] = 0.0
    jet[0] = hx * x + hy * y
    jet[1] = hx
    jet[2] = hy


@njit(cache=True, _nrt=False, error_model="numpy")
def _bumps_jet(surface, x, y, jet):
    """Sum of (1 - s)^p bumps, s = r^2 / R^2: the chain rule through s,
    whose second derivatives are 2 / R^2 on the diagonal and whose third
    vanish."""
    for k in range(N_JET):
        jet[k] = 0.0
    n = int(surface[1])
    p = surface[2]
    reach = surface[3]
    lo, hi = 0, n                    # the first bump with centre x >= x - reach
    while lo < hi:
        mid = (lo + hi) // 2
        if surface[BUMPS_DATA + BUMP_FIELDS * mid] < x - reach:
            lo = mid + 1
        else:
            hi = mid
    for i in range(lo, n):
        base = BUMPS_DATA + BUMP_FIELDS * i
        if surface[base] > x + reach:
            break
        dx = x - surface[base]
        dy = y - surface[base + 1]
        height = surface[base + 2]
        inv = 1.0 / (surface[base + 3] * surface[base + 3])
        s = (dx * dx + dy * dy) * inv
        if s >= 1.0:
            continue
        e = 1.0 - s
        e3 = e              # e^(p - 3), p an integer >= 4: products, not pow
        for _ in range(int(p) - 4):
            e3 = e3 * e
        g3 = -p * (p - 1.0) * (p - 2.0) * height * e3
        g2 = p * (p - 1.0) * height * e3 * e
        g1 = -p * height * e3 * e * e
        g0 = height * e3 * e * e * e
        sx, sy, ss = 2.0 * dx * inv, 2.0 * dy * inv, 2.0 * inv
        jet[0] += g0
        jet[1] += g1 * sx
        jet[2] += g1 * sy
        jet[3] += g2 * sx * sx + g1 * ss
        jet[4] += g2 * sx * sy
        jet[5] += g2 * sy * sy + g1 * ss
        jet[6] += g3 * sx * sx * sx + 3.0 * g2 * sx * ss
        jet[7] += g3 * sx * sx * sy + g2 * sy * ss
        jet[8] += g3 * sx * sy * sy + g2 * sx * ss
        jet[9] += g3 * sy * sy * sy + 3.0 * g2 * sy * ss


@njit(cache=True, _nrt=False, error_model="numpy")
def height_jet(surface, x, y, jet):
    """jet[0:10]: the height h (m) and its derivatives up to the third in
    N's x and y at the ground point (x, y) (m), for any kind of surface
    (see the module docstring). An unknown kind gives NaN."""
    kind = int(surface[0])
    if kind == FLAT:
        for k in range(N_JET):
            jet[k] = 0.0
    elif kind == INCLINE:
        _incline_jet(surface, x, y, jet)
    elif kind == BUMPS:
        _bumps_jet(surface, x, y, jet)
    elif kind == PROFILE:
        profile_jet(surface, x, y, jet)
    elif kind == GRID:
        grid_jet(surface, x, y, jet)
    else:
        for k in range(N_JET):
            jet[k] = np.nan


def flat() -> np.ndarray:
    """Level ground at the datum (h = 0)."""
    return np.array([float(FLAT)])


def incline(angle: float, direction: float = 0.0) -> np.ndarray:
    """A plane through the origin rising at ``angle`` (rad; a grade G is
    atan(G)) towards the heading ``direction`` (rad, 0 = N's x, positive
    to the right)."""
    if not np.isfinite(angle) or abs(angle) >= np.pi / 2:
        raise ValueError(f"incline angle = {angle!r} rad: expected |angle| < pi/2")
    t = np.tan(angle)
    return np.array([float(INCLINE), float(angle), float(direction),
                     t * np.cos(direction), t * np.sin(direction)])


def bumps(centres, heights, radii, power: int = MIN_BUMP_POWER) -> np.ndarray:
    """Compact bumps height (1 - r^2 / radius^2)^power, summed.

    Parameters
    ----------
    centres : array_like, (n, 2)
        The bumps' centres (m, frame N).
    heights : array_like, (n,)
        Their heights (m; negative for a dip).
    radii : array_like, (n,)
        Their radii (m, > 0): each is zero beyond its radius.
    power : int
        The shape's exponent, >= 4 (the shape is C^(power - 1) at its rim;
        the equations need C3).
    """
    centres = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
    heights = np.broadcast_to(np.asarray(heights, dtype=np.float64), (len(centres),))
    radii = np.broadcast_to(np.asarray(radii, dtype=np.float64), (len(centres),))
    if int(power) != power or power < MIN_BUMP_POWER:
        raise ValueError(f"bump power = {power!r}: expected an integer >= {MIN_BUMP_POWER}")
    if not (np.all(np.isfinite(centres)) and np.all(np.isfinite(heights))
            and np.all(np.isfinite(radii)) and np.all(radii > 0)):
        raise ValueError("bumps: centres and heights must be finite and radii > 0")
    order = np.argsort(centres[:, 0], kind="stable")   # the evaluation bisects in x
    data = np.column_stack([centres, heights, radii])[order].ravel()
    reach = float(np.max(radii)) if len(radii) else 0.0
    return np.concatenate([[float(BUMPS), float(len(centres)), float(power), reach], data])
