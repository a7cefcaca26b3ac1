"""Teaching analysis on the command line: ``bikesim eig`` and
``bikesim linear`` (see README)."""

from __future__ import annotations

import json
import math

import numpy as np

from bikesim.errors import SetupError
from bikesim import files
from bikesim.files import number
from bikesim.physics.closed_form import canonical_matrices as closed_form
from bikesim.physics.linear import LinearBicycle, canonical_matrices

NAMES = ("M", "C1", "K0", "K2")
CSV_HEADER = ("v,weave_re,weave_im,capsize,castor,weave_real_1,weave_real_2,"
              "capsize_castor_im")


def parse_speeds(text: str) -> np.ndarray:
    """START:STOP:STEP (STOP included) -> speeds (m/s, each within +-50)."""
    parts = [number(x) for x in text.split(":")]
    if len(parts) != 3 or None in parts:
        raise ValueError(f"--speeds {text!r}: expected START:STOP:STEP in m/s "
                         "(finite numbers), e.g. 0:10:0.5")
    start, stop, step = parts
    if max(abs(start), abs(stop)) > 50.0:
        raise ValueError(f"--speeds {text!r}: expected speeds of -50 to 50 m/s")
    if step <= 0 or stop < start:
        raise ValueError(f"--speeds {text!r}: expected STEP > 0 and STOP >= START")
    n = int(round((stop - start) / step)) + 1
    if n > 100000:
        raise ValueError(f"--speeds {text!r}: {n} speeds, at most 100000")
    return start + step * np.arange(n)


def parse_grade(text: str) -> float:
    """--grade: a grade in percent (rise per 100 of run, a trailing '%'
    allowed; negative downhill) within +-MAX_GRADE."""
    from bikesim.physics.linear_grade import MAX_GRADE
    v = number(text[:-1] if text.strip().endswith("%") else text)
    if v is None or abs(v) > MAX_GRADE:
        raise ValueError(f"--grade {text!r}: expected a grade in percent from "
                         f"-{MAX_GRADE:g} to {MAX_GRADE:g} (rise per 100 m of road, "
                         "negative downhill), e.g. 6 or -3")
    return v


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


def eig_report(model, speeds, csv_path=None, plot_path=None, grade=None) -> str:
    """The eig command's text; on a grade (percent, linear_grade) the table
    gains the heading mode's root."""
    if grade is None:
        lin = linear_of(model)
        table = lin.sweep(speeds)
        lines = ["eigenvalues of the linearised model (1/s), modes labelled:"]
    else:
        from bikesim.physics.linear_grade import GradeBicycle, slope_angle
        lin = GradeBicycle.from_model(model, grade)
        heading = np.array([lin.heading_root(v).real for v in speeds])
        table = np.column_stack([lin.sweep(speeds), heading])
        lines = [f"eigenvalues (1/s) of the model linearised about straight running "
                 f"{'up' if grade >= 0 else 'down'} a {abs(grade):g} % grade "
                 f"({math.degrees(slope_angle(abs(grade))):.3f} degrees) at each speed, "
                 "held by the drive, modes labelled:"]
    crit = critical_speeds(lin)
    lines.append(f"{'v m/s':>8} {'weave re':>12} {'weave im':>12} {'capsize':>12} "
                 f"{'castor':>12}" + ("" if grade is None else f" {'heading':>12}"))
    merged = False
    for row in table:
        v, wr, wi, cap, cas, r1, r2, pim = row[:8]
        if np.isnan(wr):
            weave = f"{r1:12.6f} {r2:12.6f}"
        else:
            weave = f"{wr:12.6f} {wi:12.6f}"
        if np.isnan(pim):
            text = f"{v:8.3f} {weave} {cap:12.6f} {cas:12.6f}"
        else:
            merged = True
            text = f"{v:8.3f} {weave} {cap:12.6f} +-{pim:10.6f}i  (capsize-castor pair)"
        lines.append(text if grade is None else f"{text} {row[8]:12.6f}")
    if merged:
        lines.append("(capsize and castor merge into a slow oscillation at some speeds)")
    lines.append("(below the weave bifurcation the weave columns hold its two real roots)")
    if grade is not None:
        lines.append("(heading: turned off the fall line the bicycle runs straight at the "
                     "lean that keeps gravity in its plane, so the mode is neutral, zero "
                     "up to the differences' error; the other modes are those of the lean "
                     "and steer about that lean)")
    fmt = lambda x: "none in range" if x is None else f"{x:.10f} m/s"  # noqa: E731
    lines += ["", f"weave bifurcation speed (real roots merge): {fmt(crit['weave_bifurcation'])}",
              f"weave speed (weave becomes stable):         {fmt(crit['weave'])}",
              f"capsize speed (capsize becomes unstable):   {fmt(crit['capsize'])}"]
    stable = stable_band(lin, speeds)
    which = ("every eigenvalue decays" if grade is None else
             "every lean and steer eigenvalue decays; the heading is neutral")
    lines.append(f"self-stable ({which}) on the speeds swept: " +
                 (", ".join(f"{a:g} to {b:g} m/s" for a, b in stable) or "none"))
    if csv_path:
        files.check_write(csv_path, "output")   # never over an input
        with open(csv_path, "w") as f:
            f.write(CSV_HEADER + ("" if grade is None else ",heading") + "\n")
            for row in table:
                f.write(",".join("" if np.isnan(x) else repr(float(x)) for x in row) + "\n")
        lines.append(f"table: {csv_path}")
    if plot_path:
        _plot(table, crit, plot_path)
        lines.append(f"plot: {plot_path}")
    return "\n".join(lines)


def stable_band(lin, speeds):
    """[(first, last)] runs of swept speeds where all eigenvalues decay."""
    # (the lean and steer roots: on a grade the neutral heading mode is left out)
    ok = [max(lin._roots(v).real) < 0 for v in speeds]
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


class PlotUnavailable(SetupError):
    pass


def _pyplot():
    """matplotlib's pyplot for files (the plot extra), or PlotUnavailable."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise PlotUnavailable("--plot needs matplotlib (pip install "
                              "'bikesim[plot]'); --csv needs nothing") from None
    return plt


def _plot(table, crit, path):
    plt = _pyplot()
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
    files.check_write(path, "output")   # never over an input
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
        files.check_write(json_path, "output")   # never over an input
        with open(json_path, "w") as f:
            json.dump({"numerical": {k: v.tolist() for k, v in numeric.items()},
                       "closed_form": {k: v.tolist() for k, v in exact.items()},
                       "equation": "M q'' + v C1 q' + (g K0 + v^2 K2) q = f, "
                                   "q = [roll, steer], Meijaard's signs"}, f, indent=1)
        lines.append(f"written: {json_path}")
    return "\n".join(lines)


def mode_shapes(lin: LinearBicycle, v: float, bike):
    """For each mode at speed v: (label, eigenvalue, components) with the
    lean, steer and yaw components of its eigenvector, scaled so the lean is
    1 at phase 0 (or the steer, for a mode without lean). The yaw follows
    from the linearised kinematics: yaw' = (v steer + c steer') cos(lambda)
    / w, so yaw = (v + c s) cos(lambda) / (w s) * steer for eigenvalue s."""
    ev, vec = np.linalg.eig(lin.A(v))
    modes = lin.modes(v)
    out = []
    used = set()

    def take(target, label):
        i = min((k for k in range(4) if k not in used),
                key=lambda k: abs(ev[k] - target))
        used.add(i)
        if abs(ev[i].imag) > 1e-9:          # the conjugate goes with it
            j = min((k for k in range(4) if k not in used),
                    key=lambda k: abs(ev[k] - ev[i].conjugate()))
            used.add(j)
            if ev[i].imag < 0:
                i = j
        s = ev[i]
        lean, steer = vec[0, i], vec[1, i]
        ref = lean if abs(lean) > 1e-9 * abs(steer) else steer
        lean, steer = lean / ref, steer / ref
        yaw = ((v + bike.c * s) * math.cos(bike.lam) / (bike.w * s) * steer
               if abs(s) > 1e-12 else complex(np.nan))
        out.append((label, complex(s), {"lean": complex(lean), "steer": complex(steer),
                                        "yaw": complex(yaw)}))
    if "weave" in modes:
        take(modes["weave"], "weave")
    else:
        for k, r in enumerate(modes["weave_real"]):
            take(complex(r), f"weave (real root {k + 1})")
    if "pair_im" in modes:
        take(complex(modes["capsize"], modes["pair_im"]), "capsize-castor pair")
    else:
        take(complex(modes["capsize"]), "capsize")
        take(complex(modes["castor"]), "castor")
    return out


def modes_report(model, v, plot_path=None) -> str:
    lin = linear_of(model)
    shapes = mode_shapes(lin, v, model.params.bicycle)
    lines = [f"mode shapes at {v:g} m/s (eigenvector components, lean = 1 at 0 deg):",
             f"{'mode':24s} {'eigenvalue 1/s':>22s}   {'lean':>15s} {'steer':>15s} "
             f"{'yaw':>15s}"]
    for label, s, comp in shapes:
        cells = [f"{abs(z):6.3f} {math.degrees(np.angle(z)):7.1f}d" if np.isfinite(z)
                 else f"{'-':>15s}" for z in (comp["lean"], comp["steer"], comp["yaw"])]
        lines.append(f"{label:24s} {s.real:10.5f} {s.imag:+10.5f}i   " + " ".join(cells))
    lines.append("(magnitude, phase in degrees relative to the lean; a steer "
                 "phase ahead of the lean means the front wheel leads)")
    if plot_path:
        plt = _pyplot()
        fig, axes = plt.subplots(1, len(shapes), figsize=(3.2 * len(shapes), 3.4),
                                 subplot_kw=dict(projection="polar"))
        for ax, (label, s, comp) in zip(np.atleast_1d(axes), shapes):
            for name, colour in (("lean", "C0"), ("steer", "C1"), ("yaw", "C2")):
                z = comp[name]
                if np.isfinite(z):
                    ax.annotate("", xy=(np.angle(z), abs(z)), xytext=(0, 0),
                                arrowprops=dict(color=colour, width=1.5, headwidth=7))
                    ax.plot([], [], colour, label=name)
            ax.set_title(f"{label}\n{s.real:.2f}{s.imag:+.2f}i 1/s", fontsize=9)
            top = max(abs(z) for z in comp.values() if np.isfinite(z))
            ax.set_rmax(top * 1.15)
        np.atleast_1d(axes)[0].legend(loc="lower left", fontsize=8)
        fig.suptitle(f"mode shapes at {v:g} m/s")
        fig.tight_layout()
        files.check_write(plot_path, "output")   # never over an input
        fig.savefig(plot_path, dpi=100)
        plt.close(fig)
        lines.append(f"plot: {plot_path}")
    return "\n".join(lines)


def mode_animation_states(model, v, label="weave", seconds=6.0, fps=30.0,
                          slow=4.0, amplitude=math.radians(10.0)):
    """States (one per frame) of the bicycle moving in one mode at speed v,
    its growth or decay removed and slowed `slow` times, lean amplitude
    `amplitude`: for drawing the mode in the 3D scene."""
    from bikesim.physics import core
    lin = linear_of(model)
    shape = {m[0]: m for m in mode_shapes(lin, v, model.params.bicycle)}
    if label not in shape:
        raise ValueError(f"mode {label!r} at {v:g} m/s: expected one of "
                         f"{', '.join(shape)}")
    _, s, comp = shape[label]
    omega = s.imag
    scale = amplitude / max(abs(comp["lean"]), 1e-12)
    states = []
    base = model.state(speed=v)
    for k in range(int(round(seconds * fps))):
        t = k / fps / slow                       # physical time of this frame
        phase = np.exp(1j * omega * t) if omega else 1.0
        y = base.vector.copy()
        y[core.LEAN] = scale * (comp["lean"] * phase).real
        y[core.STEER] = scale * (comp["steer"] * phase).real
        yaw = comp["yaw"]
        y[core.YAW] = scale * (yaw * phase).real if np.isfinite(yaw) else 0.0
        y[core.X] = v * t
        y[core.REAR_WHEEL] = v * t / model.rR
        y[core.FRONT_WHEEL] = v * t / model.params.bicycle.rF
        core.project(y, model.par, core.new_work())
        states.append(y)
    return states, omega


def compare(model, v=4.0, lean_rate=0.5, seconds=5.0, dt=1e-3):
    """The same perturbation (a lean rate at upright, speed v imposed)
    through the linear model (exact: eigen-decomposition) and the nonlinear
    model. Returns (t, linear lean, linear steer, nonlinear lean, nonlinear
    steer, parting time or None): they part where the lean differs by more
    than 10 % of the motion so far (and at least 0.5 degrees)."""
    from bikesim.physics import core
    from bikesim.physics.model import Inputs
    lin = linear_of(model)
    n = int(round(seconds / dt))
    t = np.arange(n + 1) * dt
    ev, vec = np.linalg.eig(lin.A(v))
    x0 = np.array([0.0, 0.0, lean_rate, 0.0])
    coef = np.linalg.solve(vec, x0)
    x = (vec[:, None, :] * (coef * np.exp(np.outer(t, ev)))[None, :, :]).sum(axis=2).real
    st = model.state(speed=v, lean_rate=lean_rate)
    states, _, done = model.simulate(
        st, np.tile(Inputs(speed=v, speed_mode="imposed").as_array(), (n, 1)), dt)
    states = states[:done + 1]
    t = t[:done + 1]
    lean_nl, steer_nl = states[:, core.LEAN], states[:, core.STEER]
    lean_l, steer_l = x[0, :done + 1], x[1, :done + 1]
    so_far = np.maximum.accumulate(np.abs(lean_l))
    apart = np.abs(lean_nl - lean_l) > np.maximum(0.1 * so_far, math.radians(0.5))
    parting = float(t[np.argmax(apart)]) if apart.any() else None
    return t, lean_l, steer_l, lean_nl, steer_nl, parting


def compare_report(model, v, lean_rate, seconds, csv_path=None, plot_path=None):
    t, ll, sl, ln, sn, parting = compare(model, v, lean_rate, seconds)
    lines = [f"lean rate {lean_rate:g} rad/s at upright, {v:g} m/s imposed:",
             f"{'t s':>6} {'lean lin':>10} {'lean nonlin':>12} {'steer lin':>10} "
             f"{'steer nonlin':>12}   (degrees)"]
    for k in range(0, len(t), max(1, len(t) // 20)):
        lines.append(f"{t[k]:6.2f} {math.degrees(ll[k]):10.3f} {math.degrees(ln[k]):12.3f} "
                     f"{math.degrees(sl[k]):10.3f} {math.degrees(sn[k]):12.3f}")
    if parting is None:
        lines.append(f"the two agree throughout (lean within 10 % and 0.5 deg); "
                     f"largest lean {math.degrees(np.abs(ln).max()):.1f} degrees")
    else:
        k = int(round(parting / (t[1] - t[0])))
        lines.append(f"they part at t = {parting:.2f} s, at a lean of "
                     f"{math.degrees(ln[k]):.1f} degrees: beyond it the linear "
                     "model no longer describes the bicycle")
    if csv_path:
        files.check_write(csv_path, "output")   # never over an input
        with open(csv_path, "w") as f:
            f.write("t,lean_linear,lean_nonlinear,steer_linear,steer_nonlinear\n")
            for row in zip(t, ll, ln, sl, sn):
                f.write(",".join(repr(float(x)) for x in row) + "\n")
        lines.append(f"table: {csv_path}")
    if plot_path:
        plt = _pyplot()
        fig, ax = plt.subplots(figsize=(8, 4.5))
        ax.plot(t, np.degrees(ll), "C0--", label="lean, linear")
        ax.plot(t, np.degrees(ln), "C0", label="lean, nonlinear")
        ax.plot(t, np.degrees(sl), "C1--", label="steer, linear")
        ax.plot(t, np.degrees(sn), "C1", label="steer, nonlinear")
        if parting is not None:
            ax.axvline(parting, color="k", lw=0.8, ls=":", label="they part")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("angle (degrees)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        files.check_write(plot_path, "output")   # never over an input
        fig.savefig(plot_path, dpi=100)
        plt.close(fig)
        lines.append(f"plot: {plot_path}")
    return "\n".join(lines)
