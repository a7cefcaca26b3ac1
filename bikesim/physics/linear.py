"""Linearisation of the nonlinear model about upright straight running.

The linear equations come from the same nonlinear model the simulator
integrates, by central finite differences (with Richardson extrapolation) of
its accelerations, at imposed constant speed. In Meijaard et al. 2007 form

    M q'' + v C1 q' + (g K0 + v^2 K2) q = f,   q = [roll, steer],
    f = [roll torque, steer torque],

bikesim's lean and steer are Meijaard's phi and delta (same axes and signs,
see ``bikesim/physics/conventions.py``), so no sign change is needed: ``TO_MEIJAARD``
below is that (identity) map, kept explicit and tested.
"""

from __future__ import annotations

import math

import numpy as np

from bikesim.physics import core
from bikesim.physics.model import Inputs, Model

# q_meijaard = TO_MEIJAARD * q_bikesim, element-wise: [lean, steer]
TO_MEIJAARD = np.array([1.0, 1.0])

_STEP = 1e-4


def _whipple(model: Model) -> Model:
    """The model without its resistances (air drag, rolling resistance):
    Meijaard's form has no place for them (the drag's v^2 would not be a
    constant K2 or C1), and steady straight running with them is no
    equilibrium; the linear analysis is the resistance-free bicycle's."""
    import dataclasses

    from bikesim.physics.resistance import NO_RESISTANCE
    if model.params.resistance == NO_RESISTANCE:
        return model
    return Model(dataclasses.replace(model.params, resistance=NO_RESISTANCE),
                 integrator=model.integrator)


def _accelerations(model: Model, v: float, x: np.ndarray,
                   torques=(0.0, 0.0)) -> np.ndarray:
    """Lean and steer accelerations at lean, steer, lean rate, steer rate =
    x, speed v imposed."""
    st = model.state(speed=v, lean=x[0], steer=x[1], lean_rate=x[2],
                     steer_rate=x[3])
    u = Inputs(speed=v, speed_mode="imposed", roll_torque=torques[0],
               steer_torque=torques[1])
    dy, _, _, _ = model.evaluate(st, u)
    return np.array([dy[core.LEAN_RATE], dy[core.STEER_RATE]])


def _jacobian(f, n, h=_STEP):
    """Central differences, Richardson-extrapolated (error O(h^4))."""
    def central(hh):
        cols = []
        for j in range(n):
            e = np.zeros(n)
            e[j] = hh
            cols.append((f(e) - f(-e)) / (2 * hh))
        return np.column_stack(cols)
    return (4 * central(h / 2) - central(h)) / 3


def mass_matrix(model: Model) -> np.ndarray:
    """The reduced lean/steer mass matrix at upright, zero steer."""
    model = _whipple(model)
    st = model.state(speed=0.0)
    M4 = model.reduced_mass_matrix(st, Inputs(speed_mode="imposed", steer_mode="torque"))
    idx = [0, 1]   # lean, steer among the independent speeds
    return np.array([[M4[i, j] for j in idx] for i in idx])


def state_matrix(model: Model, v: float) -> np.ndarray:
    """A of x' = A x, x = [lean, steer, lean rate, steer rate], speed v
    (the resistance-free model's: _whipple)."""
    model = _whipple(model)
    J = _jacobian(lambda dx: _accelerations(model, v, dx), 4)
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2:, :] = J
    return A


def canonical_matrices(model: Model, v_ref: float = 5.0):
    """(M, C1, K0, K2) in Meijaard's coordinates, from the nonlinear model.

    K(v) = g K0 + v^2 K2 and C(v) = v C1 are read off the linearisation at
    v = 0 and v = v_ref (the resistance-free model's: _whipple)."""
    model = _whipple(model)
    g = model.params.bicycle.g
    M = mass_matrix(model)
    A0 = state_matrix(model, 0.0)
    Av = state_matrix(model, v_ref)
    K_0 = -M @ A0[2:, :2]
    K_v = -M @ Av[2:, :2]
    C_v = -M @ Av[2:, 2:]
    S = np.diag(TO_MEIJAARD)   # congruence for a sign change of q
    K0 = S @ (K_0 / g) @ S
    K2 = S @ ((K_v - K_0) / v_ref ** 2) @ S
    C1 = S @ (C_v / v_ref) @ S
    return S @ M @ S, C1, K0, K2


def forcing_matrix(model: Model) -> np.ndarray:
    """d(accelerations)/d([roll torque, steer torque]) at upright: M^-1."""
    model = _whipple(model)
    cols = []
    for j in range(2):
        t = [0.0, 0.0]
        t[j] = 1.0
        tp = _accelerations(model, 0.0, np.zeros(4), t)
        t[j] = -1.0
        tm = _accelerations(model, 0.0, np.zeros(4), t)
        cols.append((tp - tm) / 2)
    return np.column_stack(cols)


class LinearBicycle:
    """The canonical matrices and what follows from them."""

    def __init__(self, M, C1, K0, K2, g=9.81):
        self.M, self.C1, self.K0, self.K2, self.g = M, C1, K0, K2, g

    @classmethod
    def from_model(cls, model: Model) -> "LinearBicycle":
        return cls(*canonical_matrices(model), g=model.params.bicycle.g)

    def A(self, v: float) -> np.ndarray:
        Minv = np.linalg.inv(self.M)
        A = np.zeros((4, 4))
        A[0, 2] = A[1, 3] = 1.0
        A[2:, :2] = -Minv @ (self.g * self.K0 + v * v * self.K2)
        A[2:, 2:] = -Minv @ (v * self.C1)
        return A

    def eigenvalues(self, v: float) -> np.ndarray:
        """Eigenvalues sorted by (real, imaginary)."""
        ev = np.linalg.eigvals(self.A(v))
        return np.array(sorted(ev, key=lambda z: (round(z.real, 12), z.imag)))

    def _roots(self, v: float) -> np.ndarray:
        """The four lean/steer eigenvalues the modes are labelled from
        (a linearisation with more states picks its four)."""
        return np.linalg.eigvals(self.A(v))

    def modes(self, v: float) -> dict:
        """Label the eigenvalues: weave (the complex pair oscillating
        fastest, or the two positive real roots it comes from below the
        weave bifurcation), capsize, castor (the remaining roots, castor the
        more negative; on some bicycles, the two-mass skate for one, these
        two merge into a slow oscillation: then both take its real part and
        pair_im is its frequency)."""
        ev = self._roots(v)
        tol = 1e-9 * max(1.0, float(np.abs(ev).max()))
        pairs = sorted({(round(z.real, 12), abs(z.imag)) for z in ev if abs(z.imag) > tol},
                       key=lambda p: -p[1])
        real = sorted(z.real for z in ev if abs(z.imag) <= tol)
        if len(pairs) == 2:
            (wr, wi), (pr, pi) = pairs
            return dict(weave=complex(wr, wi), capsize=pr, castor=pr, pair_im=pi)
        if len(pairs) == 1:
            wr, wi = pairs[0]
            return dict(weave=complex(wr, wi), castor=real[0], capsize=real[1])
        return dict(weave_real=(real[2], real[3]), capsize=real[1], castor=real[0])

    def weave_bifurcation_speed(self, lo=0.0, hi=3.0) -> float:
        """Speed where the two positive real roots merge into the weave
        pair: the root of (l1 - l2)^2 of the two largest eigenvalues, which
        is positive while they are real and negative once they are a complex
        pair."""
        def gap(v):
            ev = sorted(self._roots(v), key=lambda z: z.real)
            d = ev[-1] - ev[-2]
            return (d * d).real
        return _scan_root(gap, lo, hi)

    def sweep(self, speeds):
        """Rows (v, weave_re, weave_im, capsize, castor, weave_real_1,
        weave_real_2, pair_im): weave_re/im NaN below the weave bifurcation,
        where weave_real_1/2 hold its real roots; pair_im the frequency of a
        merged capsize-castor oscillation (NaN when they are real)."""
        nan = np.nan
        rows = []
        for v in speeds:
            m = self.modes(v)
            w = m.get("weave")
            r1, r2 = m.get("weave_real", (nan, nan))
            rows.append((v, nan if w is None else w.real, nan if w is None else w.imag,
                         m["capsize"], m["castor"], r1, r2, m.get("pair_im", nan)))
        return np.array(rows)

    def weave_speed(self, lo=0.0, hi=15.0, step=0.01) -> float:
        """Speed where the weave pair's real part turns negative. At
        standstill the roots come in pairs +-s, so a weave pair there is on
        the imaginary axis: 0 where it is stable from rest on, else the scan
        starts at the next speed (a weave unstable from rest is not stable
        at 0)."""
        def weave_re(v):
            return self.modes(v).get("weave", complex(np.nan)).real
        if lo == 0.0 and weave_re(0.0) == 0.0 and not weave_re(step) < 0.0:
            lo = step
        return _scan_root(weave_re, lo, hi, step)

    def capsize_speed(self, lo=0.0, hi=15.0) -> float:
        """Speed where the (real) capsize root turns positive."""
        def cap(v):
            m = self.modes(v)
            return m["capsize"] if "pair_im" not in m else np.nan
        return _scan_root(cap, lo, hi)


def _scan_root(f, lo, hi, step=0.01):
    """The first sign change of f on [lo, hi] (NaN where f is undefined),
    found on a grid, then refined by bisection."""
    grid = np.arange(lo, hi + step / 2, step)
    vals = [f(v) for v in grid]
    for a, b, fa, fb in zip(grid, grid[1:], vals, vals[1:]):
        if np.isfinite(fa) and np.isfinite(fb) and fa != 0 and np.sign(fa) != np.sign(fb):
            return _bisect_root(f, a, b)
        if fa == 0:
            return float(a)
    raise ValueError(f"no sign change between {lo} and {hi} m/s")


def _bisect_root(f, lo, hi, tol=1e-13):
    """Bracketed root by bisection then secant polish (no scipy needed)."""
    flo, fhi = f(lo), f(hi)
    if flo == 0:
        return lo
    if math.copysign(1, flo) == math.copysign(1, fhi):
        raise ValueError(f"no sign change between {lo} and {hi}")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        if fm == 0 or hi - lo < tol:
            return mid
        if math.copysign(1, fm) == math.copysign(1, flo):
            lo, flo = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)
