"""Symbolic derivation of the flat model under tilted gravity (development tool).

Run ``python -m bikesim.physics.derive_tilted`` (needs the ``dev`` extra: sympy)
to rewrite ``generated_eom/tilted.py``: the bicycle on a constant incline,
written in the incline's own frame. It is the same derivation as
``bikesim/physics/derive.py`` (its ``Derivation``: the same coordinates,
speeds, bodies, loads and constraint rows; ``derive.py`` itself and its
output ``generated_eom/whipple.py`` are untouched), with gravity no longer
along the ground frame's z.

Conventions (beside derive.py's)
--------------------------------
The slope frame S plays the part of derive.py's ground frame N: the bicycle
rolls on S's plane z = 0; S's x axis points uphill along the slope, y to
its right (level, along the contour), z down into the slope (the slope's
normal). Its rise angle is ``slope`` (rad; negative: x points downhill).
Seen from a level world frame W (x, y horizontal, z down), S = Rz(b) Ry(slope)
for an uphill direction at bearing b: a point p_S of the slope is
p_W = Rz(b) Ry(slope) p_S (+ the origin), its height above the origin
-z_W = sin(slope) x_S - cos(slope) z_S. Gravity in S components is
(-g sin(slope), 0, g cos(slope)); the equations take it in the heading
frame A = S Rz(yaw) components,

    g_A = g (-sin(slope) cos(yaw), sin(slope) sin(yaw), cos(slope)),

through the sines and cosines ``slope = [sin_slope, cos_slope, sin_yaw,
cos_yaw]`` (SLOPE_NAMES). At slope = 0 every function equals its flat
counterpart in whipple.py.

Generated functions: ``eom_tilted`` (M, F, gamma as whipple's ``eom``: M and
gamma are gravity-free and the same; F has the tilted gravity),
``vertical_row_tilted`` (the virtual vertical speed's row, for the rear
normal force) and ``potential_energy_tilted`` (the potential of the heights
above the slope frame's origin, so it includes the position along the
slope: V = m_total g sin(slope) x_S - sum m g_A . r, r a mass centre
relative to the rear contact).
"""

from __future__ import annotations

import pathlib
import sys

import sympy as sp

from bikesim.physics import derive
from bikesim.physics.derive import (LOAD_NAMES, PARAMETER_NAMES, SPEED_NAMES,
                                    TRIG_NAMES, Derivation, _emit, _Trig, _unpack, vec)

ROOT = pathlib.Path(__file__).resolve().parents[2]
OUTPUT = ROOT / "generated_eom" / "tilted.py"
# The slope argument of the generated functions, in this order.
SLOPE_NAMES = ("sin_slope", "cos_slope", "sin_yaw", "cos_yaw")


def gravity_heading_frame(d: Derivation):
    """Gravity's acceleration in heading-frame components (m/s^2), a
    3-vector in the SLOPE_NAMES symbols and the parameter g."""
    s_a, c_a, s_y, c_y = (sp.Symbol(n, real=True) for n in SLOPE_NAMES)
    g = d.P["g"]
    # Rz(yaw)^T (-g sin a, 0, g cos a)
    return vec(-g * s_a * c_y, g * s_a * s_y, g * c_a)


def _kinematics(d: Derivation):
    """The bodies' Jacobians, bias accelerations and angular velocities as
    named temporaries (as derive.generate's eom builds them): returns
    (kin, body_terms), kin the (symbol, expression) pairs, body_terms per
    body (m, I, Jv, Jw, bias_v, bias_w, omega, omega_axes) of symbols."""
    kin = []

    def temp(label, expr):
        if expr == 0:
            return sp.Integer(0)
        s = sp.Symbol(label, real=True)
        kin.append((s, expr))
        return s

    speeds_all = d.speeds
    body_terms = []
    sub0 = {d.u3: 0}          # speeds enter linearly: u3 only in the Jacobians
    for name, m, r, I, omega, omega_axes in d.bodies:
        v = d.velocity(r)
        Jv = v.jacobian(speeds_all)
        bias_v = (sum((sp.diff(v, qk) * dqk for qk, dqk in zip(d.q, d.dq)),
                      sp.zeros(3, 1))
                  + vec(0, 0, d.w[2]).cross(v))
        Jw = omega.jacobian(speeds_all)
        bias_w = sum((sp.diff(omega, qk) * dqk for qk, dqk in zip(d.q, d.dq)),
                     sp.zeros(3, 1))
        Jv_s = sp.Matrix(3, len(speeds_all), lambda i, k:
                         temp(f"jv_{name}_{i}_{k}", Jv[i, k]))
        Jw_s = sp.Matrix(3, len(speeds_all), lambda i, k:
                         temp(f"jw_{name}_{i}_{k}", Jw[i, k]))
        bv_s = sp.Matrix(3, 1, lambda i, _: temp(f"bv_{name}_{i}", bias_v[i].subs(sub0)))
        bw_s = sp.Matrix(3, 1, lambda i, _: temp(f"bw_{name}_{i}", bias_w[i].subs(sub0)))
        om_s = sp.Matrix(3, 1, lambda i, _: temp(f"om_{name}_{i}", omega[i].subs(sub0)))
        if omega_axes is omega:
            oa_s = om_s
        else:
            oa_s = sp.Matrix(3, 1, lambda i, _:
                             temp(f"oa_{name}_{i}", omega_axes[i].subs(sub0)))
        body_terms.append((m, I, Jv_s, Jw_s, bv_s, bw_s, om_s, oa_s))
    return kin, body_terms


class _TwoStage:
    """Functions whose outputs are forms of the shared kinematic
    temporaries: the temporaries CSE'd once, each function keeping those
    its outputs need (as derive.generate's two_stage)."""

    def __init__(self, kin, trig):
        temps, reduced = sp.cse([trig(e) for _, e in kin],
                                symbols=sp.numbered_symbols("t"), order="canonical")
        self.assigns = temps + list(zip([s for s, _ in kin], reduced))
        self.trig = trig

    def __call__(self, name, doc, args, unpack, outputs, tail=()):
        outputs = [(t, self.trig(e)) for t, e in outputs]
        needed = set()
        for _, e in outputs:
            needed |= e.free_symbols
        keep = []
        for s, e in reversed(self.assigns):
            if s in needed:
                keep.append((s, e))
                needed |= e.free_symbols
        keep.reverse()
        t2, red2 = sp.cse([e for _, e in outputs], symbols=sp.numbered_symbols("s"),
                          order="canonical")
        return _emit(name, doc, args, unpack, keep + t2,
                     list(zip([t for t, _ in outputs], red2))) + list(tail)


def generate(d: Derivation) -> list:
    """The generated functions' source lines (eom_tilted,
    vertical_row_tilted, potential_energy_tilted)."""
    unpack = {"par": _unpack(PARAMETER_NAMES, "par"), "w": _unpack(SPEED_NAMES, "w"),
              "loads": _unpack(LOAD_NAMES, "loads"), "trig": _unpack(TRIG_NAMES, "trig"),
              "slope": _unpack(SLOPE_NAMES, "slope")}
    n = len(d.w)
    trig = _Trig(d)
    kin, body_terms = _kinematics(d)
    g_A = gravity_heading_frame(d)
    Qload = [sp.diff(d.load_power, s) for s in d.speeds]

    def mass(k, l):
        return sum(m * Jv[:, k].dot(Jv[:, l]) + Jw[:, k].dot(I * Jw[:, l])
                   for m, I, Jv, Jw, *_ in body_terms)

    def force(k):
        total = Qload[k]
        for m, I, Jv, Jw, bv, bw, om, oa in body_terms:
            total -= m * Jv[:, k].dot(bv - g_A)
            total -= Jw[:, k].dot(I * bw + oa.cross(I * om))
        return total

    # the constraint rows' bias, as temporaries of the shared kinematics
    # (as in eom: they share its subexpressions)
    rows = [r.subs(d.u3, 0) for r in d.rows]
    gamma = [sum(sp.diff(r, qk) * dqk for qk, dqk in zip(d.q, d.dq)) for r in rows]
    kin += [(sp.Symbol(f"gam_{i}", real=True), e) for i, e in enumerate(gamma) if e != 0]
    # the resistances' forces from the speeds (as derive.generate's eom)
    kin += [(sym, expr.subs(d.u3, 0)) for sym, expr in d.resistance_values]
    two_stage = _TwoStage(kin, trig)
    outputs = [(f"M[{k}, {l}]", mass(k, l)) for k in range(n) for l in range(k, n)]
    outputs += [(f"F[{k}]", force(k)) for k in range(n)]
    outputs += [(f"gamma[{i}]", sp.Symbol(f"gam_{i}", real=True) if gamma[i] != 0
                 else sp.Integer(0)) for i in range(6)]
    lower = [f"    M[{l}, {k}] = M[{k}, {l}]" for k in range(n) for l in range(k + 1, n)]
    head = unpack["trig"] + unpack["slope"] + unpack["w"] + unpack["loads"] + unpack["par"]
    funcs = [two_stage(
        "eom_tilted",
        "whipple.eom under tilted gravity (slope: SLOPE_NAMES): mass matrix M "
        "(10x10) and forces F (10) of M w' = F - D^T lambda, and the "
        "constraint bias gamma = (dD/dt) w (D w' + gamma = 0).",
        ["trig", "slope", "w", "loads", "par", "M", "F", "gamma"], head, outputs, lower)]
    u3i = len(d.speeds) - 1
    funcs.append(two_stage(
        "vertical_row_tilted",
        "Row of the virtual vertical speed u3 of C under tilted gravity: M row "
        "(10) and F.",
        ["trig", "slope", "w", "loads", "par", "row"], head,
        [(f"row[{k}]", mass(u3i, k)) for k in range(n)] + [(f"row[{n}]", force(u3i))]))
    funcs.append(_potential(d, trig, g_A, unpack))
    return funcs


def _potential(d, trig, g_A, unpack):
    """potential_energy_tilted: V = -sum m g_S . p_S over the mass centres,
    p_S = (x, y, 0) + Rz(yaw) r; g_S has no y component and
    g_S . Rz(yaw) r = g_A . r."""
    g, s_a = d.P["g"], sp.Symbol("sin_slope", real=True)
    x = sp.Symbol("x_slope", real=True)
    total_mass = sum(b[1] for b in d.bodies)
    V = total_mass * g * s_a * x - sum(b[1] * g_A.dot(b[2]) for b in d.bodies)
    temps, red = sp.cse([trig(V)], symbols=sp.numbered_symbols("t"), order="canonical")
    return _emit(
        "potential_energy_tilted",
        "Gravitational potential energy (J) under tilted gravity (slope: "
        "SLOPE_NAMES), zero with every mass centre at the height of the slope "
        "frame's origin; x_slope is the rear contact's coordinate along the "
        "slope frame's x (uphill, m).",
        ["trig", "slope", "x_slope", "par", "out"],
        unpack["trig"] + unpack["slope"] + unpack["par"], temps, [("out[0]", red[0])])


def render(funcs, fp: str) -> str:
    """The module's text: whipple.py's header (imports and names, by
    derive.render) with this script's fingerprint, then the functions."""
    head = derive.render([], fp).rstrip("\n").split("\n")
    head[0] = ('"""Generated by bikesim/physics/derive_tilted.py: do not edit; run '
               '`python -m bikesim.physics.derive_tilted`.')
    head[2] = ("The flat model under tilted gravity (a constant incline in its own "
               "frame); conventions in bikesim/physics/derive_tilted.py.")
    head.append(f"SLOPE_NAMES = {SLOPE_NAMES!r}")
    body = [line for f in funcs for line in f]
    return "\n".join(head + body) + "\n"


def fingerprint() -> str:
    """Hash of the derivation inputs: this script, derive.py (whose
    Derivation it builds on) and the sympy version."""
    return derive.source_fingerprint(__file__, derive.__file__)


def main(argv=None):
    fp = fingerprint()
    derive.write_generated(OUTPUT, render(generate(Derivation()), fp), fp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
