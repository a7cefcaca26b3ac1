"""The terrain model's translational and constraint biases by rigid-body
recursion (for ``derive_terrain_reduced``), as ``derive._chain_biases``
does for flat ground, rather than by differentiating the velocities: the
differentiated forms are quadratic forms in the rates with a
trigonometric polynomial per coefficient (about 1800 of the 4700
operations of the generated ``reduced``).

Every point is a chain of vectors fixed in the bodies' parts (relative to
the heading frame A, A comps): with a part's angular velocity w and
angular acceleration bias a, a vector rho fixed in it has rate w x rho and
acceleration bias a x rho + w x (w x rho). The rear contact's offset d_R
(O_R -> C) turns with the rear frame's lean and the rear rim angle: it is
fixed in Bx = B Ry(xi_rear), whose angular velocity is lean' a1 +
xi_rear' b2. The surface enters through the contact points' velocities
(C: (u1, u2, -(h_x u1 + h_y u2)); P: its geometric point's) and the jets'
rates (``TerrainDerivation.jet_rate`` and, for the front contact, the same
chain rule with P's velocity; the third derivatives of h enter the
tangency rows' biases), exactly: the values equal the differentiated ones
for any configuration and speeds (the tests hold ``reduced`` to the
numeric path, whose ``eom`` keeps the differentiated forms).
"""

from __future__ import annotations

import sympy as sp

from bikesim.physics.derive import Rx, Ry, Rz, vec


def S(name):
    return sp.Symbol(name, real=True)


def _jet_rate(jet, vx, vy, dpsi, s):
    """Rate of the jet symbol s (order <= 2) of a point moving at (vx, vy)
    (A comps) with A turning at dpsi."""
    (a, b), = [o for o, x in jet.items() if x == s]
    if a + b > 2:
        raise ValueError(f"{s}: a fourth derivative of h would be needed")
    r = vx * jet[(a + 1, b)] + vy * jet[(a, b + 1)]
    if a:
        r += dpsi * a * jet[(a - 1, b + 1)]
    if b:
        r -= dpsi * b * jet[(a + 1, b - 1)]
    return r


def _rate(expr, jet, v, dv, dpsi):
    """Rate (speeds held) of expr in jet symbols and the point's velocity
    placeholders v = (vx, vy), whose rates are dv."""
    expr = sp.sympify(expr)
    out = sp.Integer(0)
    for s in jet.values():
        de = sp.diff(expr, s)
        if de != 0:
            out += de * _jet_rate(jet, v[0], v[1], dpsi, s)
    for x, dx in zip(v, dv):
        out += sp.diff(expr, x) * dx
    return out


class _Parts:
    """The parts' axes, angular velocities and acceleration biases
    (relative to A, A comps), with configuration-only vectors named."""

    def __init__(self, d, trig):
        P, W = d.P, d.W
        phi, theta, delta, xi, alpha, xir = d.q
        lam, rR = P["steer_tilt"], P["rR"]
        self.q_only = []
        R_B = Rx(phi)
        R_C = R_B * Ry(theta)
        R_S = Ry(lam) * Rz(delta) * Ry(-lam)
        self.R_C, self.R_E, self.R_U = R_C, R_C * R_S, R_C * Rx(alpha)
        self.trig = trig
        b2 = self.named("ax_b2", R_B[:, 1])
        s_axis = self.named("ax_steer", R_C * vec(sp.sin(lam), 0, sp.cos(lam)))
        c1 = self.named("ax_c1", R_C[:, 0])
        self.e2 = self.named("ax_e2", self.R_E[:, 1])
        self.d_R = self.named("sg_dr", R_B * vec(rR * sp.sin(xir), 0, rR * sp.cos(xir)))
        self.t_R = self.named("sg_tr", R_B * vec(rR * sp.cos(xir), 0, -rR * sp.sin(xir)))
        d_E = P["rF"] * vec(sp.sin(xi), 0, sp.cos(xi))
        self.rho_P = self.named("sg_p", self.R_E * d_E)
        self.t1 = self.named("sg_p1", self.R_E * sp.diff(d_E, xi))
        self.t2 = self.named("sg_p2", self.R_E * sp.diff(d_E, xi, 2))
        self.t3 = self.named("sg_p3", self.R_E * sp.diff(d_E, xi, 3))
        dphi, dth, ddel, dal = (W["lean_rate"], W["pitch_rate"], W["steer_rate"],
                                W["upper_lean_rate"])
        dxir = W["xi_rear_rate"]
        a1 = vec(1, 0, 0)
        w = {"B": dphi * a1}
        w["Bx"] = w["B"] + dxir * b2
        w["C"] = w["B"] + dth * b2
        w["E"] = w["C"] + ddel * s_axis
        w["U"] = w["C"] + dal * c1
        acc = {"B": sp.zeros(3, 1)}
        acc["Bx"] = dxir * w["B"].cross(b2)
        acc["C"] = dth * w["B"].cross(b2)
        acc["E"] = acc["C"] + ddel * w["C"].cross(s_axis)
        acc["U"] = acc["C"] + dal * w["C"].cross(c1)
        self.w, self.acc = w, acc

    def named(self, label, v):
        """A configuration-only vector as symbols (zero components stay 0)."""
        out = []
        for i in range(3):
            e = self.trig(v[i])
            if e == 0:
                out.append(sp.Integer(0))
            else:
                sym = S(f"{label}_{i}")
                self.q_only.append((sym, e))
                out.append(sym)
        return sp.Matrix(out)

    def rates(self, chain):
        """(position, rate, acceleration bias) of a chain, relative to A."""
        r, v, a = sp.zeros(3, 1), sp.zeros(3, 1), sp.zeros(3, 1)
        for frame, rho in chain:
            r += rho
            wr = self.w[frame].cross(rho)
            v += wr
            a += self.acc[frame].cross(rho) + self.w[frame].cross(wr)
        return r, v, a


def _chains(d, parts):
    """Each body's mass centre as a chain from the rear contact C."""
    P = d.P
    rR = P["rR"]
    R_C, R_E, R_U = parts.R_C, parts.R_E, parts.R_U

    def local(x, z):
        return vec(x, 0, z + rR)
    s0 = vec(P["wheelbase"] + P["trail"], 0, rR)
    nm = parts.named
    rear = [("Bx", -parts.d_R)]
    s0_link = ("C", nm("sg_s0", R_C * s0))
    return {
        "rw": rear,
        "rf": rear + [("C", nm("sg_rf", R_C * local(P["x_rf"], P["z_rf"])))],
        "ub": rear + [("C", nm("sg_hip", R_C * local(P["x_hip"], P["z_hip"]))),
                      ("U", nm("sg_ub", R_U * vec(P["x_ub"] - P["x_hip"], 0,
                                                  P["z_ub"] - P["z_hip"])))],
        "ff": rear + [s0_link, ("E", nm("sg_ff", R_E * (local(P["x_ff"], P["z_ff"]) - s0)))],
        "fw": rear + [s0_link, ("E", nm("sg_fw", R_E * (local(P["wheelbase"], -P["rF"])
                                                          - s0)))],
    }


def terrain_chain_biases(d, trig):
    """(configuration-only values, values of the speeds): lists of
    (symbol, expression); the latter are bv_<body>_<i> (the bodies' mass
    centres' acceleration biases, inertial, A comps) and gam_<i> (the
    constraint rows' biases: D w' + gamma = 0), the symbols
    derive_terrain._kinematics names."""
    W = d.W
    parts = _Parts(d, trig)
    chains = _chains(d, parts)
    jc, jp = d.jc, d.jp
    u1, u2, dpsi = W["u1"], W["u2"], W["yaw_rate"]
    hx, hy = jc[(1, 0)], jc[(0, 1)]
    dhx, dhy = d.jet_rate[hx], d.jet_rate[hy]
    vC = vec(u1, u2, -(hx * u1 + hy * u2))
    vC_dot = vec(0, 0, -(dhx * u1 + dhy * u2))
    Om = vec(0, 0, dpsi)
    speed_vals = []
    for name, *_ in d.bodies:
        r, v_rel, a_rel = parts.rates(chains[name])
        v = vC + Om.cross(r) + v_rel
        bias = vC_dot + a_rel + Om.cross(v_rel) + Om.cross(v)
        speed_vals += [(S(f"bv_{name}_{i}"), bias[i]) for i in range(3)]
    speed_vals += _constraint_biases(d, parts, chains, vC, Om)
    return parts.q_only, speed_vals


def _constraint_biases(d, parts, chains, vC, Om):
    """gam_0 .. gam_6: the rows' rates with the speeds held (A comps; no
    turn of A: the rows are A components)."""
    W = d.W
    jc, jp = d.jc, d.jp
    u1, u2, dpsi = W["u1"], W["u2"], W["yaw_rate"]
    dth, drw, dxir, dxi, dfw = (W["pitch_rate"], W["rear_wheel_rate"], W["xi_rear_rate"],
                                W["xi_rate"], W["front_wheel_rate"])
    w, acc = parts.w, parts.acc
    t_R, rho_P, t1, t2, t3 = parts.t_R, parts.rho_P, parts.t1, parts.t2, parts.t3
    # rear material point: v_R = vC + (pitch' - rear_wheel' - xi_rear') t_R
    g01 = (dth - drw - dxir) * w["Bx"].cross(t_R)
    # rear tangency: g_R = t_R . n_C, t_R fixed in Bx
    C_rate = lambda e: _rate(e, jc, (u1, u2), (0, 0), dpsi)    # noqa: E731
    nC = vec(jc[(1, 0)], jc[(0, 1)], 1)
    nC1 = nC.applyfunc(C_rate)
    nC2 = nC1.applyfunc(C_rate)
    wt = w["Bx"].cross(t_R)
    g4 = ((acc["Bx"].cross(t_R) + w["Bx"].cross(wt)).dot(nC) + 2 * wt.dot(nC1)
          + t_R.dot(nC2))
    # the front contact's geometric point P: position, rate, acceleration bias
    r_F, v_F, a_F = parts.rates(chains["fw"])
    wE = w["E"]
    rho_rate = wE.cross(rho_P) + dxi * t1
    v_Prel = v_F + rho_rate
    a_Prel = a_F + acc["E"].cross(rho_P) + wE.cross(rho_rate) + dxi * (wE.cross(t1) + dxi * t2)
    vP = vC + Om.cross(r_F + rho_P) + v_Prel
    aP = a_Prel + Om.cross(v_Prel)               # its x, y rates (vC's rate is vertical)
    vx, vy, ax, ay = S("_vPx"), S("_vPy"), S("_aPx"), S("_aPy")
    P_rate = lambda e: _rate(e, jp, (vx, vy), (ax, ay), dpsi)   # noqa: E731
    # front height: f_P = P_z - h_C + h_P
    hc_dot = C_rate(jc[(0, 0)])
    g5 = a_Prel[2] - C_rate(hc_dot) + P_rate(P_rate(jp[(0, 0)]))
    # front tangency: g_P = t1 . n_P, t1 fixed in E turned by xi
    nP = vec(jp[(1, 0)], jp[(0, 1)], 1)
    nP1 = nP.applyfunc(P_rate)
    nP2 = nP1.applyfunc(P_rate)
    t1_rate = wE.cross(t1) + dxi * t2
    t1_acc = acc["E"].cross(t1) + wE.cross(t1_rate) + dxi * (wE.cross(t2) + dxi * t3)
    g6 = t1_acc.dot(nP) + 2 * t1_rate.dot(nP1) + t1.dot(nP2)
    point = {vx: vP[0], vy: vP[1], ax: aP[0], ay: aP[1]}
    g5, g6 = g5.xreplace(point), g6.xreplace(point)
    # front material point: vC + v_F + Om x r_F + (Om + w_fw) x rho_P
    w_fw = wE - dfw * parts.e2
    acc_fw = acc["E"] - dfw * wE.cross(parts.e2)
    g23 = a_F + Om.cross(v_F) + acc_fw.cross(rho_P) + (Om + w_fw).cross(rho_rate)
    return [(S("gam_0"), g01[0]), (S("gam_1"), g01[1]), (S("gam_2"), g23[0]),
            (S("gam_3"), g23[1]), (S("gam_4"), g4), (S("gam_5"), g5), (S("gam_6"), g6)]
