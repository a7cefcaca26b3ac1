"""The terrain equations reduced to the independent speeds as ONE
straight-line function (``reduced``), for the hot path: the partitioning
follows D's sparsity explicitly, so no 7x7 factorisation, no 11x11 M and
no array of partial velocities is formed.

The partitioning (D w + gamma = 0; the speeds' order SPEED_NAMES):

* rows rear_x, rear_y have u1, u2 with unit coefficients (simplified
  symbolically: their yaw' and lean' entries cancel), so u1 and u2 are
  eliminated from the other rows;
* front_wheel' appears only in front_x and front_y, xi' only in
  front_height and front_tangent: each pair gives one combination free of
  it (c_b row_a - c_a row_b: a rotation of the pair, well conditioned) and
  that speed back from the pair's least-squares form (exact: consistent);
* rear_tangent and the two combinations are a 3x3 system in (yaw',
  pitch', xi_rear'), solved by its adjugate; then u1, u2, front_wheel' and
  xi' by back-substitution.

The same elimination on gamma gives ca (w' = B w_i' + ca). Then Kane's
projection per body, as ``derive._reduced``: vt = Jv B, wt = Jw B, M4 =
sum m vt' vt + wt' I wt and F4 = B' Q - sum m vt' (Jv ca + a_bias - g) +
wt' (I (Jw ca + alpha_bias) + w_axes x I w). Called by
``derive_terrain.generate``; the full ``eom`` and ``constraint_jacobian``
stay (outputs, and the tests' reference path).
"""

from __future__ import annotations

import sympy as sp

from bikesim.physics.derive import _tree_code
from bikesim.physics.derive_terrain_chain import terrain_chain_biases

IU1, IU2, IYAW, ILEAN, IPITCH, IRW, ISTEER, IFW, IXI, IXR, IUL = range(11)
INDEPENDENT = (ILEAN, ISTEER, IRW, IUL)
DEPENDENT = (IU1, IU2, IYAW, IPITCH, IFW, IXI, IXR)
CONST = "g"                       # the key of a row's bias term (gamma)
# rows whose multipliers the outputs give (all seven: the tangency rows'
# vanish, which the tests check): key v<i> is -1 in row i, so its solution
# is D_d^-1 e_i
VIRTUAL_ROWS = (0, 1, 2, 3, 4, 5, 6)
IU3 = 11                          # the virtual vertical speed of C
# lam's rows: the virtual columns (_virtual_columns' order: the seven
# constraint rows, then the rear vertical) in the order reduced() writes
# them: the contact forces' six first (rear_x, rear_y, front_x, front_y,
# front_height, the rear vertical), then the tangency rows' two, which
# vanish (they move no mass) and are written only where lam has 8 rows
LAM_ROWS = (0, 1, 2, 3, 5, 7, 4, 6)
# the rolling couples' normal columns as keys of their own (the
# elimination is linear in its right-hand sides): n_R = (h_x b_0 + h_y b_1
# + |n|^2 b_u3) / |n| at C, n_F = (h_x b_2 + h_y b_3 + |n|^2 b_5) / |n| at
# P, so two keys are eliminated for the rolling rows instead of six
NORMAL_KEYS = ("nR", "nF")


def S(name):
    return sp.Symbol(name, real=True)


class _Namer:
    """Names the elimination's intermediate values: the configuration's
    (B's) in one list, those that carry gamma (ca's) in another, the
    virtual columns' (the outputs' multipliers only) in a third."""

    def __init__(self):
        self.config, self.bias, self.virtual = [], [], []

    def __call__(self, label, expr, key):
        expr = sp.sympify(expr)
        if expr == 0 or expr.is_Symbol or expr.is_Number:
            return expr
        sym = S(label)
        if key == CONST:
            self.bias.append((sym, expr))
        elif isinstance(key, str):          # the virtual columns: outputs only
            self.virtual.append((sym, expr))
        else:
            self.config.append((sym, expr))
        return sym


def _eliminate(rows, name):
    """rows: 7 dicts (speed index or CONST -> coefficient) of D w + gamma.
    Returns {dependent speed: {independent index or CONST: coefficient}}
    (dependent = sum coef * w_ind + coef_CONST)."""
    R0, R1 = rows[0], rows[1]
    assert R0[IU1] == 1 and R1[IU2] == 1 and IU2 not in R0 and IU1 not in R1
    red = {}
    for i in range(2, 7):
        Ri = rows[i]
        keys = (set(Ri) | set(R0) | set(R1)) - {IU1, IU2}
        red[i] = {k: name(f"e_{i}_{k}", Ri.get(k, 0) - Ri.get(IU1, 0) * R0.get(k, 0)
                          - Ri.get(IU2, 0) * R1.get(k, 0), k) for k in sorted(keys, key=str)}

    def pair(a, b, speed, label):
        ca_, cb = red[a][speed], red[b][speed]
        keys = (set(red[a]) | set(red[b])) - {speed}
        comb = {k: name(f"{label}_{k}", cb * red[a].get(k, 0) - ca_ * red[b].get(k, 0), k)
                for k in sorted(keys, key=str)}
        inv = name(f"inv_{label}", 1 / (ca_ * ca_ + cb * cb), None)
        return comb, (ca_, cb, inv)
    E23, fw_pair = pair(2, 3, IFW, "front_roll")
    E56, xi_pair = pair(5, 6, IXI, "front_touch")
    sysrows = [red[4], E23, E56]
    unknown = (IYAW, IPITCH, IXR)
    A = sp.Matrix(3, 3, lambda r, c: sysrows[r].get(unknown[c], 0))
    det = name("det_rear3", A.det(method="berkowitz"), None)
    inv_det = name("inv_det_rear3", 1 / det, None)
    adj = A.adjugate()
    inv = sp.Matrix(3, 3, lambda r, c: name(f"ainv_{r}_{c}", adj[r, c] * inv_det, None))
    rhs_keys = ([ILEAN, ISTEER, IRW, CONST, "u3"] + [f"v{i}" for i in VIRTUAL_ROWS]
                + list(NORMAL_KEYS))
    sol = {}
    for j, u in enumerate(unknown):
        sol[u] = {k: name(f"x_{u}_{k}", -sum(inv[j, r] * sysrows[r].get(k, 0) for r in range(3)),
                          k) for k in rhs_keys}

    def back(row, label):
        return {k: name(f"{label}_{k}", -(row.get(k, 0) + sum(row.get(u, 0) * sol[u][k]
                                                           for u in unknown)), k)
                for k in rhs_keys}
    sol[IU1] = back(R0, "x_u1")
    sol[IU2] = back(R1, "x_u2")
    for speed, (a, b), (ca_, cb, inv_n), label in ((IFW, (2, 3), fw_pair, "x_fw"),
                                                  (IXI, (5, 6), xi_pair, "x_xi")):
        rest = []
        for i in (a, b):
            rest.append({k: red[i].get(k, 0) + sum(red[i].get(u, 0) * sol[u][k]
                                                   for u in unknown) for k in rhs_keys})
        sol[speed] = {k: name(f"{label}_{k}", -(ca_ * rest[0][k] + cb * rest[1][k]) * inv_n, k)
                      for k in rhs_keys}
    return sol


def _normal_weights(d):
    """The normal columns' right-hand sides (NORMAL_KEYS) as named values:
    ([(symbol, value)], {(row, key): symbol}). Row i's entry is the
    column's weight of virtual column b_i (key v<i>: -1 in row i) or of u3
    (+1 in row 5)."""
    defs, entries = [], {}
    for key, jet, (rx, ry, rz), zsign in (("nR", d.jc, (0, 1, 5), 1),
                                          ("nF", d.jp, (2, 3, 5), -1)):
        hx, hy = jet[(1, 0)], jet[(0, 1)]
        inv = S(f"inv_{key}")
        defs.append((inv, 1 / sp.sqrt(1 + hx * hx + hy * hy)))
        for row, value, label in ((rx, -hx * inv, "x"), (ry, -hy * inv, "y"),
                                  (rz, zsign * (1 + hx * hx + hy * hy) * inv, "z")):
            sym = S(f"{key}_{label}")
            defs.append((sym, value))
            entries[(row, key)] = sym
    return defs, entries


def _constraint_rows(d, trig, kin_of, D, gamma, n, normal_entries):
    """D's rows as dicts (speed index, CONST, virtual keys -> coefficient
    symbol) and the configuration-only values of their entries."""
    # the rear rows are small: simplified, their cancelling entries vanish
    rows_exact = [r.xreplace({d.u3: 0}) for r in d.rows]
    stage1_d = []
    rows = []
    for i in range(7):
        row = {}
        for k in range(n):
            if D[i, k] == 0:
                continue
            if i in (0, 1, 4):
                e = trig(sp.simplify(sp.diff(rows_exact[i], d.w[k])))
                if e == 0:
                    continue
                if e.is_Number:
                    row[k] = e
                    continue
                stage1_d.append((D[i, k], e))
                row[k] = D[i, k]
            else:
                stage1_d.append((D[i, k], kin_of[D[i, k]]))
                row[k] = D[i, k]
        row[CONST] = gamma[i]
        if i in VIRTUAL_ROWS:
            row[f"v{i}"] = sp.Integer(-1)
        if i == 5:
            row["u3"] = sp.Integer(1)       # lifting C lifts P (D's u3 column)
        for key in NORMAL_KEYS:
            if (i, key) in normal_entries:
                row[key] = normal_entries[(i, key)]
        rows.append(row)
    return stage1_d, rows


def _projection(d, body_terms, B, ca, Q, q_sym, n):
    """Kane's projection: M4 (upper triangle), F4, the named partial
    velocities (stage5) and each body's data for the branches."""
    g = d.P["g"]
    M4 = [[sp.Integer(0)] * 4 for _ in range(4)]
    F4 = [sum(B.get((k, j), 0) * (q_sym[k] if Q[k] != 0 else 0) for k in range(n))
          for j in range(4)]
    stage5 = []
    body_data = []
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
        # named once: the branches' rows use them too (sympy's CSE runs
        # on each block alone, so unnamed they would be computed again)
        Iw = [_named(stage5, f"iw_{b_}_{j}", I * wt[j]) for j in range(4)]
        gvec = sp.Matrix([0, 0, g])
        force = _named(stage5, f"fa_{b_}", m * (a0 - gvec))
        torque = _named(stage5, f"ta_{b_}", I * al0 + oa.cross(I * om))
        body_data.append((m, Jv, Jw, vt, Iw, force, torque))
        for j in range(4):
            for l in range(j, 4):
                M4[j][l] += m * vt[j].dot(vt[l]) + wt[j].dot(Iw[l])
        for j in range(4):
            F4[j] -= vt[j].dot(force) + wt[j].dot(torque)
    return M4, F4, stage5, body_data


def _named(pairs, label, vector):
    """vector (3x1) with each nonzero component a symbol label_i whose
    value is appended to pairs."""
    out = sp.zeros(3, 1)
    for i in range(3):
        if vector[i] != 0:
            out[i] = S(f"{label}_{i}")
            pairs.append((out[i], vector[i]))
    return out


def _speed_stages(d, trig, B, body_terms, gamma, Q, kin_of, names, chain_w):
    """The dependent speeds (and the front brake's torque, which follows
    the front wheel's), the resistances' forces, and the values of the
    speeds: the loads' generalised forces (q_k), the biases, gamma."""
    speed_names, load_names, brake_slip = names
    W = dict(zip(speed_names, d.w))
    n = len(d.w)
    # stage 3: the dependent speeds
    wi = [W[speed_names[k]] for k in INDEPENDENT]
    stage3 = [(W[speed_names[dep]], sum(B[(dep, j)] * wi[j] for j in range(3)))
              for dep in DEPENDENT]
    T_fw = d.loads[load_names.index("front_wheel_torque")]
    one = sp.Float(1.0)
    stage3.append((T_fw, -S("front_brake") * sp.Min(one, sp.Max(
        -one, W["front_wheel_rate"] / sp.Float(brake_slip)))))
    stage_resist = [(sym, trig(expr.xreplace({d.u3: 0}))) for sym, expr in d.resistance_values]
    # stage 4 (speeds): the loads' generalised forces, the biases, gamma
    q_sym = [S(f"q_{k}") for k in range(n + 1)]          # u3's last
    stage4 = [(q_sym[k], Q[k]) for k in range(n + 1) if Q[k] != 0]
    bias_syms = list(dict.fromkeys(
        x for m, I, Jv, Jw, bv, bw, om, oa in body_terms
        for x in list(bv) + list(bw) + list(om) + list(oa) if x != 0))
    bias_syms += [g for g in gamma if g != 0]
    # the translational and constraint biases by recursion, the angular
    # ones (small) as differentiated
    chain = dict(chain_w)
    stage4 += [(s_, chain.get(s_, kin_of[s_])) for s_ in bias_syms]

    return stage3, stage_resist, stage4, q_sym


def reduced_function(d, trig, kin, body_terms, D, gamma, Q, loads_unpack, unpack, emit,
                     names):
    """The emitted lines of ``reduced``. d: the TerrainDerivation; trig:
    its substitution; kin, body_terms, D, gamma: derive_terrain's
    kinematics (named temporaries); Q: the loads' generalised forces
    (trig'd); loads_unpack: the loads with the front brake's magnitude;
    unpack: the other unpack lines; emit: derive's _emit; names:
    (SPEED_NAMES, LOAD_NAMES, BRAKE_SLIP_RATE)."""
    speed_names = names[0]
    kin_of = dict(kin)
    n = len(d.w)
    normal_defs, normal_entries = _normal_weights(d)
    stage1_d, rows = _constraint_rows(d, trig, kin_of, D, gamma, n, normal_entries)
    name = _Namer()
    sol = _eliminate(rows, name)
    ind3 = (ILEAN, ISTEER, IRW)
    B = {}
    for dep in DEPENDENT:
        for j, col in enumerate(ind3):
            B[(dep, j)] = sol[dep][col]
    for j, col in enumerate(INDEPENDENT):
        B[(col, j)] = sp.Integer(1)
    ca = {dep: sol[dep][CONST] for dep in DEPENDENT}

    # stage 1: configuration only (D entries, the bodies' Jacobians, Q's
    # configuration factors are in Q's expressions)
    def jac_syms(cols):
        return sorted({x for m, I, Jv, Jw, *_ in body_terms
                       for e in list(Jv[:, cols]) + list(Jw[:, cols])
                       for x in sp.sympify(e).free_symbols if x in kin_of}, key=str)
    main_jac = jac_syms(slice(0, n))
    chain_q, chain_w = terrain_chain_biases(d, trig)
    stage1 = stage1_d + [(s_, kin_of[s_]) for s_ in main_jac] + chain_q
    u3_jac = [(s_, kin_of[s_]) for s_ in jac_syms(slice(n, n + 1)) if s_ not in main_jac]
    stage3, stage_resist, stage4, q_sym = _speed_stages(d, trig, B, body_terms, gamma, Q,
                                                       kin_of, names, chain_w)
    M4, F4, stage5, body_data = _projection(d, body_terms, B, ca, Q, q_sym, n)
    outputs = [(f"M4[{j}, {l}]", M4[j][l]) for j in range(4) for l in range(j, 4)]
    outputs += [(f"F4[{j}]", F4[j]) for j in range(4)]
    outputs += [(f"w[{k}]", d.w[k]) for k in range(n)]
    outputs += [(f"ca[{k}]", ca.get(k, sp.Integer(0))) for k in range(n)]
    outputs += [(f"B[{k}, {j}]", B.get((k, j), sp.Integer(0))) for k in range(n)
                for j in range(4)]
    lower = [f"    M4[{l}, {j}] = M4[{j}, {l}]" for j in range(4) for l in range(j + 1, 4)]

    head = normal_defs + u3_jac + name.virtual
    branch = (_normal_rows(d, sol, body_data, Q, q_sym, n, head, B)
              + _multiplier_rows(d, sol, body_data, Q, q_sym, n, head))

    def cse(pairs, prefix):
        names_ = [s_ for s_, _ in pairs]
        temps, red = sp.cse([e for _, e in pairs], symbols=sp.numbered_symbols(prefix),
                            order="canonical")
        return temps + list(zip(names_, red))
    assigns = (cse(stage1, "p") + name.config + stage3 + cse(stage_resist, "r")
               + cse(stage4, "k") + name.bias + cse(stage5, "c"))
    temps, red = sp.cse([e for _, e in outputs], symbols=sp.numbered_symbols("o"),
                        order="canonical")
    wi_unpack = [f"{speed_names[k]} = wi[{j}]" for j, k in enumerate(INDEPENDENT)]
    return emit(
        "reduced",
        "The equations in the independent speeds wi (lean', steer', rear "
        "wheel', upper lean'): M4 (4x4) and F4 (4) of M4 wi' = F4 (+ the "
        "torques of imposed speeds), all 11 speeds w, ca (11, zero at the "
        "independent speeds: w' = B wi' + ca) and B (11x4: w = B wi), with D's "
        "sparsity followed explicitly (derive_terrain_reduced). loads[5] is "
        "the front brake's magnitude (its torque follows the front wheel's "
        "rate, computed here). With nrm (2x11) not empty: the normal forces' "
        "rows and G for the rolling couples (_normal_rows); with lam (6x7 or 8x7) "
        "not empty: the outputs' multipliers' rows (_multiplier_rows; rows "
        "LAM_ROWS: the tangency rows' last, only where lam has 8). A singular "
        "configuration gives infinities, which the caller checks.",
        ["trig", "jc", "jp", "wi", "loads", "par", "M4", "F4", "w", "ca", "B", "nrm", "lam"],
        unpack["trig"] + unpack["jets"] + loads_unpack + unpack["par"] + wi_unpack,
        assigns + temps, list(zip([t for t, _ in outputs], red)), code=_tree_code,
        options=", fastmath={\"contract\"}") + lower + branch


def _virtual_columns(sol, n):
    """The columns b (12 speeds, u3 last) whose generalised residuals
    b' (F - M w') are the outputs' multipliers: D b = e_i for the seven
    rows (CONSTRAINT_NAMES: lam's rows 0-6), and the rear vertical: u3 = 1
    with D b = 0 (row 7: its residual is -f_Rz)."""
    cols = []
    for i in VIRTUAL_ROWS:
        cols.append({dep: sol[dep][f"v{i}"] for dep in DEPENDENT})
    up = {dep: sol[dep]["u3"] for dep in DEPENDENT}
    up[IU3] = sp.Integer(1)
    cols.append(up)
    return cols


def _residual_rows(d, columns, body_data, Q, q_sym, Gq, n, label):
    """Each column b's generalised residual b' (F - M w') as an affine
    function of wi' and the rolling couples: (pre, rows), rows[c] = [4
    coefficients of wi', the constant, 2 of the couples (rear, front)]:
    b'Q - sum m vb . (a0 + vt wi' - g) + wb . (I (al0 + wt wi') + oa x I om)
    + b' Gq C."""
    pre, rows = [], []
    for c, col in enumerate(columns):
        row = [sp.Integer(0)] * 7
        row[4] = sum(col.get(k, 0) * q_sym[k] for k in range(n + 1) if Q[k] != 0)
        for r in range(2):
            row[5 + r] = sum(col.get(k, 0) * Gq[r][k] for k in range(n + 1))
        for b_, (m, Jv, Jw, vt, Iw, force, torque) in enumerate(body_data):
            vb = sp.Matrix(3, 1, lambda i, _: sum(Jv[i, k] * col.get(k, 0)
                                                  for k in range(Jv.shape[1])))
            wb = sp.Matrix(3, 1, lambda i, _: sum(Jw[i, k] * col.get(k, 0)
                                                  for k in range(Jw.shape[1])))
            for i in range(3):
                if vb[i] != 0:
                    sym = S(f"v{label}_{c}_{b_}_{i}")
                    pre.append((sym, vb[i]))
                    vb[i] = sym
                if wb[i] != 0:
                    sym = S(f"w{label}_{c}_{b_}_{i}")
                    pre.append((sym, wb[i]))
                    wb[i] = sym
            row[4] -= vb.dot(force) + wb.dot(torque)
            for j in range(4):
                row[j] -= m * vb.dot(vt[j]) + wb.dot(Iw[j])
        rows.append(row)
    return pre, rows


def _branch(condition, head, pairs_list, later=()):
    """An if-block of reduced: the values of head that pairs_list's (or
    later's: a branch taken only after this one) use, then each (pairs,
    prefix) CSE'd in turn."""
    lines = [f"    if {condition}:"]
    lines += [f"        {s_} = {_tree_code(e)}"
              for s_, e in needed(head, [e for pairs, _ in list(pairs_list) + list(later)
                                         for _, e in pairs])]
    for pairs, prefix in pairs_list:
        temps, red = sp.cse([e for _, e in pairs], symbols=sp.numbered_symbols(prefix),
                            order="canonical")
        lines += [f"        {s_} = {_tree_code(e)}" for s_, e in temps]
        lines += [f"        {nm} = {_tree_code(e)}" for (nm, _), e in zip(pairs, red)]
    return lines


def needed(head, exprs):
    """The (symbol, value) pairs of head that the expressions exprs use,
    directly or through others of head, in head's order."""
    want = set()
    for e in exprs:
        want |= sp.sympify(e).free_symbols
    keep = []
    for s_, e in reversed(head):
        if s_ in want:
            keep.append((s_, e))
            want |= sp.sympify(e).free_symbols
    return keep[::-1]


def _rolling_gains(d, Q, n):
    """Gq[c][k]: the generalised force on speed k (12, u3 last) of a unit
    rolling couple on wheel c (0 rear, 1 front), as derive's
    _resistance_power defines the couple (Q is linear in it)."""
    C_r, C_f = d.resistances[2], d.resistances[3]
    return [[sp.diff(Q[k], C) for k in range(n + 1)] for C in (C_r, C_f)]


def _multiplier_rows(d, sol, body_data, Q, q_sym, n, head):
    """The lines of reduced's branches for the outputs (lam not empty):
    the residual of virtual column LAM_ROWS[r] = lam[r, 0:4] . wi' +
    lam[r, 4] + lam[r, 5:7] . C (C the rolling couples; rows 6, 7, the
    tangency rows', only where lam has 8), from the columns' generalised residuals
    (_residual_rows). head: the values only the branches need (the u3
    column's Jacobians, the virtual keys' elimination), emitted first."""
    Gq = _rolling_gains(d, Q, n)
    cols = _virtual_columns(sol, n)
    branches = []
    for first, group, label in ((0, LAM_ROWS[:6], "b"), (6, LAM_ROWS[6:], "t")):
        pre, rows = _residual_rows(d, [cols[i] for i in group], body_data, Q, q_sym, Gq, n,
                                   label)
        outs = [(f"lam[{first + c}, {j}]", row[j]) for c, row in enumerate(rows)
                for j in range(7)]
        branches.append((pre, outs))
    (pre6, outs6), (pre_t, outs_t) = branches
    return (_branch("lam.shape[0] > 0", head, [(pre6, "m"), (outs6, "n")],
                    later=[(pre_t, "mt"), (outs_t, "nt")])
            + _branch("lam.shape[0] > 6", [], [(pre_t, "mt"), (outs_t, "nt")]))


def _normal_rows(d, sol, body_data, Q, q_sym, n, head, B):
    """The lines of reduced's branch for the rolling couples (nrm not
    empty): the normal forces along the surface normals (rear, front; N,
    pressing the wheel on the ground) N[c] = nrm[c, 0:4] . wi' + nrm[c, 4]
    + nrm[c, 5:7] . C, and G (nrm[c, 7:11] = G[0:4, c]: the generalised
    forces of a unit couple on wheel c on the independent speeds). N is
    -f . n_hat of the contact force f resolve_force resolves: b_N = (h_x b_x
    + h_y b_y + |n|^2 b_z) / |n| of the multipliers' columns."""
    columns = [{dep: sol[dep][key] for dep in DEPENDENT} for key in NORMAL_KEYS]
    columns[0][IU3] = S("nR_z")         # b_u3's own entry (u3 = 1), weighted
    Gq = _rolling_gains(d, Q, n)
    pre, rows = _residual_rows(d, columns, body_data, Q, q_sym, Gq, n, "n")
    outs = [(f"nrm[{c}, {j}]", row[j]) for c, row in enumerate(rows) for j in range(7)]
    outs += [(f"nrm[{c}, {7 + j}]", sum(B.get((k, j), 0) * Gq[c][k] for k in range(n)))
             for c in range(2) for j in range(4)]
    return _branch("nrm.shape[0] > 0", head, [(pre, "a"), (outs, "b")])
