"""A map of a sweep over two varied parameters (matplotlib, the sweep extra).

Linear sweeps colour the self-stable band's width (self_stable_max -
self_stable_min, m/s; grey where there is no band); ride sweeps colour the
largest lean (degrees), with the falls crossed out. A grid is drawn as
cells, random samples as dots.
"""

from __future__ import annotations

import math

import numpy as np

from bikesim.errors import InputError

UNITS = {"head_angle": "deg", "lambda": "rad"}
WORDS = {"c": "trail c", "w": "wheelbase w", "lambda": "steer axis tilt lambda",
         "head_angle": "head angle", "rR": "rear wheel radius rR",
         "rF": "front wheel radius rF", "mB": "rear frame mass mB",
         "mH": "front frame mass mH", "IFyy": "front wheel spin inertia IFyy",
         "IRyy": "rear wheel spin inertia IRyy", "rider.mass": "upper body mass"}


class PlotError(InputError):
    """A map that cannot be drawn: the message says why."""


def _label(name):
    from bikesim.physics.parameters import UNITS as BENCHMARK_UNITS
    key = name.rpartition(".")[2]
    unit = UNITS.get(name) or BENCHMARK_UNITS.get(key, "")
    words = WORDS.get(name, name)
    return f"{words} ({unit})" if unit else words


def _base_value(spec, name):
    """The spec's bicycle's own value of a varied parameter."""
    b = spec.base()
    if name == "head_angle":
        return 90.0 - math.degrees(b.bicycle.lam)
    section, _, key = name.rpartition(".")
    if section in ("", "bicycle"):
        return getattr(b.bicycle, "lam" if key == "lambda" else key)
    if section == "push":
        return getattr(b, "push_" + key)
    return getattr(b.rider if section == "rider" else b.steer_stop, key)


def stability_map(spec, table: dict, path) -> None:
    """Draw the map of results (read_results' columns) to path (.png)."""
    if len(spec.names) != 2:
        raise PlotError(f"--plot draws a map over two varied parameters; {spec.file} "
                        f"varies {len(spec.names)} ({', '.join(spec.names)})")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise PlotError("--plot needs matplotlib: pip install 'bikesim[sweep]'") from None
    xn, yn = spec.names
    x = np.array(table[xn], dtype=float)
    y = np.array(table[yn], dtype=float)

    def column(name):
        return np.array([math.nan if v is None else float(v) for v in table[name]])

    if spec.task == "linear":
        value = column("self_stable_max") - column("self_stable_min")
        label = "width of the self-stable speed band (m/s)"
        title = (f"Self-stable speeds of the {spec.bicycle} bicycle "
                 f"({spec.speeds[0]:g}-{spec.speeds[1]:g} m/s)")
    else:
        value = np.degrees(column("max_lean"))
        label = "largest lean (deg)"
        title = f"{spec.ride.seconds:g} s rides of {spec.bicycle} at {spec.ride.speed:g} m/s"
    fig, ax = plt.subplots(figsize=(7.5, 5.5), dpi=110)
    cmap = plt.get_cmap("viridis").with_extremes(bad="#bbbbbb")
    if spec.samples is None:
        nx, ny = spec.params[0].steps, spec.params[1].steps
        grid = np.ma.masked_invalid(value.reshape(nx, ny).T)
        mesh = ax.pcolormesh(x.reshape(nx, ny).T, y.reshape(nx, ny).T, grid, cmap=cmap,
                             shading="nearest")
    else:
        ok = np.isfinite(value)
        ax.scatter(x[~ok], y[~ok], s=8, c="#bbbbbb", label="none")
        mesh = ax.scatter(x[ok], y[ok], s=8, c=value[ok], cmap=cmap)
    fig.colorbar(mesh, ax=ax, label=label)
    if spec.task == "ride":
        fell = np.array([bool(v) for v in table["fell"]])
        if fell.any():
            ax.scatter(x[fell], y[fell], marker="x", c="#d62728", s=18, label="fell")
    else:
        top = np.array([bool(v) for v in table["stable_at_top"]])
        if top.any():
            ax.scatter(x[top], y[top], marker=".", c="white", s=3,
                       label=f"band runs past {spec.speeds[1]:g} m/s")
        ax.scatter([], [], marker="s", c="#bbbbbb", label="never self-stable")
    bx, by = _base_value(spec, xn), _base_value(spec, yn)
    p0, p1 = spec.params
    if p0.lo <= bx <= p0.hi and p1.lo <= by <= p1.hi:
        ax.scatter([bx], [by], marker="*", s=160, c="#d62728", edgecolors="white",
                   label=f"the {spec.bicycle} bicycle")
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9, facecolor="#cfcfcf")
    ax.set_xlabel(_label(xn))
    ax.set_ylabel(_label(yn))
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
