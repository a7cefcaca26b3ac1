"""The Gymnasium vector environments' steps per second (``bikesim bench
--gym``; needs the gym extra)."""

from __future__ import annotations

import time

import numpy as np


def gym_benchmark(sizes=(1, 64, 1024), repeats=3, integrators=("ab4", "rk4")):
    """Environment steps per second of the vector environments (control at
    100 Hz, physics at 1 kHz, zero actions, autoreset on), best of repeats,
    with the control period on blocks of 8 bicycles (the default) and a
    bicycle at a time, side by side: rows (env id, N, integrator, steps/s
    on blocks, steps/s a bicycle at a time)."""
    import gymnasium as gym

    import bikesim.gym  # noqa: F401  (registers the environments)
    from bikesim.gym import tasks
    rows = []
    for env_id in ("bikesim/Balance-v0", "bikesim/PathFollow-v0"):
        for integrator in integrators:
            for n in sizes:
                rate = {}
                for vectorised in (True, False):
                    tasks.Balance.vectorised = vectorised
                    try:
                        rate[vectorised] = _steps_per_second(gym, env_id, n, integrator,
                                                             repeats)
                    finally:
                        tasks.Balance.vectorised = True
                rows.append((env_id, n, integrator, rate[True], rate[False]))
    return rows


def _steps_per_second(gym, env_id, n, integrator, repeats):
    envs = gym.make_vec(env_id, num_envs=n, integrator=integrator)
    envs.reset(seed=0)
    act = np.zeros((n, 1), np.float32)
    envs.step(act)
    steps = max(20, min(2000, 100000 // n))
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            envs.step(act)
        best = min(best, time.perf_counter() - t0)
    envs.close()
    return n * steps / best
