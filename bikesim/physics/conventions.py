"""Conversions between bikesim's coordinates and those of the references.

bikesim (see ``bikesim/physics/derive.py``): ground x forward, y right, z down;
p = [xC, yC, yaw, lean, pitch, rear_wheel, steer, front_wheel, xi].

* Meijaard et al. 2007 (linear benchmark): roll phi = lean, steer delta =
  steer, yaw psi = yaw, same axes; rear wheel angle theta_R = -rear_wheel;
  forward speed v = rR * rear_wheel_rate.
* Moore 2012: q1, q2 = xC, yC; q3 = yaw; q4 = lean; q5 = lambda + pitch;
  q6 = -rear_wheel; q7 = steer; q8 = -front_wheel; u_i = dq_i/dt.
* Basu-Mandal et al. 2007: the published map to Moore's variables (in
  ``shared/reference/basu_mandal_nonlinear.json``): ground axes rotated by pi
  about the horizontal lateral axis, z up; psi = pi/2 - lean; ...
"""

from __future__ import annotations

import math

import numpy as np

BASU_MANDAL_COORDINATES = ("x", "y", "z", "theta", "psi", "phi", "psif",
                           "betar", "betaf")


def moore_from_bikesim(p, pdot, pddot, lam):
    """Moore's (q, u, u') (8 each) from bikesim p, p', p'' (9 each; xi is
    dropped)."""
    sign = np.array([1, 1, 1, 1, 1, -1, 1, -1], float)
    q = np.array(p[:8], float) * sign
    q[4] += lam
    return q, np.array(pdot[:8], float) * sign, np.array(pddot[:8], float) * sign


def bikesim_from_moore(q, u, lam):
    """bikesim p and p' (xi and its rate set to 0: solve them from the
    constraints) from Moore's q, u."""
    sign = np.array([1, 1, 1, 1, 1, -1, 1, -1], float)
    p = np.zeros(9)
    pd = np.zeros(9)
    p[:8] = np.asarray(q, float) * sign
    p[4] -= lam
    pd[:8] = np.asarray(u, float) * sign
    return p, pd


def moore_from_basu_mandal(c: dict, s: dict, rR: float, lam: float):
    """Moore's q, u from Basu-Mandal coordinates c and speeds s (dicts keyed
    x, y, ..., and xd, yd, ...): the published map."""
    th, ps = c["theta"], c["psi"]
    q = np.array([
        -rR * math.sin(th) * math.cos(ps) - c["x"],
        c["y"] - rR * math.cos(th) * math.cos(ps),
        -th, math.pi / 2 - ps, math.pi + lam - c["phi"], -c["betar"],
        -c["psif"], -c["betaf"]])
    thd, psd = s["thetad"], s["psid"]
    u = np.array([
        rR * psd * math.sin(th) * math.sin(ps)
        - rR * thd * math.cos(th) * math.cos(ps) - s["xd"],
        s["yd"] + rR * thd * math.sin(th) * math.cos(ps)
        + rR * psd * math.cos(th) * math.sin(ps),
        -thd, -psd, -s["phid"], -s["betard"], -s["psifd"], -s["betafd"]])
    return q, u


def basu_mandal_from_moore(q, u, ud, rR: float, lam: float):
    """Basu-Mandal coordinates, speeds and accelerations (three dicts) from
    Moore's q, u, u'."""
    q1, q2, q3, q4, q5, q6, q7, q8 = q
    u1, u2, u3, u4, u5, u6, u7, u8 = u
    a1, a2, a3, a4, a5, a6, a7, a8 = ud
    s3, c3, s4, c4 = math.sin(q3), math.cos(q3), math.sin(q4), math.cos(q4)
    # f = sin q3 sin q4, g = cos q3 sin q4, h = cos q4 and their derivatives
    f = s3 * s4
    fd = c3 * s4 * u3 + s3 * c4 * u4
    fdd = (-s3 * s4 * (u3 * u3 + u4 * u4) + 2 * c3 * c4 * u3 * u4
           + c3 * s4 * a3 + s3 * c4 * a4)
    g = c3 * s4
    gd = -s3 * s4 * u3 + c3 * c4 * u4
    gdd = (-c3 * s4 * (u3 * u3 + u4 * u4) - 2 * s3 * c4 * u3 * u4
           - s3 * s4 * a3 + c3 * c4 * a4)
    h, hd, hdd = c4, -s4 * u4, -c4 * u4 * u4 - s4 * a4
    coords = dict(x=rR * f - q1, y=rR * g + q2, z=rR * h, theta=-q3,
                  psi=math.pi / 2 - q4, phi=math.pi + lam - q5, psif=-q7,
                  betar=-q6, betaf=-q8)
    speeds = dict(xd=rR * fd - u1, yd=rR * gd + u2, zd=rR * hd, thetad=-u3,
                  psid=-u4, phid=-u5, psifd=-u7, betard=-u6, betafd=-u8)
    accels = dict(xdd=rR * fdd - a1, ydd=rR * gdd + a2, zdd=rR * hdd,
                  thetadd=-a3, psidd=-a4, phidd=-a5, psifdd=-a7, betardd=-a6,
                  betafdd=-a8)
    return coords, speeds, accels


def coordinate_derivatives(y_yaw, w, wd):
    """bikesim p' and p'' (9 each) from the generalised speeds w and their
    derivatives wd (generated SPEED_NAMES order) at heading y_yaw: the heading
    frame velocity (u1, u2) of the rear contact rotated to the ground."""
    c, s = math.cos(y_yaw), math.sin(y_yaw)
    u1, u2, yaw_rate = w[0], w[1], w[2]
    pd = np.zeros(9)
    pdd = np.zeros(9)
    pd[0] = c * u1 - s * u2
    pd[1] = s * u1 + c * u2
    pdd[0] = c * wd[0] - s * wd[1] - yaw_rate * (s * u1 + c * u2)
    pdd[1] = s * wd[0] + c * wd[1] + yaw_rate * (c * u1 - s * u2)
    pd[2:9] = w[2:9]
    pdd[2:9] = wd[2:9]
    return pd, pdd
