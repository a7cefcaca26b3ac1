"""The terrain equations reduced to the independent speeds, generated for
the hot path (``terrain.terrain_rhs``): Kane's form of B^T M B and
B^T (F - M ca) straight from the bodies' Jacobians, without the 11x11 M.

With w = B w_i and w' = B w_i' + ca (B's columns the velocity constraints'
null space, its rows of the independent speeds unit rows; ca the
particular acceleration), each body's partial velocities on the
independent speeds are vt = Jv B and wt = Jw B, and its acceleration's
part free of w_i' is bv + Jv ca (bw + Jw ca for the angular one), so

    M4[a, c] = sum_bodies m vt_a . vt_c + wt_a . I wt_c
    F4[a]    = (B^T Q)_a - sum_bodies m vt_a . (bv + Jv ca - g e_z)
                          + wt_a . (I (bw + Jw ca) + oa x I om)

which is B^T M B and B^T (F - M ca) of ``eom`` term by term. B's
dependent rows and ca arrive as arrays (``terrain._partition`` computes
them numerically); gamma has its own function, since ca needs it first.
Called by ``derive_terrain._dynamics``; the full ``eom`` stays for the
outputs (the independent check).
"""

from __future__ import annotations

import sympy as sp


def _cross(a, b):
    return sp.Matrix([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                      a[0] * b[1] - a[1] * b[0]])


def _symbols(speed_names, dependent_names):
    """B's dependent rows (b_k_a = B[k, a]) and ca's dependent slots."""
    dep = [speed_names.index(n) for n in dependent_names]
    b = {(k, a): sp.Symbol(f"b_{k}_{a}", real=True) for k in dep for a in range(4)}
    ca = {k: sp.Symbol(f"ca_{k}", real=True) for k in dep}
    unpack = [f"b_{k}_{a} = B[{k}, {a}]" for k in dep for a in range(4)]
    unpack += [f"ca_{k} = ca[{k}]" for k in dep]
    return dep, b, ca, unpack


def reduced_functions(two_stage, kin, body_terms, Q, gamma, g, unpack, names):
    """``constraint_bias`` (gamma from w) and ``reduced_eom`` (M4, F4) as
    emitted lines. two_stage: derive_terrain's emitter; kin, body_terms,
    Q, gamma: its kinematics; names: (SPEED_NAMES, DEPENDENT_NAMES,
    INDEPENDENT_NAMES)."""
    speed_names, dependent_names, independent_names = names
    dep, b, ca, b_unpack = _symbols(speed_names, dependent_names)
    ind = [speed_names.index(n) for n in independent_names]

    def project(J, a):
        return J[:, ind[a]] + sum((J[:, k] * b[(k, a)] for k in dep), sp.zeros(3, 1))

    def particular(J):
        return sum((J[:, k] * ca[k] for k in dep), sp.zeros(3, 1))
    ez = sp.Matrix([0, 0, g])
    m4 = [[0] * 4 for _ in range(4)]
    f4 = [Q[ind[a]] + sum(b[(k, a)] * Q[k] for k in dep) for a in range(4)]
    for m, I, Jv, Jw, bv, bw, om, oa in body_terms:
        vt = [project(Jv, a) for a in range(4)]
        wt = [project(Jw, a) for a in range(4)]
        av = bv + particular(Jv) - ez
        aw = I * (bw + particular(Jw)) + _cross(oa, I * om)
        for a in range(4):
            f4[a] -= m * vt[a].dot(av) + wt[a].dot(aw)
            for c in range(a, 4):
                m4[a][c] += m * vt[a].dot(vt[c]) + wt[a].dot(I * wt[c])
    outs = [(f"M4[{a}, {c}]", m4[a][c]) for a in range(4) for c in range(a, 4)]
    outs += [(f"F4[{a}]", f4[a]) for a in range(4)]
    lower = [f"    M4[{c}, {a}] = M4[{a}, {c}]" for a in range(4) for c in range(a + 1, 4)]
    full = unpack["trig"] + unpack["jets"] + unpack["w"] + unpack["loads"] + unpack["par"]
    bias = two_stage(
        "constraint_bias",
        "The constraint bias gamma (7) at the speeds w: D w' + gamma = 0.",
        ["trig", "jc", "jp", "w", "par", "gamma"],
        unpack["trig"] + unpack["jets"] + unpack["w"] + unpack["par"], kin,
        [(f"gamma[{i}]", gamma[i]) for i in range(len(gamma))])
    reduced = two_stage(
        "reduced_eom",
        "The equations on the independent speeds (INDEPENDENT_NAMES): M4 "
        "(4x4) = B^T M B and F4 (4) = B^T (F - M ca), from the partial "
        "velocities Jv B, Jw B (B: w = B w_i, 11x4; ca: w' = B w_i' + ca).",
        ["trig", "jc", "jp", "w", "B", "ca", "loads", "par", "M4", "F4"],
        full + b_unpack, kin, outs, lower)
    return [bias, reduced]
