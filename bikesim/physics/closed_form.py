"""The linear benchmark matrices in closed form (Meijaard et al. 2007,
Appendix A) from the 25 benchmark parameters.

These are independent of the nonlinear model: `bikesim.physics.linear` gets the
same matrices by linearising the model numerically, and the tests demand
that the two agree for every shipped bicycle. With the rider's upper body at
zero lean, the rear frame of the formulas is the whole benchmark rear frame
B (the upper body is carved out of it)."""

from __future__ import annotations

import math

import numpy as np

from bikesim.physics.parameters import Bicycle


def canonical_matrices(b: Bicycle):
    """(M, C1, K0, K2) of M q'' + v C1 q' + (g K0 + v^2 K2) q = f."""
    w, c, lam = b.w, b.c, b.lam
    rR, rF = b.rR, b.rF
    mR, mB, mH, mF = b.mR, b.mB, b.mH, b.mF
    sl, cl = math.sin(lam), math.cos(lam)
    IRzz, IFzz = b.IRxx, b.IFxx
    mT = mR + mB + mH + mF
    xT = (b.xB * mB + b.xH * mH + w * mF) / mT
    zT = (-rR * mR + b.zB * mB + b.zH * mH - rF * mF) / mT
    ITxx = (b.IRxx + b.IBxx + b.IHxx + b.IFxx + mR * rR ** 2 + mB * b.zB ** 2
            + mH * b.zH ** 2 + mF * rF ** 2)
    ITxz = b.IBxz + b.IHxz - mB * b.xB * b.zB - mH * b.xH * b.zH + mF * w * rF
    ITzz = (IRzz + b.IBzz + b.IHzz + IFzz + mB * b.xB ** 2 + mH * b.xH ** 2
            + mF * w ** 2)
    mA = mH + mF
    xA = (b.xH * mH + w * mF) / mA
    zA = (b.zH * mH - rF * mF) / mA
    IAxx = b.IHxx + b.IFxx + mH * (b.zH - zA) ** 2 + mF * (rF + zA) ** 2
    IAxz = b.IHxz - mH * (b.xH - xA) * (b.zH - zA) + mF * (w - xA) * (rF + zA)
    IAzz = b.IHzz + IFzz + mH * (b.xH - xA) ** 2 + mF * (w - xA) ** 2
    uA = (xA - w - c) * cl - zA * sl
    IAll = mA * uA ** 2 + IAxx * sl ** 2 + 2 * IAxz * sl * cl + IAzz * cl ** 2
    IAlx = -mA * uA * zA + IAxx * sl + IAxz * cl
    IAlz = mA * uA * xA + IAxz * sl + IAzz * cl
    mu = c / w * cl
    SR, SF = b.IRyy / rR, b.IFyy / rF
    ST = SR + SF
    SA = mA * uA + mu * mT * xT
    M = np.array([[ITxx, IAlx + mu * ITxz],
                  [IAlx + mu * ITxz, IAll + 2 * mu * IAlz + mu ** 2 * ITzz]])
    K0 = np.array([[mT * zT, -SA], [-SA, -SA * sl]])
    K2 = np.array([[0.0, (ST - mT * zT) / w * cl],
                   [0.0, (SA + SF * sl) / w * cl]])
    C1 = np.array([[0.0, mu * ST + SF * cl + ITxz / w * cl - mu * mT * zT],
                   [-(mu * ST + SF * cl), IAlz / w * cl + mu * (SA + ITzz / w * cl)]])
    return M, C1, K0, K2
