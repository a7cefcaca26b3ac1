"""Symbolic derivation of the bikesim bicycle model (development tool).

Run ``python -m bikesim.physics.derive`` (needs the ``dev`` extra: sympy) to rewrite
``generated_eom/whipple.py``. The output is plain math-only Python that numba
compiles with ``cache=True``; it is committed, so riding never needs sympy.
The script is deterministic: the same sympy version regenerates the file byte
for byte (``tests/test_generated.py`` checks the fingerprint, and regenerates
and compares when sympy is available).

Conventions (written down once; see also ``bikesim/physics/conventions.py``)
--------------------------------------------------------------------
Ground frame N: x forward (at yaw 0), y right, z **down**, as Meijaard et al.
2007 (so the linearised lean/steer equations come out in their signs with no
conversion). Heights above the ground are negative z.

Coordinates ``p = [xC, yC, yaw, lean, pitch, rear_wheel, steer, front_wheel,
xi]`` (m, m, rad, ...):

* ``xC, yC``: rear contact point C in N.
* ``yaw`` (psi): heading, right-handed about the downward z: positive = turn
  right (clockwise seen from above).
* ``lean`` (phi): about the heading's forward axis a1: positive = lean right.
  Frame B (rear wheel plane) = Rz(yaw) Rx(lean).
* ``pitch`` (theta): rear frame C = B Ry(pitch), about the rear axle b2
  (pointing right); positive = nose up; zero in the benchmark's nominal
  (upright, zero steer) configuration, so the rear frame's axes are then the
  benchmark axes.
* ``rear_wheel``, ``front_wheel``: wheel rotation relative to its frame, about
  the axle pointing *left*: positive = rolling forward.
* ``steer`` (delta): front frame E = C Ry(lambda) Rz(steer) Ry(-lambda), i.e.
  right-handed about the downward steer axis: positive = turned right.
* ``xi``: locates the front contact point on the rim,
  P(xi) = front centre + rF (sin(xi) e1 + cos(xi) e3), e1, e3 the forward and
  downward axes of the (non-spinning) front frame; xi = 0 nominally.
* ``upper_lean`` (alpha): upper body relative to the rear frame about the rear
  frame's forward axis c1 through the hip point; positive = lean right.
  Rheonomic: given with its rate and acceleration.

Generalised speeds: ``w = [u1, u2, yaw', lean', pitch', rear_wheel', steer',
front_wheel', xi', upper_lean']`` where (u1, u2) is the velocity of C in the
heading frame A = Rz(yaw): an exact rotation of (xC', yC') that makes every
matrix independent of position and yaw. A virtual vertical speed u3 of C
(always zero) is carried only to obtain the rear normal force from its
multiplier.

Equations: Lagrange's equations of the first kind written through virtual
power (equivalent for these coordinates), ``M w' = F - D^T lambda``, with the
constraint rows

* r1 = u1 - rR (rear_wheel' - pitch') and r2 = u2: rear contact material point
  has no horizontal velocity (the rear contact itself holds by construction);
* r3, r4: the front contact material point has no horizontal velocity;
* r5 = d f1/dt, r6 = d f2/dt: derivatives of the holonomic contact constraints
  f1 = height of P(xi) = 0 and f2 = d f1 / d xi = 0 (P is the rim's lowest
  point).

Multipliers: the force on a wheel at its contact along the constraint's
direction is -lambda (so the upward normal force is +lambda of r5, and of the
virtual u3 row for the rear wheel).

Resistances (RESISTANCE_NAMES, ``Derivation._resistance_power``): the air's
force at the centre of pressure (x_cp, z_cp in the rear frame) from that
point's horizontal velocity less the wind (loads wind_forward, wind_right,
heading-frame comps) and the rolling couples enter the virtual power as
forces of their own; ``reduced``, ``eom`` and ``vertical_row`` compute the
air's from the speeds. The rolling couples follow the dynamic normal forces
(physics/rolling.py): ``reduced`` leaves them out, ``reduced_rolling`` adds
their terms (derive_rolling.py), ``rolling_jacobian`` gives their
generalised forces for the full equations, and ``eom`` takes their
magnitudes as the loads <wheel>_rolling_torque (zero from assemble_loads:
the outputs' path adds the couples itself). All of them zero give the
resistance-free equations (to round-off: the sums hold zero terms).
"""

from __future__ import annotations

import hashlib
import pathlib
import re
import sys

import sympy as sp

from bikesim.physics import derive_lanes, derive_rolling

ROOT = pathlib.Path(__file__).resolve().parents[2]
OUTPUT = ROOT / "generated_eom" / "whipple.py"
CORE = ROOT / "bikesim" / "physics" / "core.py"

# Order of the flat parameter array read by the generated code.
PARAMETER_NAMES = (
    "rR", "rF", "wheelbase", "trail", "steer_tilt", "g",
    "m_rw", "Ixx_rw", "Iyy_rw",
    "m_rf", "x_rf", "z_rf", "Ixx_rf", "Iyy_rf", "Izz_rf", "Ixz_rf",
    "m_ub", "x_ub", "z_ub", "Ixx_ub", "Iyy_ub", "Izz_ub", "Ixz_ub",
    "x_hip", "z_hip",
    "m_ff", "x_ff", "z_ff", "Ixx_ff", "Iyy_ff", "Izz_ff", "Ixz_ff",
    "m_fw", "Ixx_fw", "Iyy_fw",
    "x_push", "z_push",
    # air drag (resistance.py): the centre of pressure (benchmark coordinates
    # of the rear frame, m) and 0.5 rho CdA (kg/m) forward and sideways
    "x_cp", "z_cp", "drag_forward", "drag_side",
    "sin_tilt", "cos_tilt",   # derived: sin and cos of steer_tilt
)
# Generated functions on the hot path take the sines and cosines of the
# configuration, computed once per evaluation, in this order.
TRIG_NAMES = ("sin_lean", "sin_pitch", "sin_steer", "sin_xi", "sin_upper_lean",
              "cos_lean", "cos_pitch", "cos_steer", "cos_xi", "cos_upper_lean")
# Loads: generalised-force inputs of the equations, in this order.
LOAD_NAMES = (
    "steer_torque", "handlebar_torque", "roll_torque", "lateral_force",
    "rear_wheel_torque", "front_wheel_torque",
    # the wind's velocity (m/s, heading-frame comps: forward, right) and the
    # rolling resistance's couple on each wheel at full rolling (N m: Crr r N)
    "wind_forward", "wind_right", "rear_rolling_torque", "front_rolling_torque",
)
# The resistances' forces, functions of the speeds (and of the loads above)
# that the generated code computes where the speeds are known: the air's
# force at the centre of pressure (N, heading-frame comps forward, right)
# and the rolling couples (N m, about each wheel's horizontal axle direction)
RESISTANCE_NAMES = ("air_force_forward", "air_force_right",
                    "rear_rolling_couple", "front_rolling_couple")
SPEED_NAMES = (
    "u1", "u2", "yaw_rate", "lean_rate", "pitch_rate", "rear_wheel_rate",
    "steer_rate", "front_wheel_rate", "xi_rate", "upper_lean_rate",
)
CONFIG_NAMES = ("lean", "pitch", "steer", "xi", "upper_lean")
# rad/s: brakes act as Coulomb friction regularised below this wheel rate
# (so a braked wheel stops cleanly)
BRAKE_SLIP_RATE = 0.5
# rad/s: rolling resistance likewise fades in below this rolling rate (so a
# stopped bicycle stays stopped)
ROLLING_SLIP_RATE = 0.5


def Rx(a):
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(a):
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(a):
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def vec(*xs):
    return sp.Matrix(xs)


class Derivation:
    """All symbolic quantities of the model, built once."""

    def __init__(self):
        P = {n: sp.Symbol(n, real=True) for n in PARAMETER_NAMES}
        self.P = P
        self.q = [sp.Symbol(n, real=True) for n in CONFIG_NAMES]
        phi, theta, delta, xi, alpha = self.q
        self.w = [sp.Symbol(n, real=True) for n in SPEED_NAMES]
        u1, u2, dpsi, dphi, dtheta, dbR, ddelta, dbF, dxi, dalpha = self.w
        self.u3 = sp.Symbol("u3", real=True)
        self.speeds = self.w + [self.u3]          # u3 last: virtual
        self.dq = [dphi, dtheta, ddelta, dxi, dalpha]  # rates of self.q
        self.loads = [sp.Symbol(n, real=True) for n in LOAD_NAMES]

        rR, rF, lam = P["rR"], P["rF"], P["steer_tilt"]
        w_, c_ = P["wheelbase"], P["trail"]

        R_B = Rx(phi)
        R_C = R_B * Ry(theta)
        R_S = Ry(lam) * Rz(delta) * Ry(-lam)
        R_E = R_C * R_S
        R_U = R_C * Rx(alpha)
        self.R_C, self.R_E = R_C, R_E

        def rear_point(x, z):       # benchmark coordinates, rear frame
            return O_R + R_C * vec(x, 0, z + rR)

        O_R = R_B * vec(0, 0, -rR)
        s0 = vec(w_ + c_, 0, rR)    # steer axis meets ground, rel. rear axle

        def front_point(x, z):      # benchmark coordinates, front frame
            return O_R + R_C * (s0 + R_S * (vec(x, 0, z + rR) - s0))

        hip = rear_point(P["x_hip"], P["z_hip"])
        r_rf = rear_point(P["x_rf"], P["z_rf"])
        r_ub = hip + R_U * vec(P["x_ub"] - P["x_hip"], 0, P["z_ub"] - P["z_hip"])
        r_ff = front_point(P["x_ff"], P["z_ff"])
        O_F = front_point(w_, -rF)
        r_push = rear_point(P["x_push"], P["z_push"])
        r_cp = rear_point(P["x_cp"], P["z_cp"])
        d_E = rF * vec(sp.sin(xi), 0, sp.cos(xi))   # centre -> P, E comps
        P_contact = O_F + R_E * d_E
        self.O_F, self.P_contact = O_F, P_contact

        # Angular velocities, structurally so relative rates stay simple.
        s_axis = vec(sp.sin(lam), 0, sp.cos(lam))      # steer axis, C comps
        w_B = vec(dphi, 0, dpsi)                       # A comps
        w_C = R_C.T * w_B + vec(0, dtheta, 0)          # C comps
        w_RW = w_C + vec(0, -dbR, 0)                   # C comps
        w_U = Rx(alpha).T * w_C + vec(dalpha, 0, 0)    # U comps
        w_E_C = w_C + ddelta * s_axis                  # front frame, C comps
        w_E = R_S.T * w_E_C                            # E comps
        w_FW = w_E + vec(0, -dbF, 0)                   # E comps

        def inertia(prefix, axisym=False):
            if axisym:
                return sp.diag(P["Ixx_" + prefix], P["Iyy_" + prefix],
                               P["Ixx_" + prefix])
            I = P
            return sp.Matrix([
                [I["Ixx_" + prefix], 0, I["Ixz_" + prefix]],
                [0, I["Iyy_" + prefix], 0],
                [I["Ixz_" + prefix], 0, I["Izz_" + prefix]]])

        # (name, mass, position rel. C in A comps, inertia, angular velocity,
        # angular velocity of the axes its components are taken in). The
        # wheels use their (non-spinning) frame's axes, where an
        # axisymmetric inertia is constant: dH/dt = I dw/dt + w_axes x I w.
        self.bodies = [
            ("rw", P["m_rw"], O_R, inertia("rw", True), w_RW, w_C),
            ("rf", P["m_rf"], r_rf, inertia("rf"), w_C, w_C),
            ("ub", P["m_ub"], r_ub, inertia("ub"), w_U, w_U),
            ("ff", P["m_ff"], r_ff, inertia("ff"), w_E, w_E),
            ("fw", P["m_fw"], O_F, inertia("fw", True), w_FW, w_E),
        ]

        # Loads through virtual power: torque pairs use relative angular
        # velocities (C comps), forces the velocity of their point.
        c1 = vec(1, 0, 0)
        a1, a2 = vec(1, 0, 0), vec(0, 1, 0)
        w_C_A = w_B + dtheta * R_B[:, 1]
        T_s, T_h, T_r, F_l, T_rw, T_fw = self.loads[:6]
        self.resistances = [sp.Symbol(n, real=True) for n in RESISTANCE_NAMES]
        self.load_power = (
            T_s * s_axis.dot(w_E_C - w_C)             # steer torque pair
            + T_h * c1.dot(w_E_C - w_C)               # hands on bar vs body
            + T_r * a1.dot(w_C_A)                     # roll torque, ground
            + F_l * a2.dot(self.velocity(r_push))     # lateral push
            + T_rw * vec(0, -1, 0).dot(w_RW - w_C)    # drive/brake, rear
            + T_fw * vec(0, -1, 0).dot(w_FW - w_E)    # brake, front
            + self._resistance_power(r_cp, R_C * w_RW, R_E * w_FW)
        )

        # Constraints.
        w_FW_A = R_E * w_FW
        v_Pmat = self.velocity(O_F) + w_FW_A.cross(R_E * d_E)
        f1 = P_contact[2]
        f2 = sp.diff(f1, xi)
        self.f = (f1, f2)
        self.rows = [
            u1 - rR * (dbR - dtheta),
            u2,
            v_Pmat[0],
            v_Pmat[1],
            self.rate(f1) + self.u3,   # C_z moves P_z too (virtual u3 only)
            self.rate(f2),
        ]
        self.potential = sum(-b[1] * P["g"] * b[2][2] for b in self.bodies)

    def _resistance_power(self, r_cp, w_rear, w_front):
        """The resistances' virtual power, and (self.resistance_values) the
        expressions of their forces in the speeds.

        Air: the force (air_force_forward, air_force_right) at the centre
        of pressure, -|v_air| (drag_forward va1, drag_side va2) with v_air
        the horizontal velocity of the point less the wind's (heading-frame
        comps; the vertical is left out).

        Rolling: each wheel's normal force acts Crr r ahead of its contact,
        along the ground, in the wheel's direction of travel t: the couple
        (Crr r N) t x up = (Crr r N) h on the wheel (h: its axle's horizontal
        direction, unit, to the right), against the ground, whose power is
        that couple's component along h times the wheel's absolute angular
        velocity. Its magnitude Crr r N is the load <wheel>_rolling_torque,
        faded in below ROLLING_SLIP_RATE of the wheel's rate relative to its
        frame (the rolling rate -h . w but for the frame's own small turn
        about h: cheaper, and all the fade needs is its sign near rest)."""
        a2 = vec(0, 1, 0)
        e2 = self.R_E[:, 1]
        h_front = vec(e2[0], e2[1], 0) / sp.sqrt(e2[0] ** 2 + e2[1] ** 2)
        v_cp = self.velocity(r_cp)
        F_a1, F_a2, C_r, C_f = self.resistances
        wind_1, wind_2, roll_r, roll_f = self.loads[6:]
        P = self.P
        va1 = v_cp[0].subs(self.u3, 0) - wind_1
        va2 = v_cp[1].subs(self.u3, 0) - wind_2
        speed_air = sp.sqrt(va1 ** 2 + va2 ** 2)
        one = sp.Float(1.0)

        def fade(rate):
            return sp.Min(one, sp.Max(-one, rate / sp.Float(ROLLING_SLIP_RATE)))
        spin_r = a2.dot(w_rear)
        spin_f = h_front.dot(w_front)
        rear_rate, front_rate = self.w[5], self.w[7]
        self.resistance_values = [
            (F_a1, -P["drag_forward"] * speed_air * va1),
            (F_a2, -P["drag_side"] * speed_air * va2),
            (C_r, roll_r * fade(rear_rate)),
            (C_f, roll_f * fade(front_rate)),
        ]
        return F_a1 * v_cp[0] + F_a2 * v_cp[1] + C_r * spin_r + C_f * spin_f

    def velocity(self, r):
        """Inertial velocity (A comps) of a point at r (rel. C, A comps)."""
        u1, u2, dpsi = self.w[0], self.w[1], self.w[2]
        v = vec(u1, u2, self.u3) + sum(
            (sp.diff(r, qk) * dqk for qk, dqk in zip(self.q, self.dq)),
            sp.zeros(3, 1))
        return v + vec(0, 0, dpsi).cross(r)

    def rate(self, expr):
        """Time derivative of a function of the configuration q."""
        return sum(sp.diff(expr, qk) * dqk for qk, dqk in zip(self.q, self.dq))


def _emit(name, doc, args, unpack, assignments, outputs, indent="    ", code=None,
          options=""):
    """Straight-line function: CSE'd temporaries then output stores (code:
    the printer, _code unless given; options: more njit arguments)."""
    code = code or _code
    lines = ["", "", f"@njit(cache=True, _nrt=False, error_model=\"numpy\"{options})",
             f"def {name}({', '.join(args)}):",
             f'{indent}"""{doc}"""']
    lines += [indent + u for u in unpack]
    for sym, expr in assignments:
        lines.append(f"{indent}{sym} = {code(expr)}")
    for target, expr in outputs:
        lines.append(f"{indent}{target} = {code(expr)}")
    return lines


from sympy.printing.pycode import PythonCodePrinter  # noqa: E402


class _Printer(PythonCodePrinter):
    def _print_Pow(self, expr, rational=False):
        base, exp = expr.as_base_exp()
        if exp == 2:
            b = self._print(base)
            return f"{b}*{b}" if base.is_Symbol else f"({b})*({b})"
        return super()._print_Pow(expr, rational)


_PRINTER = _Printer({"standard": "python3", "fully_qualified_modules": False})


def _code(expr):
    return _PRINTER.doprint(expr)


class _TreePrinter(_Printer):
    """Sums as balanced trees of additions: a flat chain of n terms is n
    dependent additions (the compiler keeps the order of floating-point
    operations), a tree about log2(n), so a long sum is not a chain of
    latencies."""

    def _print_Add(self, expr, order=None):
        terms = self._as_ordered_terms(expr, order=order)
        if len(terms) <= 3:
            return super()._print_Add(expr, order)
        half = len(terms) // 2
        left = self._print(sp.Add(*terms[:half], evaluate=False))
        right = self._print(sp.Add(*terms[half:], evaluate=False))
        return f"({left}) + ({right})"


_TREE_PRINTER = _TreePrinter({"standard": "python3", "fully_qualified_modules": False})


def _tree_code(expr):
    return _TREE_PRINTER.doprint(expr)


class _Trig:
    """Replaces sin/cos of the configuration (and of the steer tilt) by
    symbols: the hot-path functions get them precomputed."""

    def __init__(self, d):
        lam = d.P["steer_tilt"]
        self.tilt = {sp.sin(lam): sp.Symbol("sin_tilt", real=True),
                     sp.cos(lam): sp.Symbol("cos_tilt", real=True)}
        self.config = dict(self.tilt)
        for i, qk in enumerate(d.q):
            self.config[sp.sin(qk)] = sp.Symbol(TRIG_NAMES[i], real=True)
            self.config[sp.cos(qk)] = sp.Symbol(TRIG_NAMES[5 + i], real=True)
        self.q = set(d.q)

    def __call__(self, expr, config=True):
        out = expr.xreplace(self.config if config else self.tilt)
        if config:
            left = [f for f in out.atoms(sp.Function)
                    if f.free_symbols & self.q]
            assert not left, f"trig of the configuration left: {left[:3]}"
        return out


def _cse_function(name, doc, args, unpack, targets_exprs, sub=None):
    targets = [t for t, _ in targets_exprs]
    exprs = [sub(e) if sub else e for _, e in targets_exprs]
    temps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("t"),
                            order="canonical")
    return _emit(name, doc, args, unpack, temps, list(zip(targets, reduced)))


def _unpack(names, array):
    return [f"{n} = {array}[{i}]" for i, n in enumerate(names)]


def generate(d: Derivation) -> list:
    par_unpack = _unpack(PARAMETER_NAMES, "par")
    q_unpack = _unpack(CONFIG_NAMES, "q")
    w_unpack = _unpack(SPEED_NAMES, "w")
    load_unpack = _unpack(LOAD_NAMES, "loads")
    trig_unpack = _unpack(TRIG_NAMES, "trig")
    n = len(d.w)
    funcs = []
    trig = _Trig(d)
    tilt_only = lambda e: trig(e, config=False)  # noqa: E731

    # --- eom: mass matrix and forces. Two stages: kinematic quantities
    # (Jacobians, bias accelerations, angular velocities) as temporaries,
    # then M and F as bilinear forms of those temporaries, so nothing is
    # expanded and structural zeros drop out.
    kin = []          # (symbol, expr)
    body_terms = []

    def temp(label, expr):
        if expr == 0:
            return sp.Integer(0)
        s = sp.Symbol(label, real=True)
        kin.append((s, expr))
        return s

    speeds_all = d.speeds
    for name, m, r, I, omega, omega_axes in d.bodies:
        v = d.velocity(r)
        Jv = v.jacobian(speeds_all)
        bias_v = (sum((sp.diff(v, qk) * dqk for qk, dqk in zip(d.q, d.dq)),
                      sp.zeros(3, 1))
                  + vec(0, 0, d.w[2]).cross(v))
        Jw = omega.jacobian(speeds_all)
        bias_w = sum((sp.diff(omega, qk) * dqk for qk, dqk in zip(d.q, d.dq)),
                     sp.zeros(3, 1))
        # Speeds enter linearly, so the bias and omega are evaluated with
        # the virtual u3 = 0 (it only contributes its Jacobian column).
        sub0 = {d.u3: 0}
        Jv_s = sp.Matrix(3, len(speeds_all), lambda i, k:
                         temp(f"jv_{name}_{i}_{k}", Jv[i, k]))
        Jw_s = sp.Matrix(3, len(speeds_all), lambda i, k:
                         temp(f"jw_{name}_{i}_{k}", Jw[i, k]))
        bv_s = sp.Matrix(3, 1, lambda i, _:
                         temp(f"bv_{name}_{i}", bias_v[i].subs(sub0)))
        bw_s = sp.Matrix(3, 1, lambda i, _:
                         temp(f"bw_{name}_{i}", bias_w[i].subs(sub0)))
        om_s = sp.Matrix(3, 1, lambda i, _:
                         temp(f"om_{name}_{i}", omega[i].subs(sub0)))
        if omega_axes is omega:
            oa_s = om_s
        else:
            oa_s = sp.Matrix(3, 1, lambda i, _:
                             temp(f"oa_{name}_{i}", omega_axes[i].subs(sub0)))
        body_terms.append((m, I, Jv_s, Jw_s, bv_s, bw_s, om_s, oa_s))

    g = d.P["g"]
    Qload = [sp.diff(d.load_power, s) for s in speeds_all]

    def mass(k, l):
        return sum(m * Jv[:, k].dot(Jv[:, l]) + Jw[:, k].dot(I * Jw[:, l])
                   for m, I, Jv, Jw, *_ in body_terms)

    def force(k):
        total = Qload[k]
        for m, I, Jv, Jw, bv, bw, om, oa in body_terms:
            total -= m * Jv[:, k].dot(bv - vec(0, 0, g))
            total -= Jw[:, k].dot(I * bw + oa.cross(I * om))
        return total

    # constraints: D (q only) and gamma = (dD/dt) w, the latter CSE'd with
    # the kinematics inside eom
    rows = [r.subs(d.u3, 0) for r in d.rows]
    Dm = sp.Matrix(rows).jacobian(d.w)
    gamma = [temp(f"gam_{i}", sum(sp.diff(r, qk) * dqk
                                  for qk, dqk in zip(d.q, d.dq)))
             for i, r in enumerate(rows)]

    stage2 = []
    for k in range(n):
        for l in range(k, n):
            stage2.append((f"M[{k}, {l}]", mass(k, l)))
    for k in range(n):
        stage2.append((f"F[{k}]", force(k)))
    for i in range(6):
        stage2.append((f"gamma[{i}]", gamma[i]))
    lower = [f"    M[{l}, {k}] = M[{k}, {l}]" for k in range(n)
             for l in range(k + 1, n)]

    # the resistances' forces from the speeds (eom and vertical_row have w)
    kin.extend((sym, expr.subs(d.u3, 0)) for sym, expr in d.resistance_values)
    kin_cse = []

    def two_stage(name, doc, args, unpack, outputs, tail=()):
        if not kin_cse:
            temps, reduced = sp.cse([trig(e) for _, e in kin],
                                    symbols=sp.numbered_symbols("t"),
                                    order="canonical")
            kin_cse.extend(temps + list(zip([s for s, _ in kin], reduced)))
        assigns = kin_cse
        outputs = [(t, trig(e)) for t, e in outputs]
        # Keep only what the outputs need.
        needed = set()
        for _, e in outputs:
            needed |= e.free_symbols
        keep = []
        for s, e in reversed(assigns):
            if s in needed:
                keep.append((s, e))
                needed |= e.free_symbols
        keep.reverse()
        t2, red2 = sp.cse([e for _, e in outputs],
                          symbols=sp.numbered_symbols("s"), order="canonical")
        lines = _emit(name, doc, args, unpack, keep + t2,
                      list(zip([t for t, _ in outputs], red2)))
        return lines + list(tail)

    funcs.append(two_stage(
        "eom",
        "Mass matrix M (10x10) and forces F (10) of M w' = F - D^T lambda, "
        "and the constraint bias gamma = (dD/dt) w (D w' + gamma = 0).",
        ["trig", "w", "loads", "par", "M", "F", "gamma"],
        trig_unpack + w_unpack + load_unpack + par_unpack,
        stage2, lower))

    reduced_loads = [f"{'front_brake' if n_ == 'front_wheel_torque' else n_} = loads[{i}]"
                     for i, n_ in enumerate(LOAD_NAMES)]
    funcs.extend(_reduced(d, trig, body_terms, kin, Qload, Dm, gamma_exprs(d, rows),
                          trig_unpack + reduced_loads + par_unpack))

    u3i = len(speeds_all) - 1
    funcs.append(two_stage(
        "vertical_row",
        "Row of the virtual vertical speed u3 of C: M row (10) and F.",
        ["trig", "w", "loads", "par", "row"],
        trig_unpack + w_unpack + load_unpack + par_unpack,
        [(f"row[{k}]", mass(u3i, k)) for k in range(n)]
        + [(f"row[{n}]", force(u3i))]))

    funcs.append(_cse_function(
        "rolling_jacobian",
        "The generalised forces of a unit rolling couple on each wheel on the "
        "10 speeds (out[0:10] rear, out[10:20] front; the couple's virtual "
        "power is the couple times the wheel's spin): configuration only.",
        ["trig", "par", "out"], trig_unpack + par_unpack,
        [(f"out[{10 * c + k}]", sp.diff(Qload[k], couple)) for c, couple in
         enumerate(d.resistances[2:4]) for k in range(n)], sub=trig))
    funcs.append(_cse_function(
        "constraint_jacobian",
        "Velocity constraint matrix D (6x10): D w = 0.",
        ["trig", "par", "D"], trig_unpack + par_unpack,
        [(f"D[{i}, {k}]", Dm[i, k]) for i in range(6) for k in range(n)
         if Dm[i, k] != 0], sub=trig))

    # --- holonomic contact constraints and their Jacobian in (pitch, xi)
    theta, xi = d.q[1], d.q[3]
    f1, f2 = d.f
    e2 = d.R_E[:, 1]
    funcs.append(_cse_function(
        "contact",
        "Holonomic residuals f1, f2, d(f1, f2)/d(pitch, xi), front axle e2 "
        "(A comps).",
        ["q", "par", "out"], q_unpack + par_unpack,
        [("out[0]", f1), ("out[1]", f2),
         ("out[2]", sp.diff(f1, theta)), ("out[3]", sp.diff(f1, xi)),
         ("out[4]", sp.diff(f2, theta)), ("out[5]", sp.diff(f2, xi)),
         ("out[6]", e2[0]), ("out[7]", e2[1]), ("out[8]", e2[2])],
        sub=tilt_only))
    funcs.append(_cse_function(
        "contact_of_trig",
        "contact() from the sines and cosines of the configuration (trig, "
        "as TRIG_NAMES), for a stepping loop that has them: f1, f2 and their "
        "derivatives in (pitch, xi).",
        ["trig", "par", "out"], trig_unpack + par_unpack,
        [("out[0]", f1), ("out[1]", f2),
         ("out[2]", sp.diff(f1, theta)), ("out[3]", sp.diff(f1, xi)),
         ("out[4]", sp.diff(f2, theta)), ("out[5]", sp.diff(f2, xi))],
        sub=trig))

    funcs.append(_cse_function(
        "potential_energy",
        "Gravitational potential energy (J), zero with all mass centres at "
        "ground height.",
        ["trig", "par", "out"], trig_unpack + par_unpack,
        [("out[0]", d.potential)], sub=trig))

    # --- positions of the bodies and contact points, for renderers/tests
    pts = [("rear_wheel_centre", d.bodies[0][2]), ("rear_frame_com", d.bodies[1][2]),
           ("upper_body_com", d.bodies[2][2]), ("front_frame_com", d.bodies[3][2]),
           ("front_wheel_centre", d.O_F), ("front_contact", d.P_contact)]
    outs = []
    for i, (_, r) in enumerate(pts):
        for j in range(3):
            outs.append((f"out[{i}, {j}]", r[j]))
    funcs.append(_cse_function(
        "points",
        "Points relative to the rear contact, heading-frame comps (rows: "
        + ", ".join(n for n, _ in pts) + ").",
        ["q", "par", "out"], q_unpack + par_unpack, outs, sub=tilt_only))

    return funcs


def gamma_exprs(d, rows):
    """The constraint rows' bias: (dD/dt) w, from their q-dependence."""
    return [sum(sp.diff(r, qk) * dqk for qk, dqk in zip(d.q, d.dq)) for r in rows]


# Independent speeds of the reduced equations, in this order (the columns
# of B), and where they sit among the speeds.
INDEPENDENT_NAMES = ("lean_rate", "steer_rate", "rear_wheel_rate", "upper_lean_rate")


def _chain_biases(d, W, trig):
    """The translational acceleration biases of the bodies and the
    constraint biases, by rigid-body recursion rather than by differentiating
    their velocities: every point is a chain of vectors fixed in the rear
    frame's or front frame's parts, so with each part's angular velocity w
    and angular acceleration bias a (relative to the heading frame A) a
    vector rho fixed in it has rate w x rho and acceleration bias
    a x rho + w x (w x rho). Returns (configuration-only values, values of
    the speeds): lists of (symbol, expression), the latter ending with the
    bv_<body>_<i> and gam_<i> the rest of the reduced equations use.

    The same quantities as the differentiated forms (a test compares the
    two), in far fewer operations: the differentiated ones are quadratic
    forms in the rates with a trigonometric polynomial per coefficient."""
    P = d.P
    phi, theta, delta, xi, alpha = d.q
    S = lambda n: sp.Symbol(n, real=True)          # noqa: E731
    rR, rF, lam = P["rR"], P["rF"], P["steer_tilt"]
    R_B = Rx(phi)
    R_C = R_B * Ry(theta)
    R_S = Ry(lam) * Rz(delta) * Ry(-lam)
    R_E = R_C * R_S
    R_U = R_C * Rx(alpha)
    s0 = vec(P["wheelbase"] + P["trail"], 0, rR)
    q_only = []

    def named(label, v):
        """A configuration-only vector as symbols (zero components stay 0)."""
        out = []
        for i in range(3):
            e = v[i]
            if e == 0:
                out.append(sp.Integer(0))
            else:
                sym = S(f"{label}_{i}")
                q_only.append((sym, trig(e)))
                out.append(sym)
        return sp.Matrix(out)

    def local(x, z):
        return vec(x, 0, z + rR)
    b2 = named("ax_b2", R_B[:, 1])
    s_axis = named("ax_steer", R_C * vec(sp.sin(lam), 0, sp.cos(lam)))
    c1 = named("ax_c1", R_C[:, 0])
    e2 = named("ax_e2", R_E[:, 1])
    O_R = named("sg_axle", R_B * vec(0, 0, -rR))
    d_E = rF * vec(sp.sin(xi), 0, sp.cos(xi))
    seg = {
        "rf": [("C", named("sg_rf", R_C * local(P["x_rf"], P["z_rf"])))],
        "hip": [("C", named("sg_hip", R_C * local(P["x_hip"], P["z_hip"])))],
        "ub": [("U", named("sg_ub", R_U * vec(P["x_ub"] - P["x_hip"], 0,
                                              P["z_ub"] - P["z_hip"])))],
        "s0": [("C", named("sg_s0", R_C * s0))],
        "ff": [("E", named("sg_ff", R_E * (local(P["x_ff"], P["z_ff"]) - s0)))],
        "fw": [("E", named("sg_fw", R_E * (local(P["wheelbase"], -rF) - s0)))],
    }
    rho_P = named("sg_p", R_E * d_E)
    t1 = named("sg_p1", R_E * sp.diff(d_E, xi))
    t2 = named("sg_p2", R_E * sp.diff(d_E, xi, 2))
    t3 = named("sg_p3", R_E * sp.diff(d_E, xi, 3))
    # positions relative to the rear contact (for the heading frame's turn)
    chains = {
        "rw": [("B", O_R)],
        "rf": [("B", O_R)] + seg["rf"],
        "ub": [("B", O_R)] + seg["hip"] + seg["ub"],
        "ff": [("B", O_R)] + seg["s0"] + seg["ff"],
        "fw": [("B", O_R)] + seg["s0"] + seg["fw"],
    }

    dphi, dth, ddel, dxi, dal = (W["lean_rate"], W["pitch_rate"], W["steer_rate"],
                                 W["xi_rate"], W["upper_lean_rate"])
    dpsi, dbF = W["yaw_rate"], W["front_wheel_rate"]
    a1 = vec(1, 0, 0)
    w = {"B": dphi * a1}
    w["C"] = w["B"] + dth * b2
    w["E"] = w["C"] + ddel * s_axis
    w["U"] = w["C"] + dal * c1
    acc = {"B": sp.zeros(3, 1)}
    acc["C"] = dth * w["B"].cross(b2)
    acc["E"] = acc["C"] + ddel * w["C"].cross(s_axis)
    acc["U"] = acc["C"] + dal * w["C"].cross(c1)

    def rates(chain):
        """(position, rate, acceleration bias), relative to the heading frame."""
        r = sp.zeros(3, 1)
        v = sp.zeros(3, 1)
        a = sp.zeros(3, 1)
        for frame, rho in chain:
            r += rho
            wr = w[frame].cross(rho)
            v += wr
            a += acc[frame].cross(rho) + w[frame].cross(wr)
        return r, v, a
    Om = vec(0, 0, dpsi)
    u = vec(W["u1"], 0, 0)                          # u2 = 0; u3 is virtual (0)
    speed_vals = []
    for name, *_ in d.bodies:
        r, v_rel, a_rel = rates(chains[name])
        v = u + Om.cross(r) + v_rel
        bias = a_rel + Om.cross(v_rel) + Om.cross(v)
        for i in range(3):
            speed_vals.append((S(f"bv_{name}_{i}"), bias[i]))
    # the constraint rows' biases: the holonomic rates (rows 4, 5), then the
    # front contact's material point (rows 2, 3)
    r_F, v_F, a_F = rates(chains["fw"])
    v_P = v_F + w["E"].cross(rho_P) + dxi * t1
    a_P = a_F + acc["E"].cross(rho_P) + w["E"].cross(w["E"].cross(rho_P)) \
        + 2 * dxi * w["E"].cross(t1) + dxi * dxi * t2
    g5 = acc["E"].cross(t1) + w["E"].cross(w["E"].cross(t1)) \
        + 2 * dxi * w["E"].cross(t2) + dxi * dxi * t3
    w_fw = w["E"] - dbF * e2
    acc_fw = acc["E"] - dbF * w["E"].cross(e2)
    Wt = Om + w_fw
    g23 = Om.cross(v_F) + a_F + acc_fw.cross(rho_P) + Wt.cross(w["E"].cross(rho_P) + dxi * t1)
    speed_vals += [(S("gam_2"), g23[0]), (S("gam_3"), g23[1]),
                   (S("gam_4"), a_P[2]), (S("gam_5"), g5[2])]
    del v_P
    return q_only, speed_vals


def _reduced(d, trig, body_terms, kin, Qload, Dm, gamma, unpack):
    """``reduced``: the partitioned equations in the independent speeds,
    M4 wi' = F4 (plus the torque an imposed speed takes), as one
    straight-line function, so that an RHS needs neither the 10x10 mass
    matrix nor any array.

    The constraint structure makes the partitioning explicit: the rear
    rolling rows give u2 = 0 and u1 = rR (rear_wheel' - pitch'); the two
    holonomic rate rows involve only lean', pitch', steer' and xi' (a 2x2
    system in pitch' and xi', the Newton Jacobian of the contact); the two
    front rolling rows then give yaw' and front_wheel' (another 2x2). So B
    (w = B wi) and the dependent accelerations' offset ca (w' = B wi' + ca)
    come from two 2x2 solves each, and with every body's partial
    velocities projected on the independent speeds (Kane's method) the
    reduced mass matrix and forces are sums over the bodies:
    M4 = sum m vt' vt + wt' I wt, F4 = B' Q - sum m vt' (Jv ca + a_bias - g)
    + wt' (I (Jw ca + alpha_bias) + w_axes x I w)."""
    W = dict(zip(SPEED_NAMES, d.w))
    S = lambda n: sp.Symbol(n, real=True)          # noqa: E731
    kin_of = dict(kin)
    n = len(d.w)
    ind = [SPEED_NAMES.index(n_) for n_ in INDEPENDENT_NAMES]
    iu1, iu2, ipsi, iphi, ith, irw, idel, ifw, ixi, iul = (
        SPEED_NAMES.index(k) for k in SPEED_NAMES)

    def dsym(i, k):
        e = Dm[i, k]
        return sp.Integer(0) if e == 0 else S(f"d_{i}_{k}")
    # stage 1 (configuration only): the constraint entries, the bodies'
    # Jacobians and the loads' generalised forces
    stage1 = [(S(f"d_{i}_{k}"), trig(Dm[i, k])) for i in range(2, 6) for k in range(n)
              if Dm[i, k] != 0]
    jac = [e for m, I, Jv, Jw, *_ in body_terms for e in list(Jv) + list(Jw)]
    for s_ in sorted({x for e in jac for x in sp.sympify(e).free_symbols
                      if x in kin_of}, key=str):
        stage1.append((s_, trig(kin_of[s_])))
    q_sym = [S(f"q_{k}") for k in range(n)]

    # stage 2: B. Rows 4, 5 in (pitch', xi'); rows 2, 3 in (yaw', front wheel')
    # once u1 = rR (rear_wheel' - pitch') is in.
    rR = d.P["rR"]
    stage2 = []
    det1, det2 = S("det_contact"), S("det_front")
    inv1, inv2 = S("inv_det_contact"), S("inv_det_front")
    stage2.append((det1, dsym(4, ith) * dsym(5, ixi) - dsym(4, ixi) * dsym(5, ith)))
    stage2.append((det2, dsym(2, ipsi) * dsym(3, ifw) - dsym(2, ifw) * dsym(3, ipsi)))
    stage2 += [(inv1, 1 / det1), (inv2, 1 / det2)]
    B = {}            # (speed index, column) -> expr or symbol

    def solve2(a, b, c, e, r1, r2):
        """[a b; c e] x = [r1; r2] by Cramer (det precomputed)."""
        return (r1 * e - b * r2), (a * r2 - c * r1)
    for j, col in enumerate(ind[:3]):
        # pitch', xi' from the holonomic rows
        r4 = -dsym(4, col) if col != irw else sp.Integer(0)
        r5 = -dsym(5, col) if col != irw else sp.Integer(0)
        nt, nx = solve2(dsym(4, ith), dsym(4, ixi), dsym(5, ith), dsym(5, ixi), r4, r5)
        th, xi_ = S(f"b_pitch_{j}"), S(f"b_xi_{j}")
        stage2 += [(th, nt * inv1), (xi_, nx * inv1)]
        u1 = S(f"b_u1_{j}")
        stage2.append((u1, rR * ((1 if col == irw else 0) - th)))
        own2 = dsym(2, col) if col not in (irw,) else sp.Integer(0)
        own3 = dsym(3, col) if col not in (irw,) else sp.Integer(0)
        r2 = -(dsym(2, iu1) * u1 + dsym(2, ith) * th + own2)
        r3 = -(dsym(3, iu1) * u1 + dsym(3, ith) * th + own3)
        npsi, nfw = solve2(dsym(2, ipsi), dsym(2, ifw), dsym(3, ipsi), dsym(3, ifw), r2, r3)
        ps, fw = S(f"b_yaw_{j}"), S(f"b_fw_{j}")
        stage2 += [(ps, npsi * inv2), (fw, nfw * inv2)]
        B.update({(col, j): sp.Integer(1), (ith, j): th, (ixi, j): xi_, (iu1, j): u1,
                  (ipsi, j): ps, (ifw, j): fw})
    B[(iul, 3)] = sp.Integer(1)
    wi = [W[k] for k in INDEPENDENT_NAMES]
    # stage 3: the dependent speeds
    stage3 = []
    for k, name in ((ith, "pitch_rate"), (ixi, "xi_rate"), (iu1, "u1"), (ipsi, "yaw_rate"),
                    (ifw, "front_wheel_rate")):
        stage3.append((W[name], sum(B.get((k, j), 0) * wi[j] for j in range(3))))
    stage3.append((W["u2"], sp.Integer(0)))
    # the front brake's torque follows the front wheel's rate (a dependent
    # speed, known only here): regularised Coulomb friction
    T_fw = d.loads[LOAD_NAMES.index("front_wheel_torque")]
    one = sp.Float(1.0)
    stage3.append((T_fw, -S("front_brake") * sp.Min(one, sp.Max(
        -one, W["front_wheel_rate"] / sp.Float(BRAKE_SLIP_RATE)))))
    # so does the air's force at the centre of pressure. The rolling
    # couples are not in F4: they follow the dynamic normal forces, which
    # the kernel couples in (physics/rolling.py, derive_rolling.py)
    couples = d.resistances[2:4]
    Qc = [[sp.diff(e, c_) for c_ in couples] for e in Qload]
    Qload = [e.xreplace(dict.fromkeys(couples, 0)) for e in Qload]
    assert Qload[n] == 0 and Qc[n] == [0, 0]    # nothing works in the lift u3
    stage_resist = [(sym, trig(expr).xreplace({W["u2"]: 0}))
                    for sym, expr in d.resistance_values if sym not in couples]

    # stage 4 (speeds): constraint biases, the bodies' bias accelerations
    # and angular velocities
    # (the loads' generalised forces here: the front brake's torque is known
    # only once the speeds are)
    # u2 is zero (the rear contact does not slide sideways): put it in now,
    # since a product with a variable holding 0.0 still costs its operations
    no_u2 = {W["u2"]: 0}
    stage4 = [(q_sym[k], trig(Qload[k]).xreplace(no_u2)) for k in range(n) if Qload[k] != 0]
    # the translational and constraint biases by recursion (_chain_biases),
    # the angular ones (small) as differentiated
    chain_q, chain_w = _chain_biases(d, W, trig)
    stage1 += chain_q
    used = {x for m, I, Jv, Jw, bv, bw, om, oa in body_terms for x in bv if x != 0}
    stage4 += [(s_, e) for s_, e in chain_w
               if s_ in used or s_.name.startswith("gam_")]
    # (a body whose axes turn with it has oa = om: each symbol once)
    bias_syms = list(dict.fromkeys(x for m, I, Jv, Jw, bv, bw, om, oa in body_terms
                                   for x in list(bw) + list(om) + list(oa) if x != 0))
    for s_ in bias_syms:
        if s_ in kin_of:
            stage4.append((s_, trig(kin_of[s_]).xreplace(no_u2)))
    g_ = lambda i: S(f"gam_{i}") if gamma[i] != 0 else sp.Integer(0)  # noqa: E731

    # stage 5: ca, then the projection on the independent speeds
    stage5 = []
    nt, nx = solve2(dsym(4, ith), dsym(4, ixi), dsym(5, ith), dsym(5, ixi), -g_(4), -g_(5))
    ca = {ith: S("ca_pitch"), ixi: S("ca_xi"), iu1: S("ca_u1"), ipsi: S("ca_yaw"),
          ifw: S("ca_fw")}
    stage_ca = [(ca[ith], nt * inv1), (ca[ixi], nx * inv1), (ca[iu1], -rR * ca[ith])]
    r2 = -(g_(2) + dsym(2, iu1) * ca[iu1] + dsym(2, ith) * ca[ith])
    r3 = -(g_(3) + dsym(3, iu1) * ca[iu1] + dsym(3, ith) * ca[ith])
    npsi, nfw = solve2(dsym(2, ipsi), dsym(2, ifw), dsym(3, ipsi), dsym(3, ifw), r2, r3)
    stage_ca += [(ca[ipsi], npsi * inv2), (ca[ifw], nfw * inv2)]
    g = d.P["g"]
    stage_bias = []
    rolling_bodies = []
    M4 = [[sp.Integer(0)] * 4 for _ in range(4)]
    F4 = [sp.Integer(0)] * 4
    for j in range(4):
        F4[j] = sum(B.get((k, j), 0) * (q_sym[k] if Qload[k] != 0 else 0) for k in range(n))
    for b_, (m, I, Jv, Jw, bv, bw, om, oa) in enumerate(body_terms):
        vt, wt = [], []
        for j in range(4):
            vt.append(sp.Matrix(3, 1, lambda i, _: sum(Jv[i, k] * B.get((k, j), 0)
                                                      for k in range(n))))
            wt.append(sp.Matrix(3, 1, lambda i, _: sum(Jw[i, k] * B.get((k, j), 0)
                                                      for k in range(n))))
        a0 = sp.Matrix(3, 1, lambda i, _: bv[i] + sum(Jv[i, k] * ca.get(k, 0)
                                                      for k in range(n)))
        al0 = sp.Matrix(3, 1, lambda i, _: bw[i] + sum(Jw[i, k] * ca.get(k, 0)
                                                       for k in range(n)))
        # name the projected partial velocities: each is used many times
        for j in range(4):
            for i in range(3):
                if vt[j][i] != 0:
                    sym = S(f"vt_{b_}_{j}_{i}")
                    stage5.append((sym, vt[j][i]))
                    vt[j][i] = sym
                if wt[j][i] != 0:
                    sym = S(f"wt_{b_}_{j}_{i}")
                    stage5.append((sym, wt[j][i]))
                    wt[j][i] = sym
        Iw = [I * wt[j] for j in range(4)]
        for j in range(4):
            for l in range(j, 4):
                M4[j][l] += m * vt[j].dot(vt[l]) + wt[j].dot(Iw[l])
        # the bias terms, named: the rolling terms use them too
        fa, ha = a0 - vec(0, 0, g), I * al0 + oa.cross(I * om)
        for vname, v_ in (("fa", fa), ("ha", ha)):
            for i in range(3):
                if v_[i] != 0:
                    sym = S(f"{vname}_{b_}_{i}")
                    stage_bias.append((sym, v_[i]))
                    v_[i] = sym
        for j in range(4):
            F4[j] -= m * vt[j].dot(fa) + wt[j].dot(ha)
        rolling_bodies.append((m, I, Jv, Jw, vt, wt, fa, ha))
    # The upper lean is always imposed: its own row (M4[3, 3], F4[3]: the
    # hip torque) matters only to the outputs, which take the full path
    outputs = ([(f"out[{k}]", M4[j][l]) for k, (j, l) in enumerate(
        (j, l) for j in range(4) for l in range(j, 4)) if (j, l) != (3, 3)]
        + [(f"out[{10 + j}]", F4[j]) for j in range(3)]
        + [(f"out[{14 + k}]", d.w[k]) for k in range(n)])

    def cse(pairs, prefix):
        """A stage as straight-line code: CSE'd temporaries, then the
        stage's named values."""
        names = [s_ for s_, _ in pairs]
        temps, red = sp.cse([e for _, e in pairs], symbols=sp.numbered_symbols(prefix),
                            order="canonical")
        return temps + list(zip(names, red))
    # the small stages whose values build on each other go in order as they
    # are; the large ones of independent values get a CSE each
    assigns = (cse(stage1, "p") + stage2 + stage3 + cse(stage_resist, "r")
               + cse(stage4, "k") + stage_ca
               + cse(stage5, "c") + cse(stage_bias, "h"))
    temps, red = sp.cse([e for _, e in outputs], symbols=sp.numbered_symbols("o"),
                        order="canonical")
    wi_unpack = [f"{name} = wi[{k}]" for k, name in enumerate(INDEPENDENT_NAMES)]
    # the rolling terms (derive_rolling.py): a second function, the same
    # equations and then the terms (a branch inside one function would keep
    # the terms' inputs alive through it and slow the resistance-free path)
    lift, b3 = derive_rolling.lift_response(dsym, inv1, inv2, rR,
                                            (ith, ixi, iu1, ipsi, ifw, n))
    q_terms = [(k, q_sym[k]) for k in range(n) if Qload[k] != 0]
    spins = derive_rolling.spin_coefficients(
        dict(chain_q), (iphi, ith, irw, idel, ifw), [[trig(e) for e in row] for row in Qc[:n]],
        d.q, TRIG_NAMES, d.P)
    extra, rolling_outputs = derive_rolling.rolling_terms(B, b3, rolling_bodies, q_terms, spins)
    rolling_lines = derive_rolling.block(
        [(None, lift), ("ra", extra), ("rb", rolling_outputs)], _tree_code)
    doc = (
        "The equations in the independent speeds wi = (lean', steer', rear "
        "wheel', upper lean'): out[0:10] the reduced mass matrix M4 (upper "
        "triangle, row by row), out[10:14] the forces F4 (M4 wi' = F4 + the "
        "torques of imposed speeds), out[14:24] all 10 speeds; the upper "
        "lean's own row (out[9], out[13]) is left out: it is always imposed, "
        "and only the outputs need its torque. loads[5] is "
        "the front brake's magnitude (its torque follows the front wheel's "
        "rate, computed here); the resistances' forces (RESISTANCE_NAMES) "
        "are computed here from the speeds but the rolling couples, which "
        "follow the normal forces (reduced_rolling). A singular configuration "
        "(det_contact or det_front zero) gives infinities, which the caller checks.")
    body = (["trig", "wi", "loads", "par", "out"], unpack + wi_unpack,
            assigns + temps, list(zip([t for t, _ in outputs], red)))
    scalar = [_emit("reduced", doc, *body, code=_tree_code),
              _emit("reduced_rolling",
                    "reduced(), then in out[24:46] the rolling couples' terms "
                    "(derive_rolling.py; physics/rolling.py): G (4x2, row by row), "
                    "Nrow (2x4), N0 (2), Ng (2x2), the normal forces N = Nrow wi' + N0 "
                    "+ Ng C (rear, front; N). Products and sums contract to fused "
                    "multiply-adds (a quarter faster; round-off only).", *body,
                    code=_tree_code, options=", fastmath={\"contract\"}") + rolling_lines]
    sizes = block_sizes(scalar)
    blocks = [derive_lanes.lanes(
        lines, f"{name}_block",
        f"{name}() on BLOCK_LANES bicycles at once (derive_lanes.py): lane l's row r "
        "in S[r * BLOCK_LANES + l], the rows BLOCK_TRIG..., each lane's result "
        f"{name}()'s bit for bit.", sizes)
        for lines, name in zip(scalar, ("reduced", "reduced_rolling"))]
    return scalar + blocks


def block_sizes(funcs):
    """The rows of the block functions' arrays (derive_lanes.layout)."""
    return {"trig": len(TRIG_NAMES), "wi": len(INDEPENDENT_NAMES), "loads": len(LOAD_NAMES),
            "par": len(PARAMETER_NAMES), "out": derive_lanes.out_rows(funcs)}


def render(funcs, fingerprint: str) -> str:
    head = [
        '"""Generated by bikesim/physics/derive.py: do not edit; run '
        '`python -m bikesim.physics.derive`.',
        "",
        "Conventions are documented in bikesim/physics/derive.py.",
        '"""',
        "# flake8: noqa",
        "from math import sin, cos, sqrt",
        "",
        "from bikesim.physics.direct_jit import njit",
        "",
        f'FINGERPRINT = "{fingerprint}"',
        f"SYMPY_VERSION = \"{sp.__version__}\"",
        f"PARAMETER_NAMES = {PARAMETER_NAMES!r}",
        f"LOAD_NAMES = {LOAD_NAMES!r}",
        f"SPEED_NAMES = {SPEED_NAMES!r}",
        f"CONFIG_NAMES = {CONFIG_NAMES!r}",
        f"TRIG_NAMES = {TRIG_NAMES!r}",
        f"INDEPENDENT_NAMES = {INDEPENDENT_NAMES!r}",
        f"BRAKE_SLIP_RATE = {BRAKE_SLIP_RATE!r}",
        f"ROLLING_SLIP_RATE = {ROLLING_SLIP_RATE!r}",
        f"RESISTANCE_NAMES = {RESISTANCE_NAMES!r}",
    ]
    reduced_funcs = [f for f in funcs if any(line.startswith("def reduced") for line in f)]
    if reduced_funcs:           # (derive_tilted takes the head alone)
        head += derive_lanes.constants(block_sizes(reduced_funcs))
    body = []
    for f in funcs:
        body += f
    return "\n".join(head + body) + "\n"


def source_fingerprint(*sources) -> str:
    """Hash of a derivation's inputs: its source files and the sympy
    version (the generated modules' FINGERPRINT)."""
    h = hashlib.sha256()
    for path in sources:
        h.update(pathlib.Path(path).read_bytes())
    h.update(sp.__version__.encode())
    return h.hexdigest()[:16]


def write_generated(output, text: str, fp: str, numeric=None) -> None:
    """Write a generated module's text and, numba's cache of a numeric
    module keying on that module's own source only, stamp the fingerprint
    into numeric (its GENERATED_FINGERPRINT) so that regenerating
    invalidates that cache."""
    output = pathlib.Path(output)
    output.write_text(text)
    if numeric is not None and pathlib.Path(numeric).exists():
        src = pathlib.Path(numeric).read_text()
        new = re.sub(r'GENERATED_FINGERPRINT = "[0-9a-f]*"',
                     f'GENERATED_FINGERPRINT = "{fp}"', src)
        if new != src:
            pathlib.Path(numeric).write_text(new)
    print(f"wrote {output} ({len(text.splitlines())} lines, fingerprint {fp})")


def fingerprint() -> str:
    """Hash of the derivation inputs: this script, derive_rolling.py,
    derive_lanes.py and the sympy version."""
    return source_fingerprint(__file__, derive_rolling.__file__, derive_lanes.__file__)


def main(argv=None):
    fp = fingerprint()
    write_generated(OUTPUT, render(generate(Derivation()), fp), fp, numeric=CORE)
    return 0


if __name__ == "__main__":
    sys.exit(main())
