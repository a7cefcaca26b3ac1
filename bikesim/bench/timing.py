"""Timing shared by the benchmarks."""

from __future__ import annotations

import time


def best(fn, repeats):
    """The shortest wall time (s) of fn() over repeats calls: machines are
    noisy, the minimum is the cost."""
    shortest = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        shortest = min(shortest, time.perf_counter() - t)
    return shortest
