"""Linearisation of the nonlinear model about upright straight running.

The linear equations come from the same nonlinear model the simulator
integrates, by central finite differences (with Richardson extrapolation) of
its accelerations, at imposed constant speed. In Meijaard et al. 2007 form

    M q'' + v C1 q' + (g K0 + v^2 K2) q = f,   q = [roll, steer],
    f = [roll torque, steer torque],

bikesim's lean and steer are Meijaard's phi and delta (same axes and signs,
see ``bikesim/conventions.py``), so no sign change is needed: ``TO_MEIJAARD``
below is that (identity) map, kept explicit and tested.
"""

from __future__ import annotations

import math

import numpy as np

from bikesim import _core as core
from bikesim.model import Inputs, Model

# q_meijaard = TO_MEIJAARD * q_bikesim, element-wise: [lean, steer]
TO_MEIJAARD = np.array([1.0, 1.0])

_STEP = 1e-4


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
    st = model.state(speed=0.0)
    model.evaluate(st, Inputs(speed_mode="imposed", steer_mode="torque"))
    M4 = model._work.M4
    idx = [0, 1]   # lean, steer among the independent speeds
    return np.array([[M4[i, j] for j in idx] for i in idx])


def state_matrix(model: Model, v: float) -> np.ndarray:
    """A of x' = A x, x = [lean, steer, lean rate, steer rate], speed v."""
    J = _jacobian(lambda dx: _accelerations(model, v, dx), 4)
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2:, :] = J
    return A


def canonical_matrices(model: Model, v_ref: float = 5.0):
    """(M, C1, K0, K2) in Meijaard's coordinates, from the nonlinear model.

    K(v) = g K0 + v^2 K2 and C(v) = v C1 are read off the linearisation at
    v = 0 and v = v_ref."""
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

    def modes(self, v: float) -> dict:
        """Label the eigenvalues: weave (complex pair, or the two positive
        real roots below the weave bifurcation), capsize, castor."""
        ev = np.linalg.eigvals(self.A(v))
        cplx = [z for z in ev if abs(z.imag) > 1e-9]
        real = sorted(z.real for z in ev if abs(z.imag) <= 1e-9)
        if len(cplx) == 2:
            weave = complex(cplx[0].real, abs(cplx[0].imag))
            castor, capsize = real[0], real[1]
            return dict(weave=weave, capsize=capsize, castor=castor)
        # four real roots: castor most negative; capsize the other negative
        # continuation; the remaining two merge into the weave pair.
        castor = real[0]
        capsize = real[1]
        return dict(weave_real=(real[2], real[3]), capsize=capsize,
                    castor=castor)

    def weave_bifurcation_speed(self, lo=0.0, hi=2.0) -> float:
        """Speed where the two positive real roots merge into the weave
        pair: the root of (l1 - l2)^2 of the two largest eigenvalues, which
        is positive while they are real and negative once they are a complex
        pair."""
        def gap(v):
            ev = sorted(np.linalg.eigvals(self.A(v)), key=lambda z: z.real)
            d = ev[-1] - ev[-2]
            return (d * d).real
        return _bisect_root(gap, lo, hi)

    def sweep(self, speeds):
        """Rows (v, weave_re, weave_im, capsize, castor, weave_real_1,
        weave_real_2); weave_re/im are NaN below the weave bifurcation speed,
        where weave_real_1/2 hold its two real roots (NaN above)."""
        rows = []
        for v in speeds:
            m = self.modes(v)
            if "weave" in m:
                rows.append((v, m["weave"].real, m["weave"].imag, m["capsize"],
                             m["castor"], np.nan, np.nan))
            else:
                rows.append((v, np.nan, np.nan, m["capsize"], m["castor"],
                             *m["weave_real"]))
        return np.array(rows)

    def weave_speed(self, lo=2.0, hi=6.0) -> float:
        """Speed where the weave pair's real part crosses zero."""
        return _bisect_root(lambda v: self.modes(v)["weave"].real, lo, hi)

    def capsize_speed(self, lo=4.5, hi=10.0) -> float:
        """Speed where the capsize root crosses zero."""
        return _bisect_root(lambda v: self.modes(v)["capsize"], lo, hi)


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
