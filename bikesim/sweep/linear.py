"""The linear task: a bicycle's stability over a range of speeds.

From the closed-form Meijaard matrices of the bicycle (physics/closed_form.py;
the tests hold them to the model's own linearisation, which ``bikesim
eig`` uses, for every shipped bicycle), with the rider's upper body held
upright. The eigenvalues on the speed grid find where things change; each
change is then solved for (scipy's brentq) on the same functions ``bikesim
eig`` uses, so a row agrees with ``eig`` on that bicycle.

Figures (m/s; None where the range has no such speed):

* ``weave_speed``: the first speed where the weave's real part changes
  sign (turns negative: the weave becomes stable);
* ``capsize_speed``: the first where the capsize root changes sign (turns
  positive);
* ``self_stable_min`` and ``self_stable_max``: the first band of speeds
  where every eigenvalue decays; ``stable_at_top`` is True where that band
  reaches the top of the range (``self_stable_max`` is then the range's
  end, not the band's).
"""

from __future__ import annotations

import math

import numpy as np

from bikesim.physics.closed_form import canonical_matrices
from bikesim.physics.linear import LinearBicycle

FIGURES = ("weave_speed", "capsize_speed", "self_stable_min", "self_stable_max",
           "stable_at_top")


def _state_matrices(lin: LinearBicycle, speeds):
    minv = np.linalg.inv(lin.M)
    v = np.asarray(speeds, dtype=float)[:, None, None]
    A = np.zeros((len(speeds), 4, 4))
    A[:, 0, 2] = A[:, 1, 3] = 1.0
    A[:, 2:, :2] = -minv @ (lin.g * lin.K0 + v * v * lin.K2)
    A[:, 2:, 2:] = -minv @ (v * lin.C1)
    return A


def mode_table(lin: LinearBicycle, speeds):
    """(weave real part, capsize root, largest real part) at each speed,
    labelled as LinearBicycle.modes labels them: weave the complex pair
    oscillating fastest (NaN below its bifurcation), capsize the larger of
    the other two real roots (NaN where capsize and castor merge)."""
    ev = np.linalg.eigvals(_state_matrices(lin, speeds))
    tol = 1e-9 * np.maximum(1.0, np.abs(ev).max(axis=1))
    is_complex = np.abs(ev.imag) > tol[:, None]
    n_complex = is_complex.sum(axis=1)
    fastest = np.argmax(np.abs(ev.imag), axis=1)
    weave = np.where(n_complex >= 2, ev.real[np.arange(len(ev)), fastest], np.nan)
    reals = np.sort(np.where(is_complex, np.nan, ev.real), axis=1)   # NaN last
    capsize = np.where(n_complex <= 2, reals[:, 1], np.nan)
    return weave, capsize, ev.real.max(axis=1)


def _root(f, a, b):
    from scipy.optimize import brentq
    fa, fb = f(a), f(b)
    if fa == 0.0:
        return float(a)
    if fb == 0.0:
        return float(b)
    return float(brentq(f, a, b, xtol=1e-13, rtol=4 * np.finfo(float).eps, maxiter=200))


def _first_change(values, speeds, f):
    """The first sign change of values (NaN: undefined) on the grid,
    solved on f; None if there is none."""
    for k in range(len(values) - 1):
        a, b = values[k], values[k + 1]
        if a == 0.0:
            return float(speeds[k])
        if math.isfinite(a) and math.isfinite(b) and (a > 0) != (b > 0):
            try:
                return _root(f, speeds[k], speeds[k + 1])
            except ValueError:       # undefined inside the interval: the grid's guess
                return float(speeds[k] + (speeds[k + 1] - speeds[k]) * a / (a - b))
    return None


def stability(bicycle, speeds) -> dict:
    """The figures of one bicycle (a physics.parameters.Bicycle)."""
    lin = LinearBicycle(*canonical_matrices(bicycle), g=bicycle.g)
    speeds = np.asarray(speeds, dtype=float)
    weave, capsize, largest = mode_table(lin, speeds)

    def weave_re(v):
        return lin.modes(v).get("weave", complex(np.nan)).real

    def capsize_root(v):
        m = lin.modes(v)
        return m["capsize"] if "pair_im" not in m else np.nan

    def decay(v):
        return float(np.linalg.eigvals(lin.A(v)).real.max())

    out = dict(weave_speed=_first_change(weave, speeds, weave_re),
               capsize_speed=_first_change(capsize, speeds, capsize_root),
               self_stable_min=None, self_stable_max=None, stable_at_top=False)
    stable = largest < 0.0
    if stable.any():
        first = int(np.argmax(stable))
        last = first
        while last + 1 < len(speeds) and stable[last + 1]:
            last += 1
        out["self_stable_min"] = (float(speeds[0]) if first == 0 else
                                  _root(decay, speeds[first - 1], speeds[first]))
        if last == len(speeds) - 1:
            out["self_stable_max"], out["stable_at_top"] = float(speeds[-1]), True
        else:
            out["self_stable_max"] = _root(decay, speeds[last], speeds[last + 1])
    return out
