"""Benchmarks: ``bikesim bench``, one module per layer measured.

``physics`` (us per step and real-time factor of each integrator, one
right-hand side, the work-precision table, simulate_batch), ``ops`` (the
arithmetic one RHS evaluates, counted in the source), ``loop`` (a ride
through the engine with a log, a rider in the loop, a memory soak),
``render`` (the scene's frame time, a fresh process's first frame),
``gym`` (vector environments' steps per second) and ``sweep`` (the
sweeps' wall time). ``report`` prints each; ``run(BenchPlan)`` picks what
the plan asks for. Best of several repeats, since machines are noisy;
compare numbers only within one run.

This package imports from every layer below the command line and sits
beside it (``bikesim.cli`` calls it; it calls nothing of ``bikesim.cli``).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class BenchPlan:
    """What ``bikesim bench`` was asked to measure.

    Parameters
    ----------
    seconds : float
        Simulated seconds per repeat of the stepping benchmark, s.
    repeats : int
        Repeats of each measurement (the best is reported).
    ride, render, batch : bool
        Also a ride through the engine, the renderer, simulate_batch.
    course : bikesim.world.course.Course or None
        With ``render``: the scene drawn on this course.
    accuracy, ops, gym, sweep : bool
        Only the work-precision table, the operation counts, the
        environments, the sweeps.
    soak : float or None
        Only a soak this long, simulated s.
    """
    seconds: float = 20.0
    repeats: int = 5
    ride: bool = False
    render: bool = False
    course: object = None
    batch: bool = False
    accuracy: bool = False
    ops: bool = False
    gym: bool = False
    sweep: bool = False
    soak: float | None = None


def run(plan: BenchPlan) -> int:
    """Measure and print what the plan asks for; the exit code (0)."""
    from bikesim.bench import report
    for only in ("accuracy", "ops", "gym", "sweep", "soak"):
        if getattr(plan, only):
            getattr(report, only)(plan)
            return 0
    report.steps(plan)
    if plan.batch:
        report.batch(plan)
    if plan.render:
        report.render(plan)
    if plan.ride:
        report.ride(plan)
    return 0
