"""Benchmark of the terrain model against the flat core, side by side in
one sitting: CPU microseconds per step (state only; --outputs: outputs
every step) of
``core.simulate`` on flat ground and of ``terrain.terrain_simulate`` on
FLAT (stepped by core.step), a 1 % descent (INCLINE, the terrain
equations), BUMPS and a road PROFILE (rolling grades with speed bumps),
the surface evaluation included, for each
integrator against the flat core's same integrator, without resistances
or (--resistances) with road drag and rolling resistance on every model.
A report, not a test: ``python -m bikesim.bench.terrain``."""

from __future__ import annotations

import time

import numpy as np

from bikesim.bench import timing
from bikesim.bench.physics import NEVER, road_parameters
from bikesim.physics import layout, surface as sf
from bikesim.physics.model import Model
from bikesim.physics.surface_splines import profile_from_points, speed_bump
from bikesim.physics.terrain_model import TerrainModel



def _bumpy_road():
    centres = np.column_stack([np.arange(3.0, 120.0, 5.0), np.zeros(24)])
    return sf.bumps(centres, 0.03, 1.5)


def _road_profile():
    """Rolling +-2 % grades with two speed bumps: ridden hands-free at 5
    m/s it stays up for the whole ride (a steady climb or a cross-fall
    would slow or turn it until it falls, and a run that stops early would
    time fewer steps)."""
    return profile_from_points([0.0, 40.0, 80.0, 120.0, 160.0], [0.0, 0.8, 0.0, 0.8, 0.0],
                               bumps=[speed_bump(30.0, 3.0, 0.05), speed_bump(60.0, 3.0, 0.05)])


def run(seconds=20.0, dt=1e-3, repeats=5, rounds=2, integrators=("rk4", "ab4"),
        resistances=False, output_every=NEVER):
    """Rows (round, integrator, name, us per step, ratio to the flat
    core's same integrator) of a 5 m/s ride of ``seconds`` at step ``dt``,
    the best of ``repeats`` runs; the rounds interleave the models so that
    a busy machine shows in all. Upright and steered straight, the
    bicycle rides along the line of bumps and the road all the way. With
    resistances, every model (the flat core's too) has road_parameters()
    and pedals their power; output_every as simulate's (NEVER: state
    only).

    Raises
    ------
    RuntimeError
        When a ride stops early (a fall or a failed step).
    """
    n = int(round(seconds / dt))
    inputs = np.zeros((n, layout.N_INPUT))
    params = None
    if resistances:
        params, power = road_parameters()
        inputs[:, layout.IN_DRIVE_POWER] = power
    models = (("terrain FLAT", TerrainModel(params, surface=sf.flat())),
              ("terrain INCLINE", TerrainModel(params, surface=sf.incline(0.01, np.pi))),
              ("terrain BUMPS", TerrainModel(params, surface=_bumpy_road())),
              ("terrain PROFILE", TerrainModel(params, surface=_road_profile())))
    rows = []
    for r in range(rounds):
        for integrator in integrators:
            flat = Model(params, integrator=integrator)
            start = flat.state(speed=5.0)
            runs = [lambda: flat.simulate(start.copy(), inputs, dt, output_every=output_every)]
            for name, tm in models:
                y0 = tm.state(speed=5.0)
                if tm.simulate(y0.copy(), inputs, dt, output_every=output_every,
                               integrator=integrator)[2] != n:
                    raise RuntimeError(f"{name}: the ride stopped early")
                runs.append(lambda tm=tm, y0=y0: tm.simulate(
                    y0.copy(), inputs, dt, output_every=output_every, integrator=integrator))
            # in turn within each repeat: a ratio of runs a moment apart,
            # not seconds (these machines drift by tens of percent)
            us = [t / n * 1e6 for t in timing.best_interleaved(runs, repeats,
                                                                 clock=time.process_time)]
            rows.append((r, integrator, "core flat", us[0], 1.0))
            for (name, _), u in zip(models, us[1:]):
                rows.append((r, integrator, name, u, u / us[0]))
    return rows


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser(prog="python -m bikesim.bench.terrain",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--resistances", action="store_true",
                    help="road drag and rolling resistance on every model")
    ap.add_argument("--outputs", action="store_true", help="outputs at every step")
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args(argv)
    for r, integrator, name, us, ratio in run(rounds=a.rounds, resistances=a.resistances,
                                              output_every=1 if a.outputs else NEVER):
        print(f"round {r} {integrator}: {name:16s} {us:7.2f} us/step  "
              f"({ratio:.2f}x the flat core)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
