"""Timing shared by the benchmarks."""

from __future__ import annotations

import time


def best(fn, repeats, clock=time.perf_counter):
    """The shortest time (s) of fn() over repeats calls on clock (wall time
    by default; ``time.process_time`` for CPU time, which on a shared
    machine leaves out the other processes' turns): machines are noisy,
    the minimum is the cost."""
    shortest = float("inf")
    for _ in range(repeats):
        t = clock()
        fn()
        shortest = min(shortest, clock() - t)
    return shortest


def best_interleaved(fns, repeats, clock=time.perf_counter):
    """best() of each of fns, taking them in turn within each repeat: a
    ratio of two of them then compares runs a moment apart, not runs
    seconds apart (these machines' speed drifts by tens of percent
    within a minute)."""
    shortest = [float("inf")] * len(fns)
    for _ in range(repeats):
        for i, fn in enumerate(fns):
            t = clock()
            fn()
            shortest[i] = min(shortest[i], clock() - t)
    return shortest
