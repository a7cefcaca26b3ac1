"""The rolling couples' terms of the flat reduced equations (development
tool, part of ``derive.py``'s ``reduced``; needs sympy).

Rolling resistance acts in proportion to each wheel's instantaneous normal
force (``physics/rolling.py``), which depends on the accelerations. So
``reduced`` gives, beside ``M4 a = F4`` (the couples not in F4), what the
kernel needs to couple them exactly:

* ``G`` (4x2): the generalised forces of a unit couple on each wheel on the
  four independent speeds, ``B^T dspin/dw`` (the couple's virtual power is
  the couple times the wheel's spin, ``Derivation._resistance_power``);
* ``N = Nrow a + N0 + Ng C``: the normal forces (rear, front; N, positive
  pressing) as affine functions of the independent accelerations a and the
  couples C.

Two virtual motions give them without the multipliers:

* the rigid vertical lift u3 (every point moves with (u1, u2, u3)): its
  conjugate is the total vertical contact force, ``N_rear + N_front = sum
  m_b (g - a_bz)``, from the z components of the projected partial
  velocities already in the reduced equations; no load and no couple does
  work in it;
* u3 with the front contact kept on the ground and every rolling
  constraint kept (the lift's response b3 of the dependent speeds, from the
  same two 2x2 solves as B's columns, the independent speeds at rest):
  only the rear wheel's normal force works in it, so ``N_rear = b3^T (F + Q
  - M w')``, a fifth row of Kane's projection.

The terms are computed in a function of their own (``reduced_rolling``:
``reduced`` and then the terms), so the resistance-free equations cost what
they did.
"""

from __future__ import annotations

import sympy as sp

# where the terms go in reduced's out (after M4, F4 and the speeds)
G_AT, NROW_AT, N0_AT, NG_AT, ROLLING_END = 24, 32, 40, 42, 46


def lift_response(dsym, inv_contact, inv_front, rR, idx):
    """b3: the dependent speeds of a unit lift u3 of the rear contact with
    the independent speeds at rest, the front contact held (D b3 = 0 with
    u3's coefficient 1 in the height row 4). Returns (assignments,
    {speed index: value}); idx: the indices of pitch', xi', u1, yaw',
    front wheel' and u3 in the speeds."""
    ith, ixi, iu1, ipsi, ifw, iu3 = idx
    S = lambda n: sp.Symbol(n, real=True)          # noqa: E731
    th, xi_, u1, ps, fw = (S(f"b3_{n}") for n in ("pitch", "xi", "u1", "yaw", "fw"))
    # rows 4, 5 in (pitch', xi'), right side (-1, 0), by Cramer
    assigns = [(th, -dsym(5, ixi) * inv_contact), (xi_, dsym(5, ith) * inv_contact),
               (u1, -rR * th)]
    r2 = -(dsym(2, iu1) * u1 + dsym(2, ith) * th)
    r3 = -(dsym(3, iu1) * u1 + dsym(3, ith) * th)
    assigns += [(ps, (r2 * dsym(3, ifw) - dsym(2, ifw) * r3) * inv_front),
                (fw, (dsym(2, ipsi) * r3 - dsym(3, ipsi) * r2) * inv_front)]
    return assigns, {ith: th, ixi: xi_, iu1: u1, ipsi: ps, ifw: fw, iu3: sp.Integer(1)}


def spin_coefficients(named, idx, Qc, q, trig_names, P, seed=22):
    """The wheels' spins (Derivation._resistance_power: the couples'
    virtual power per unit couple) as linear forms in the speeds, in the
    axes the reduced equations name (named: {symbol: expression}; ax_b2
    the rear axle, ax_steer the steer axis, ax_e2 the front axle, heading
    frame comps): rear (pitch' - rear_wheel') b2_y; front h . (lean' a1 +
    pitch' b2 + steer' s) - |e2_h| front_wheel' with h the front axle's
    horizontal direction (the yaw rate's a3 is normal to h). Returns Qc's
    columns {speed index: coefficient}, checked against Qc (the
    differentiated virtual power) at random configurations."""
    S = lambda n: sp.Symbol(n, real=True)          # noqa: E731
    iphi, ith, irw, idel, ifw = idx

    def axis(label):
        return [S(f"{label}_{i}") if S(f"{label}_{i}") in named else sp.Integer(0)
                for i in range(3)]
    b2, s_, e2 = axis("ax_b2"), axis("ax_steer"), axis("ax_e2")
    norm = S("spin_front_norm")
    inv = S("spin_front_inv")
    h = [e2[0] * inv, e2[1] * inv, 0]
    rear = {ith: b2[1], irw: -b2[1]}
    front = {iphi: h[0], ith: sum(h[i] * b2[i] for i in range(2)),
             idel: sum(h[i] * s_[i] for i in range(2)), ifw: -norm}
    setup = [(norm, sp.sqrt(e2[0] ** 2 + e2[1] ** 2)), (inv, 1 / norm)]
    # the check: both forms at random angles and parameters
    import random
    rnd = random.Random(seed)
    for _ in range(3):
        angles = [rnd.uniform(-0.6, 0.6) for _ in q]
        values = {S(n): v for n, v in zip(trig_names, [sp.sin(a) for a in angles]
                                          + [sp.cos(a) for a in angles])}
        tilt = rnd.uniform(0.1, 0.4)
        values[S("sin_tilt")], values[S("cos_tilt")] = sp.sin(tilt), sp.cos(tilt)
        values.update({v: rnd.uniform(0.2, 1.5) for v in P.values() if v not in values})
        at = {sym: sp.sympify(e).xreplace(values) for sym, e in named.items()}
        at[norm] = setup[0][1].xreplace(at)
        at[inv] = 1 / at[norm]
        for c, form in enumerate((rear, front)):
            for k in range(len(Qc)):
                ours = sp.sympify(form.get(k, 0)).xreplace(at)
                theirs = Qc[k][c].xreplace(values)
                assert abs(sp.N(ours - theirs)) < 1e-12, (c, k, ours, theirs)
    return setup, (rear, front)


def rolling_terms(B, b3, bodies, q_terms, spins):
    """The named values and the outputs of the rolling block.

    B: {(speed, column): value} (the independent speeds' columns); b3:
    {speed: value} (lift_response); bodies: per body (m, I, Jv, Jw, vt, wt,
    fa, ha) with vt, wt the projected partial velocities (4 lists of 3),
    fa = a0 - g e3 and ha = I al0 + w_axes x I w (3 each: the bias terms of
    F4 = ... - m vt . fa - wt . ha); q_terms: [(speed, generalised force of
    the loads)], the couples left out; spins (spin_coefficients): the
    generalised forces of a unit couple on each wheel, {speed: value}.
    Returns (assignments, [(target, expression)])."""
    S = lambda n: sp.Symbol(n, real=True)          # noqa: E731
    n_all = max(max(k for k, _ in B) + 1, max(b3) + 1)
    setup, (rear, front) = spins
    assigns = list(setup)
    nrow_r = [sp.Integer(0)] * 4
    nrow_sum = [sp.Integer(0)] * 4
    n0_r = sum(b3.get(k, 0) * q for k, q in q_terms)
    n0_sum = sp.Integer(0)
    for b_, (m, I, Jv, Jw, vt, wt, fa, ha) in enumerate(bodies):
        # the lift's partial velocities of the body, named (used 5 times)
        vt3, wt3 = [], []
        for J, out, label in ((Jv, vt3, "vt3"), (Jw, wt3, "wt3")):
            for i in range(3):
                e = sum(J[i, k] * b3.get(k, 0) for k in range(min(J.shape[1], n_all)))
                if e != 0:
                    sym = S(f"{label}_{b_}_{i}")
                    assigns.append((sym, e))
                    e = sym
                out.append(e)
        vt3, wt3 = sp.Matrix(vt3), sp.Matrix(wt3)
        Iw3 = I * wt3
        for j in range(4):
            nrow_r[j] -= m * vt3.dot(sp.Matrix(vt[j])) + Iw3.dot(sp.Matrix(wt[j]))
            nrow_sum[j] -= m * vt[j][2]
        n0_r -= m * vt3.dot(sp.Matrix(fa)) + wt3.dot(sp.Matrix(ha))
        n0_sum -= m * fa[2]
    ng_r = [sum(b3.get(k, 0) * v for k, v in form.items()) for form in (rear, front)]
    G = [[sum(B.get((k, j), 0) * v for k, v in form.items()) for form in (rear, front)]
         for j in range(4)]
    outputs = [(f"out[{G_AT + 2 * j + c}]", G[j][c]) for j in range(4) for c in range(2)]
    outputs += [(f"out[{NROW_AT + j}]", nrow_r[j]) for j in range(4)]
    outputs += [(f"out[{NROW_AT + 4 + j}]", nrow_sum[j] - nrow_r[j]) for j in range(4)]
    outputs += [(f"out[{N0_AT}]", n0_r), (f"out[{N0_AT + 1}]", n0_sum - n0_r)]
    outputs += [(f"out[{NG_AT + c}]", ng_r[c]) for c in range(2)]
    outputs += [(f"out[{NG_AT + 2 + c}]", -ng_r[c]) for c in range(2)]
    return assigns, outputs


def block(stages, code, indent="    "):
    """Straight-line code of the terms: each stage (prefix, [(target,
    expression)]) CSE'd on its own, in order (a later stage uses the
    earlier ones' named values; prefix None: as it is)."""
    lines = []
    for prefix, pairs in stages:
        if prefix is None:
            lines += [f"{indent}{s} = {code(e)}" for s, e in pairs]
            continue
        temps, red = sp.cse([e for _, e in pairs], symbols=sp.numbered_symbols(prefix),
                            order="canonical")
        lines += [f"{indent}{s} = {code(e)}" for s, e in temps]
        lines += [f"{indent}{s} = {code(e)}" for (s, _), e in zip(pairs, red)]
    return lines
