"""The sweeps' wall time (``bikesim bench --sweep``; needs the sweep
extra)."""

from __future__ import annotations

import pathlib
import time


SWEEP_LINEAR = """
bicycle = "benchmark"
task = "linear"
[vary.c]
from = -0.05
to = 0.25
steps = 100
[vary.head_angle]
from = 55.0
to = 90.0
steps = {steps}
[speeds]
from = 0.0
to = 10.0
step = 0.1
"""
SWEEP_RIDE = """
bicycle = "benchmark"
task = "ride"
[vary.c]
from = 0.02
to = 0.2
steps = 40
[vary.mB]
from = 60.0
to = 110.0
steps = {steps}
[ride]
seconds = 10.0
speed = 4.0
rider = "balance"
push = 80.0
push_at = 2.0
"""


def sweep_benchmark(linear=10_000, rides=1_000, runs=(("serial", 1), ("processes", 2),
                                                      ("dask", 2))):
    """Seconds for the issue's two sweeps (a 100 x 100 linear grid over
    0-10 m/s at 0.1 m/s; 1,000 ten-second rides with the balance rider and
    a push) on each (backend, workers): rows (task, count, backend,
    workers, seconds)."""
    import tempfile

    from bikesim.sweep import runner
    from bikesim.sweep.spec import load
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for task, text, count, per in (("linear", SWEEP_LINEAR, linear, 100),
                                       ("ride", SWEEP_RIDE, rides, 40)):
            spec_file = pathlib.Path(d) / f"{task}.toml"
            spec_file.write_text(text.format(steps=max(1, count // per)))
            spec = load(spec_file)
            for backend, workers in runs:
                out = pathlib.Path(d) / f"{task}-{backend}-{workers}.csv"
                t0 = time.perf_counter()
                runner.run(spec, out, workers=workers, backend=backend)
                rows.append((task, spec.count(), backend, workers, time.perf_counter() - t0))
    return rows
