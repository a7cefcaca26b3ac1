"""Teaching analysis on the command line: ``bikesim eig`` and
``bikesim linear`` (see README)."""

from __future__ import annotations

import json

import numpy as np

from bikesim.closed_form import canonical_matrices as closed_form
from bikesim.linear import LinearBicycle, canonical_matrices

NAMES = ("M", "C1", "K0", "K2")
CSV_HEADER = ("v,weave_re,weave_im,capsize,castor,weave_real_1,weave_real_2,"
              "capsize_castor_im")


def parse_speeds(text: str) -> np.ndarray:
    """START:STOP:STEP (STOP included) -> speeds."""
    try:
        start, stop, step = (float(x) for x in text.split(":"))
    except ValueError:
        raise ValueError(f"--speeds {text!r}: expected START:STOP:STEP in m/s, "
                         "e.g. 0:10:0.5") from None
    if step <= 0 or stop < start:
        raise ValueError(f"--speeds {text!r}: expected STEP > 0 and STOP >= START")
    n = int(round((stop - start) / step)) + 1
    if n > 100000:
        raise ValueError(f"--speeds {text!r}: {n} speeds, at most 100000")
    return start + step * np.arange(n)


def linear_of(model) -> LinearBicycle:
    """The model's own linearisation (numerical, from the nonlinear model)."""
    return LinearBicycle(*canonical_matrices(model), g=model.params.bicycle.g)


def critical_speeds(lin: LinearBicycle) -> dict:
    out = {}
    for name, fn in (("weave_bifurcation", lin.weave_bifurcation_speed),
                     ("weave", lin.weave_speed), ("capsize", lin.capsize_speed)):
        try:
            out[name] = fn()
        except ValueError:
            out[name] = None       # this bicycle has no such crossing there
    return out


def eig_report(model, speeds, csv_path=None, plot_path=None) -> str:
    lin = linear_of(model)
    table = lin.sweep(speeds)
    crit = critical_speeds(lin)
    lines = ["eigenvalues of the linearised model (1/s), modes labelled:",
             f"{'v m/s':>8} {'weave re':>12} {'weave im':>12} {'capsize':>12} "
             f"{'castor':>12}"]
    merged = False
    for v, wr, wi, cap, cas, r1, r2, pim in table:
        if np.isnan(wr):
            weave = f"{r1:12.6f} {r2:12.6f}"
        else:
            weave = f"{wr:12.6f} {wi:12.6f}"
        if np.isnan(pim):
            lines.append(f"{v:8.3f} {weave} {cap:12.6f} {cas:12.6f}")
        else:
            merged = True
            lines.append(f"{v:8.3f} {weave} {cap:12.6f} +-{pim:10.6f}i  (capsize-castor pair)")
    if merged:
        lines.append("(capsize and castor merge into a slow oscillation at some speeds)")
    lines.append("(below the weave bifurcation the weave columns hold its two real roots)")
    fmt = lambda x: "none in range" if x is None else f"{x:.10f} m/s"  # noqa: E731
    lines += ["", f"weave bifurcation speed (real roots merge): {fmt(crit['weave_bifurcation'])}",
              f"weave speed (weave becomes stable):         {fmt(crit['weave'])}",
              f"capsize speed (capsize becomes unstable):   {fmt(crit['capsize'])}"]
    stable = stable_band(lin, speeds)
    lines.append("self-stable (every eigenvalue decays) on the speeds swept: " +
                 (", ".join(f"{a:g} to {b:g} m/s" for a, b in stable) or "none"))
    if csv_path:
        with open(csv_path, "w") as f:
            f.write(CSV_HEADER + "\n")
            for row in table:
                f.write(",".join("" if np.isnan(x) else repr(float(x)) for x in row) + "\n")
        lines.append(f"table: {csv_path}")
    if plot_path:
        _plot(table, crit, plot_path)
        lines.append(f"plot: {plot_path}")
    return "\n".join(lines)


def stable_band(lin, speeds):
    """[(first, last)] runs of swept speeds where all eigenvalues decay."""
    ok = [max(np.linalg.eigvals(lin.A(v)).real) < 0 for v in speeds]
    runs, start = [], None
    for v, good in zip(list(speeds) + [None], ok + [False]):
        if good and start is None:
            start, last = v, v
        elif good:
            last = v
        elif start is not None:
            runs.append((float(start), float(last)))
            start = None
    return runs


class PlotUnavailable(RuntimeError):
    pass


def _plot(table, crit, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise PlotUnavailable("--plot needs matplotlib (pip install "
                              "'bikesim[plot]'); --csv needs nothing") from None
    v = table[:, 0]
    fig, ax = plt.subplots(figsize=(8, 5))
    if crit["weave"] is not None and crit["capsize"] is not None:
        ax.axvspan(crit["weave"], crit["capsize"], color="0.9", label="self-stable")
    ax.plot(v, table[:, 1], "C0", label="weave, real part")
    ax.plot(v, table[:, 5], "C0--")
    ax.plot(v, table[:, 6], "C0--", label="weave, real roots")
    ax.plot(v, table[:, 2], "C0:", label="weave, imaginary part")
    ax.plot(v, table[:, 3], "C1", label="capsize")
    ax.plot(v, table[:, 4], "C2", label="castor")
    ax.axhline(0, color="k", lw=0.6)
    ax.set_ylim(-10, 10)
    ax.set_xlabel("speed v (m/s)")
    ax.set_ylabel("eigenvalue (1/s)")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def linear_report(model, json_path=None) -> str:
    numeric = dict(zip(NAMES, canonical_matrices(model)))
    exact = dict(zip(NAMES, closed_form(model.params.bicycle)))
    lines = []
    worst = 0.0
    for name in NAMES:
        a, b = numeric[name], exact[name]
        scale = np.where(b != 0, np.abs(b), max(np.abs(b).max(), 1e-300))
        worst = max(worst, float((np.abs(a - b) / scale).max()))
        lines.append(f"{name} (nonlinear model, linearised numerically):")
        lines += [f"  {r[0]:22.14f} {r[1]:22.14f}" for r in a]
        lines.append(f"{name} (closed form, Meijaard et al. 2007 appendix A):")
        lines += [f"  {r[0]:22.14f} {r[1]:22.14f}" for r in b]
    lines.append(f"largest relative difference: {worst:.2e}")
    if json_path:
        with open(json_path, "w") as f:
            json.dump({"numerical": {k: v.tolist() for k, v in numeric.items()},
                       "closed_form": {k: v.tolist() for k, v in exact.items()},
                       "equation": "M q'' + v C1 q' + (g K0 + v^2 K2) q = f, "
                                   "q = [roll, steer], Meijaard's signs"}, f, indent=1)
        lines.append(f"written: {json_path}")
    return "\n".join(lines)
