"""Benchmark of the terrain model against the flat core, side by side in
one sitting: microseconds per RK4 step (state only, no outputs) of
``core.simulate`` on flat ground and of ``terrain.terrain_simulate`` on
FLAT and on BUMPS (the surface evaluation included). A report, not a test:
``python -m bikesim.bench.terrain``."""

from __future__ import annotations

import numpy as np

from bikesim.bench.timing import best
from bikesim.physics import layout, surface as sf
from bikesim.physics.model import Model
from bikesim.physics.terrain_model import TerrainModel

NEVER = 10 ** 9     # output_every: no outputs


def _bumpy_road():
    centres = np.column_stack([np.arange(3.0, 120.0, 5.0), np.zeros(24)])
    return sf.bumps(centres, 0.03, 1.5)


def run(seconds=20.0, dt=1e-3, repeats=5, rounds=2):
    """Rows (round, name, us per step, ratio to the flat core) of a 5 m/s
    ride of ``seconds`` at step ``dt``, the best of ``repeats`` runs; the
    rounds interleave the three so that a busy machine shows in all."""
    n = int(round(seconds / dt))
    inputs = np.zeros((n, layout.N_INPUT))
    flat = Model()
    models = (("terrain FLAT", TerrainModel(surface=sf.flat())),
              ("terrain BUMPS", TerrainModel(surface=_bumpy_road())))
    rows = []
    for r in range(rounds):
        start = flat.state(speed=5.0, lean=0.05)
        us_flat = best(lambda: flat.simulate(start.copy(), inputs, dt, output_every=NEVER),
                       repeats) / n * 1e6
        rows.append((r, "core flat", us_flat, 1.0))
        for name, tm in models:
            y0 = tm.state(speed=5.0, lean=0.05)
            us = best(lambda: tm.simulate(y0.copy(), inputs, dt, output_every=NEVER),
                      repeats) / n * 1e6
            rows.append((r, name, us, us / us_flat))
    return rows


def main():
    for r, name, us, ratio in run():
        print(f"round {r}: {name:14s} {us:7.2f} us/step  ({ratio:.2f}x the flat core)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
