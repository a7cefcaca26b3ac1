"""Benchmarks of the loop: a ride through the engine with a log, a rider
in the loop, and a long soak that reports memory."""

from __future__ import annotations

import time

import numpy as np

from bikesim.bench.timing import best
from bikesim.physics.model import Inputs, Model


def ride_benchmark(integrator, seconds=60.0, repeats=3):
    """Wall time of a headless engine run with a 100 Hz CSV log, and of the
    same steps bare (model.simulate alone)."""
    import pathlib
    import tempfile

    from bikesim.loop import config
    from bikesim.loop.engine import Engine, ZeroSource
    from bikesim.loop.log import open_log
    cfg = config.load(overrides={"physics.integrator": integrator})
    model = Model(integrator=integrator)
    tmp = pathlib.Path(tempfile.mkdtemp())

    def engine_run():
        log = open_log(tmp / "bench.csv", cfg)
        eng = Engine(model, cfg, ZeroSource(50.0, 1.0, 0.2), [log])
        eng.run(seconds)
        eng.close()
    n = int(round(seconds * cfg["physics"]["rate"]))
    inputs = np.tile(Inputs().as_array(), (n, 1))

    def bare():
        model.simulate(model.state(speed=5.0), inputs, 1e-3)
    engine_run()
    return best(engine_run, repeats), best(bare, repeats)


def rider_benchmark(seconds=60.0, repeats=3):
    """Wall time of a 60 s headless run (no log) without a rider, with the
    balance rider and with the path rider on the 10 m circle: what a
    controller in the loop costs."""
    from bikesim.loop import config
    from bikesim.loop.engine import Engine, ZeroSource
    from bikesim.rider.rider import from_config
    from bikesim.world.path import load
    model = Model()
    cfg = config.load()
    circle = load("circle_10m")
    path_cfg = config.load(overrides={"initial.speed": 4.0})
    path_cfg["initial"]["x"], path_cfg["initial"]["y"], path_cfg["initial"]["heading"] = \
        circle.start

    def plain():
        Engine(model, cfg, ZeroSource(50.0, 1.0, 0.2)).run(seconds)

    def balance():
        Engine(model, cfg, ZeroSource(50.0, 1.0, 0.2),
               rider=from_config(model, cfg, "balance")).run(seconds)

    def path():
        Engine(model, path_cfg, ZeroSource(),
               rider=from_config(model, path_cfg, "path", circle)).run(seconds)
    for fn in (plain, balance, path):
        fn()
    return [(name, best(fn, repeats)) for name, fn in
            (("no rider", plain), ("balance rider", balance), ("path rider", path))]


def soak(seconds=3600.0, every=300.0, out=None, say=print):
    """Ride the figure eight with the path rider and a 100 Hz CSV log for
    `seconds` of simulated time; the process's resident memory and the
    Python heap (tracemalloc) every `every` simulated seconds. Returns the
    rows (sim time, wall time, RSS MB, heap MB)."""
    import pathlib
    import resource
    import tempfile
    import tracemalloc

    from bikesim.loop import config
    from bikesim.loop.engine import Engine, ZeroSource
    from bikesim.loop.log import open_log
    from bikesim.rider.rider import from_config
    from bikesim.world.path import load

    def rss_mb():
        for line in open("/proc/self/status"):
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    eight = load("figure_eight")
    cfg = config.load(overrides={"initial.speed": 5.0})
    cfg["initial"]["x"], cfg["initial"]["y"], cfg["initial"]["heading"] = eight.start
    model = Model()
    out = pathlib.Path(out or tempfile.mkdtemp()) / "soak.csv"
    rider = from_config(model, cfg, "path", eight)
    log = open_log(out, cfg, extras=rider.extras)
    engine = Engine(model, cfg, ZeroSource(), [log], rider=rider)
    tracemalloc.start()
    rows = []
    t0 = time.perf_counter()
    while engine.t < seconds - 1e-9 and not engine.stopped:
        engine.run(min(every, seconds - engine.t))
        heap = tracemalloc.get_traced_memory()[0] / 1e6
        rows.append((engine.t, time.perf_counter() - t0, rss_mb(), heap))
        say(f"  t = {engine.t:7.0f} s  wall {rows[-1][1]:6.1f} s  RSS {rows[-1][2]:6.1f} MB  "
            f"Python heap {heap:5.2f} MB")
    engine.close()
    tracemalloc.stop()
    say(f"  log {out}: {out.stat().st_size / 1e6:.0f} MB; the ride "
        f"{'stopped: ' + engine.stopped if engine.stopped else 'went on without a fall'}")
    return rows
