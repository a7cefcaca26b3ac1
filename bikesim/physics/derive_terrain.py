"""Symbolic derivation of the bicycle rolling on a smooth surface
``z = -h(x, y)`` (development tool; needs sympy).

Run ``python -m bikesim.physics.derive_terrain`` to rewrite
``generated_eom/terrain.py`` (deterministic, fingerprinted as
``derive.py``; ``tests/test_terrain.py`` checks that the committed file is
current). The flat model (``derive.py`` -> ``whipple.py``) is untouched:
this module only imports its parameter and load names, rotations and
printer.

Conventions are those of ``derive.py`` (N: x forward, y right, z down; A =
Rz(yaw), B = A Rx(lean), C = B Ry(pitch), E the front frame, U the upper
body), with these additions.

Coordinates: ``x, y, yaw, lean, pitch, rear_wheel, steer, front_wheel, xi,
xi_rear`` (+ the rheonomic ``upper_lean``). ``(x, y)`` is the horizontal
position of the rear contact C, which lies on the surface by construction:
C = (x, y, -h(x, y)) in N. ``xi_rear`` locates C on the rear rim: the rear
wheel centre is O_R = C - d_R with d_R = R_B rR (sin xi_rear, 0, cos
xi_rear) (B comps), so ``xi_rear = 0`` is the flat model's geometry; every
other point is placed from O_R exactly as there. ``xi`` locates the front
contact P on the front rim as in the flat model.

Speeds ``w = [u1, u2, yaw', lean', pitch', rear_wheel', steer',
front_wheel', xi', xi_rear', upper_lean']``: (u1, u2) is the velocity of
C's horizontal projection in A comps, so C moves at (u1, u2, -(h_x u1 +
h_y u2)) (A comps, the gradient taken along A's axes). A virtual speed u3
of C along N's z (always zero) brings the rear normal force into evidence.

The surface enters as *jets*: symbols for h and its derivatives up to the
third order along A's horizontal axes, at C (``hc*``) and at P (``hp*``),
filled numerically before each call (``bikesim.physics.terrain`` rotates
``surface.height_jet``'s N-frame jets into A). A jet's time derivative is
the chain rule with its point's horizontal velocity (A comps) plus the
turn of A: d/dt h_(a,b) = v_x h_(a+1,b) + v_y h_(a,b+1) + yaw' (a
h_(a-1,b+1) - b h_(a+1,b-1)). C moves at (u1, u2); P at the velocity of
its geometric point (xi' included), which is why the constraint bias
(gamma) needs third derivatives of h. Nothing else depends on position or
yaw.

Constraints (rows of D w = 0, in this order, CONSTRAINT_NAMES):

* rear_x, rear_y: the horizontal (A) components of the rear contact
  material point's velocity are zero;
* front_x, front_y: the same for the front contact;
* rear_tangent: rate of g_R = t_R . n_C = 0, t_R = d d_R / d xi_rear the
  rear rim's tangent and n_C = (h_x, h_y, 1) the surface normal at C (down
  into the ground);
* front_height: rate of f_P = P_z + h(P) = 0 (+ u3: lifting C lifts P);
* front_tangent: rate of g_P = t_P . n_P = 0.

With the tangency conditions the normal components of the material
velocities vanish too, so both contact points have no velocity. The
multipliers give the contact forces on the wheels (A comps): f_Rz = -l_u3,
f_R(x, y) = -(l_rear_x, l_rear_y) + (h_x, h_y) f_Rz at C, and the same at P
with l_front_height for the vertical; the tangency rows' multipliers are
zero (they move no mass along the admissible directions).

Generated (straight-line, numba): D (7x11), M (11x11), F, gamma (D w' +
gamma = 0), the u3 row, the holonomic residuals with their Jacobian in
(pitch, xi, xi_rear), the front contact, the potential and the points.
"""

from __future__ import annotations

import pathlib
import sys

import sympy as sp

from bikesim.physics.derive import (BRAKE_SLIP_RATE, LOAD_NAMES, PARAMETER_NAMES,
                                    RESISTANCE_NAMES, Derivation, Rx, Ry, Rz, _emit,
                                    source_fingerprint, write_generated,
                                    _unpack, vec)
from bikesim.physics.derive_terrain_reduced import needed, reduced_function

ROOT = pathlib.Path(__file__).resolve().parents[2]
OUTPUT = ROOT / "generated_eom" / "terrain.py"
NUMERIC = ROOT / "bikesim" / "physics" / "terrain.py"
DERIVE = pathlib.Path(__file__).resolve().parent / "derive.py"
REDUCED = pathlib.Path(__file__).resolve().parent / "derive_terrain_reduced.py"
CHAIN = pathlib.Path(__file__).resolve().parent / "derive_terrain_chain.py"

CONFIG_NAMES = ("lean", "pitch", "steer", "xi", "upper_lean", "xi_rear")
TRIG_NAMES = (tuple(f"sin_{n}" for n in CONFIG_NAMES)
              + tuple(f"cos_{n}" for n in CONFIG_NAMES))
SPEED_NAMES = (
    "u1", "u2", "yaw_rate", "lean_rate", "pitch_rate", "rear_wheel_rate",
    "steer_rate", "front_wheel_rate", "xi_rate", "xi_rear_rate", "upper_lean_rate",
)
CONFIG_RATES = ("lean_rate", "pitch_rate", "steer_rate", "xi_rate",
                "upper_lean_rate", "xi_rear_rate")
DEPENDENT_NAMES = ("u1", "u2", "yaw_rate", "pitch_rate", "front_wheel_rate",
                   "xi_rate", "xi_rear_rate")
INDEPENDENT_NAMES = ("lean_rate", "steer_rate", "rear_wheel_rate", "upper_lean_rate")
CONSTRAINT_NAMES = ("rear_x", "rear_y", "front_x", "front_y", "rear_tangent",
                    "front_height", "front_tangent")
# (a, b): the derivative d^(a+b) h / dx^a dy^b in slot k of a jet
JET_ORDERS = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2),
              (3, 0), (2, 1), (1, 2), (0, 3))
JET_SUFFIX = ("", "_x", "_y", "_xx", "_xy", "_yy", "_xxx", "_xxy", "_xyy", "_yyy")


def S(name):
    return sp.Symbol(name, real=True)


class TerrainDerivation:
    """All symbolic quantities of the terrain model, built once."""

    def __init__(self):
        P = {n: S(n) for n in PARAMETER_NAMES}
        self.P = P
        self.q = [S(n) for n in CONFIG_NAMES]
        self.w = [S(n) for n in SPEED_NAMES]
        W = self.W = dict(zip(SPEED_NAMES, self.w))
        self.u3 = S("u3")
        self.speeds = self.w + [self.u3]
        self.dq = [W[n] for n in CONFIG_RATES]
        self.loads = [S(n) for n in LOAD_NAMES]
        self.jc = {o: S("hc" + s) for o, s in zip(JET_ORDERS, JET_SUFFIX)}
        self.jp = {o: S("hp" + s) for o, s in zip(JET_ORDERS, JET_SUFFIX)}
        self._geometry()
        self.Omega = vec(0, 0, W["yaw_rate"])
        hx, hy = self.jc[(1, 0)], self.jc[(0, 1)]
        self.vC = vec(W["u1"], W["u2"], -(hx * W["u1"] + hy * W["u2"]) + self.u3)
        v_P = self.velocity(self.P_contact)
        self.jet_rate = {}
        self._jet_rates(self.jc, W["u1"], W["u2"])
        self._jet_rates(self.jp, v_P[0], v_P[1])
        self._constraints()
        self._loads()
        self.potential = sum(b[1] * P["g"] * (self.jc[(0, 0)] - b[2][2])
                             for b in self.bodies)

    def _geometry(self):
        P = self.P
        phi, theta, delta, xi, alpha, xir = self.q
        W = self.W
        rR, rF, lam = P["rR"], P["rF"], P["steer_tilt"]
        w_, c_ = P["wheelbase"], P["trail"]
        R_B = Rx(phi)
        R_C = R_B * Ry(theta)
        R_S = Ry(lam) * Rz(delta) * Ry(-lam)
        R_E = R_C * R_S
        R_U = R_C * Rx(alpha)
        self.R_B, self.R_C, self.R_E = R_B, R_C, R_E
        self.d_R = R_B * vec(rR * sp.sin(xir), 0, rR * sp.cos(xir))   # O_R -> C
        O_R = -self.d_R
        s0 = vec(w_ + c_, 0, rR)

        def rear_point(x, z):
            return O_R + R_C * vec(x, 0, z + rR)

        def front_point(x, z):
            return O_R + R_C * (s0 + R_S * (vec(x, 0, z + rR) - s0))
        hip = rear_point(P["x_hip"], P["z_hip"])
        r_ub = hip + R_U * vec(P["x_ub"] - P["x_hip"], 0, P["z_ub"] - P["z_hip"])
        self.O_R, self.O_F = O_R, front_point(w_, -rF)
        self.r_push = rear_point(P["x_push"], P["z_push"])
        self.r_cp = rear_point(P["x_cp"], P["z_cp"])
        self.d_E = rF * vec(sp.sin(xi), 0, sp.cos(xi))
        self.P_contact = self.O_F + R_E * self.d_E
        dphi, dth, ddel, dal = W["lean_rate"], W["pitch_rate"], W["steer_rate"], \
            W["upper_lean_rate"]
        self.s_axis = vec(sp.sin(lam), 0, sp.cos(lam))
        w_B = vec(dphi, 0, W["yaw_rate"])
        w_C = R_C.T * w_B + vec(0, dth, 0)
        self.w_C = w_C
        self.w_RW = w_C + vec(0, -W["rear_wheel_rate"], 0)
        w_U = Rx(alpha).T * w_C + vec(dal, 0, 0)
        self.w_E_C = w_C + ddel * self.s_axis
        w_E = self.w_E = R_S.T * self.w_E_C
        self.w_FW = w_E + vec(0, -W["front_wheel_rate"], 0)

        def inertia(prefix, axisym=False):
            if axisym:
                return sp.diag(P["Ixx_" + prefix], P["Iyy_" + prefix], P["Ixx_" + prefix])
            return sp.Matrix([[P["Ixx_" + prefix], 0, P["Ixz_" + prefix]],
                              [0, P["Iyy_" + prefix], 0],
                              [P["Ixz_" + prefix], 0, P["Izz_" + prefix]]])
        self.bodies = [
            ("rw", P["m_rw"], O_R, inertia("rw", True), self.w_RW, w_C),
            ("rf", P["m_rf"], rear_point(P["x_rf"], P["z_rf"]), inertia("rf"), w_C, w_C),
            ("ub", P["m_ub"], r_ub, inertia("ub"), w_U, w_U),
            ("ff", P["m_ff"], front_point(P["x_ff"], P["z_ff"]), inertia("ff"), w_E, w_E),
            ("fw", P["m_fw"], self.O_F, inertia("fw", True), self.w_FW, w_E),
        ]

    def _jet_rates(self, jet, vx, vy):
        """Rates of a point's jet symbols of order <= 2 (chain rule with
        the point's horizontal velocity in A, plus A's turn)."""
        dpsi = self.W["yaw_rate"]
        for (a, b), s in jet.items():
            if a + b > 2:
                continue
            r = vx * jet[(a + 1, b)] + vy * jet[(a, b + 1)]
            if a:
                r += dpsi * a * jet[(a - 1, b + 1)]
            if b:
                r -= dpsi * b * jet[(a + 1, b - 1)]
            self.jet_rate[s] = r

    def _constraints(self):
        jc, jp = self.jc, self.jp
        xi, xir = self.q[3], self.q[5]
        n_C = vec(jc[(1, 0)], jc[(0, 1)], 1)
        n_P = vec(jp[(1, 0)], jp[(0, 1)], 1)
        g_R = sp.diff(self.d_R, xir).dot(n_C)
        f_P = self.P_contact[2] - jc[(0, 0)] + jp[(0, 0)]
        g_P = (self.R_E * sp.diff(self.d_E, xi)).dot(n_P)
        self.holonomic = (g_R, f_P, g_P)
        v_R = self.velocity(self.O_R) + (self.R_C * self.w_RW).cross(self.d_R)
        v_P = self.velocity(self.O_F) + (self.R_E * self.w_FW).cross(self.R_E * self.d_E)
        self.rows = [v_R[0], v_R[1], v_P[0], v_P[1], self.rate(g_R),
                     self.rate(f_P) + self.u3, self.rate(g_P)]

    def _loads(self):
        T_s, T_h, T_r, F_l, T_rw, T_fw = self.loads[:6]
        # the resistances exactly as the flat model has them (the air's
        # force on the centre of pressure's level air velocity, the rolling
        # couples about the axles' level directions): the flat derivation's
        # own terms, on this model's kinematics
        self.resistances = [S(n) for n in RESISTANCE_NAMES]
        resist = Derivation._resistance_power(self, self.r_cp, self.R_C * self.w_RW,
                                              self.R_E * self.w_FW)
        W = self.W
        w_C_A = vec(W["lean_rate"], 0, W["yaw_rate"]) + W["pitch_rate"] * self.R_B[:, 1]
        self.load_power = (
            T_s * self.s_axis.dot(self.w_E_C - self.w_C)
            + T_h * vec(1, 0, 0).dot(self.w_E_C - self.w_C)
            + T_r * vec(1, 0, 0).dot(w_C_A)
            + F_l * vec(0, 1, 0).dot(self.velocity(self.r_push))
            + T_rw * vec(0, -1, 0).dot(self.w_RW - self.w_C)
            + T_fw * vec(0, -1, 0).dot(self.w_FW - self.w_E)
            + resist
        )

    def velocity(self, r):
        """Inertial velocity (A comps) of a point at r (rel. C, A comps,
        a function of the configuration only)."""
        v = self.vC + sum((sp.diff(r, qk) * dqk for qk, dqk in zip(self.q, self.dq)),
                          sp.zeros(3, 1))
        return v + self.Omega.cross(r)

    def rate(self, expr):
        """Time derivative of expr (configuration, jets, speeds held)."""
        if isinstance(expr, sp.MatrixBase):
            return expr.applyfunc(self.rate)
        out = sum(sp.diff(expr, qk) * dqk for qk, dqk in zip(self.q, self.dq))
        for jet in (self.jc, self.jp):
            for s in jet.values():
                de = sp.diff(expr, s)
                if de == 0:
                    continue
                if s not in self.jet_rate:
                    raise ValueError(f"{s}: a fourth derivative of h would be needed")
                out += de * self.jet_rate[s]
        return out

    def config_derivative(self, expr, k):
        """d expr / d q_k with C held: P's jets follow P's motion."""
        out = sp.diff(expr, self.q[k])
        dx, dy = sp.diff(self.P_contact[0], self.q[k]), sp.diff(self.P_contact[1], self.q[k])
        for (a, b), s in self.jp.items():
            de = sp.diff(expr, s)
            if de != 0:
                out += de * (self.jp[(a + 1, b)] * dx + self.jp[(a, b + 1)] * dy)
        return out


class _Trig:
    """sin/cos of the configuration and of the steer tilt -> symbols."""

    def __init__(self, d):
        lam = d.P["steer_tilt"]
        self.map = {sp.sin(lam): S("sin_tilt"), sp.cos(lam): S("cos_tilt")}
        for i, qk in enumerate(d.q):
            self.map[sp.sin(qk)] = S(TRIG_NAMES[i])
            self.map[sp.cos(qk)] = S(TRIG_NAMES[len(d.q) + i])
        self.q = set(d.q)

    def __call__(self, expr):
        out = sp.sympify(expr).xreplace(self.map)
        left = [f for f in out.atoms(sp.Function) if f.free_symbols & self.q]
        assert not left, f"trig of the configuration left: {left[:3]}"
        return out


def _kinematics(d, trig):
    """The bodies' Jacobians, bias accelerations and angular velocities,
    the constraint Jacobian and biases, as named temporaries: (kin, body
    terms, D entries (symbols), gamma (symbols))."""
    kin = []

    def temp(label, expr):
        expr = trig(expr)
        if expr == 0:
            return sp.Integer(0)
        s = S(label)
        kin.append((s, expr))
        return s
    no_u3 = {d.u3: 0}
    body_terms = []
    ns = len(d.speeds)
    for name, m, r, I, om, oa in d.bodies:
        v = d.velocity(r)
        Jv, Jw = v.jacobian(d.speeds), om.jacobian(d.speeds)
        v0 = v.xreplace(no_u3)
        bias_v = d.rate(v0) + d.Omega.cross(v0)
        bias_w = d.rate(om)
        Jv_s = sp.Matrix(3, ns, lambda i, k: temp(f"jv_{name}_{i}_{k}", Jv[i, k]))
        Jw_s = sp.Matrix(3, ns, lambda i, k: temp(f"jw_{name}_{i}_{k}", Jw[i, k]))
        bv = sp.Matrix(3, 1, lambda i, _: temp(f"bv_{name}_{i}", bias_v[i]))
        bw = sp.Matrix(3, 1, lambda i, _: temp(f"bw_{name}_{i}", bias_w[i]))
        om_s = sp.Matrix(3, 1, lambda i, _: temp(f"om_{name}_{i}", om[i]))
        oa_s = om_s if oa is om else sp.Matrix(
            3, 1, lambda i, _: temp(f"oa_{name}_{i}", oa[i]))
        body_terms.append((m, I, Jv_s, Jw_s, bv, bw, om_s, oa_s))
    rows = [r.xreplace(no_u3) for r in d.rows]
    Dm = sp.Matrix(rows).jacobian(d.w)
    D = sp.Matrix(len(rows), len(d.w), lambda i, k: temp(f"d_{i}_{k}", Dm[i, k]))
    gamma = [temp(f"gam_{i}", d.rate(r)) for i, r in enumerate(rows)]
    return kin, body_terms, D, gamma


def _two_stage(name, doc, args, unpack, kin, outputs, tail=()):
    """Straight-line function: the kinematic temporaries the outputs need
    (one CSE), then the outputs as forms of them (a second CSE)."""
    keep = needed(kin, [e for _, e in outputs])
    t1, red1 = sp.cse([e for _, e in keep], symbols=sp.numbered_symbols("t"),
                      order="canonical")
    t2, red2 = sp.cse([e for _, e in outputs], symbols=sp.numbered_symbols("s"),
                      order="canonical")
    assigns = t1 + list(zip([s for s, _ in keep], red1)) + t2
    return _emit(name, doc, args, unpack, assigns,
                 list(zip([t for t, _ in outputs], red2))) + list(tail)


def _cse_function(name, doc, args, unpack, targets_exprs, trig):
    """Straight-line function of trig-substituted expressions (one CSE)."""
    exprs = [trig(e) for _, e in targets_exprs]
    temps, red = sp.cse(exprs, symbols=sp.numbered_symbols("t"), order="canonical")
    return _emit(name, doc, args, unpack, temps,
                 list(zip([t for t, _ in targets_exprs], red)))


def _dynamics(d, trig, unpack):
    """eom, vertical_row and constraint_jacobian."""
    kin, body_terms, D, gamma = _kinematics(d, trig)
    # the resistances' forces from the speeds, before the loads' terms use them
    kin += [(sym, trig(expr.xreplace({d.u3: 0}))) for sym, expr in d.resistance_values]
    g = d.P["g"]
    Q = [trig(sp.diff(d.load_power, s)) for s in d.speeds]
    n = len(d.w)

    def mass(k, l):
        return sum(m * Jv[:, k].dot(Jv[:, l]) + Jw[:, k].dot(I * Jw[:, l])
                   for m, I, Jv, Jw, *_ in body_terms)

    def force(k):
        total = Q[k]
        for m, I, Jv, Jw, bv, bw, om, oa in body_terms:
            total -= m * Jv[:, k].dot(bv - vec(0, 0, g))
            total -= Jw[:, k].dot(I * bw + oa.cross(I * om))
        return total
    eom_out = [(f"M[{k}, {l}]", mass(k, l)) for k in range(n) for l in range(k, n)]
    eom_out += [(f"F[{k}]", force(k)) for k in range(n)]
    eom_out += [(f"gamma[{i}]", gamma[i]) for i in range(len(gamma))]
    lower = [f"    M[{l}, {k}] = M[{k}, {l}]" for k in range(n) for l in range(k + 1, n)]
    full = unpack["trig"] + unpack["jets"] + unpack["w"] + unpack["loads"] + unpack["par"]
    funcs = [_two_stage(
        "eom",
        "Mass matrix M (11x11) and forces F (11) of M w' = F - D^T lambda, and "
        "the constraint bias gamma (7): D w' + gamma = 0.",
        ["trig", "jc", "jp", "w", "loads", "par", "M", "F", "gamma"], full, kin,
        eom_out, lower)]
    funcs.append(_two_stage(
        "vertical_row",
        "Row of the virtual vertical speed u3 of C: M row (row[0:11]) and F "
        "(row[11]); D's u3 column is 1 in the front_height row only.",
        ["trig", "jc", "jp", "w", "loads", "par", "row"], full, kin,
        [(f"row[{k}]", mass(n, k)) for k in range(n)] + [(f"row[{n}]", force(n))]))
    funcs.append(_two_stage(
        "constraint_jacobian",
        "Velocity constraint matrix D (7x11, rows CONSTRAINT_NAMES): D w = 0.",
        ["trig", "jc", "jp", "par", "D"],
        unpack["trig"] + unpack["jets"] + unpack["par"], kin,
        [(f"D[{i}, {k}]", D[i, k]) for i in range(D.rows) for k in range(n)
         if D[i, k] != 0]))
    reduced_loads = [f"{'front_brake' if n_ == 'front_wheel_torque' else n_} = loads[{i}]"
                     for i, n_ in enumerate(LOAD_NAMES)]
    funcs.append(reduced_function(d, trig, kin, body_terms, D, gamma, Q, reduced_loads,
                                  unpack, _emit, (SPEED_NAMES, LOAD_NAMES, BRAKE_SLIP_RATE)))
    return funcs


def _geometry_functions(d, trig, unpack):
    """contact, front_contact, potential_energy, points."""
    geo = unpack["trig"] + unpack["par"]
    hol = d.holonomic
    unknowns = (1, 3, 5)            # pitch, xi, xi_rear
    outs = [(f"out[{i}]", h) for i, h in enumerate(hol)]
    outs += [(f"out[{3 + 3 * i + j}]", d.config_derivative(h, k))
             for i, h in enumerate(hol) for j, k in enumerate(unknowns)]
    funcs = [_cse_function(
        "contact",
        "Holonomic residuals out[0:3] (rear_tangent, front_height, "
        "front_tangent; m) and their Jacobian in (pitch, xi, xi_rear), row by "
        "row in out[3:12], with C held and P's jets following P.",
        ["trig", "jc", "jp", "par", "out"], unpack["trig"] + unpack["jets"] + unpack["par"],
        outs, trig)]
    e2 = d.R_E[:, 1]
    funcs.append(_cse_function(
        "front_contact",
        "The front contact P relative to C (out[0:3], A comps, m) and the "
        "front axle e2 (out[3:6], A comps).",
        ["trig", "par", "out"], geo,
        [(f"out[{i}]", d.P_contact[i]) for i in range(3)]
        + [(f"out[{3 + i}]", e2[i]) for i in range(3)], trig))
    funcs.append(_cse_function(
        "potential_energy",
        "Gravitational potential energy (J), zero with every mass centre at "
        "the datum (h = 0).",
        ["trig", "jc", "par", "out"], unpack["trig"] + unpack["jc"] + unpack["par"],
        [("out[0]", d.potential)], trig))
    pts = [d.bodies[0][2], d.bodies[1][2], d.bodies[2][2], d.bodies[3][2], d.O_F,
           d.P_contact]
    funcs.append(_cse_function(
        "points",
        "Points relative to the rear contact C, A comps (rows: rear_wheel_centre, "
        "rear_frame_com, upper_body_com, front_frame_com, front_wheel_centre, "
        "front_contact).",
        ["trig", "par", "out"], geo,
        [(f"out[{i}, {j}]", r[j]) for i, r in enumerate(pts) for j in range(3)], trig))
    return funcs


def generate(d: TerrainDerivation) -> list:
    trig = _Trig(d)
    jc_names = [str(d.jc[o]) for o in JET_ORDERS]
    jp_names = [str(d.jp[o]) for o in JET_ORDERS]
    unpack = {
        "trig": _unpack(TRIG_NAMES, "trig"),
        "jc": _unpack(jc_names, "jc"),
        "jets": _unpack(jc_names, "jc") + _unpack(jp_names, "jp"),
        "w": _unpack(SPEED_NAMES, "w"),
        "loads": _unpack(LOAD_NAMES, "loads"),
        "par": _unpack(PARAMETER_NAMES, "par"),
    }
    return _dynamics(d, trig, unpack) + _geometry_functions(d, trig, unpack)


def render(funcs, fingerprint: str) -> str:
    head = [
        '"""Generated by bikesim/physics/derive_terrain.py: do not edit; run '
        '`python -m bikesim.physics.derive_terrain`.',
        "",
        "The bicycle on a surface z = -h(x, y): conventions in "
        "bikesim/physics/derive_terrain.py.",
        '"""',
        "# flake8: noqa",
        "from math import sin, cos, sqrt",
        "",
        "from bikesim.physics.direct_jit import njit",
        "",
        f'FINGERPRINT = "{fingerprint}"',
        f"SYMPY_VERSION = \"{sp.__version__}\"",
    ] + [f"{name} = {globals()[name]!r}" for name in (
        "PARAMETER_NAMES", "LOAD_NAMES", "SPEED_NAMES", "CONFIG_NAMES", "TRIG_NAMES",
        "DEPENDENT_NAMES", "INDEPENDENT_NAMES", "CONSTRAINT_NAMES", "JET_ORDERS",
        "BRAKE_SLIP_RATE")]
    body = []
    for f in funcs:
        body += f
    return "\n".join(head + body) + "\n"


def fingerprint() -> str:
    """Hash of the derivation inputs: this script, derive_terrain_reduced,
    derive_terrain_chain, derive.py (whose names and printer it uses) and the sympy version."""
    return source_fingerprint(__file__, REDUCED, CHAIN, DERIVE)


def main(argv=None):
    import argparse
    parser = argparse.ArgumentParser(
        prog="python -m bikesim.physics.derive_terrain",
        description="Derive the terrain equations with sympy and write the "
                    f"generated module ({OUTPUT.name}; about 15 s).")
    parser.add_argument("output", nargs="?", type=pathlib.Path,
                        help="write a copy there instead (the package's module and "
                             "its numeric companion are left alone)")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    fp = fingerprint()
    text = render(generate(TerrainDerivation()), fp)
    write_generated(args.output or OUTPUT, text, fp,
                    numeric=None if args.output else NUMERIC)
    return 0


if __name__ == "__main__":
    sys.exit(main())
