"""Each benchmark measured and printed as ``bikesim bench`` shows it."""

from __future__ import annotations

import time


def accuracy(plan) -> None:
    from bikesim.bench.physics import accuracy_table
    print("work and precision over a 10 s perturbed ride at 5 m/s (reference: rk4 "
          "at 0.05 ms; errors sampled every 10 ms):")
    print(f"  {'integrator':10s} {'step ms':>8s} {'lean/steer/yaw rad':>19s} "
          f"{'position m':>11s} {'wall s':>8s} {'x real time':>11s}")
    for integrator, ms, angle, pos, wall, stopped in accuracy_table(repeats=plan.repeats):
        line = (f"  {integrator:10s} {ms:8.2f} {angle:19.2e} {pos:11.2e} {wall:8.4f} "
                f"{10.0 / wall:11.0f}")
        if stopped:
            line += f"  (stopped at {stopped[0]:.3f} s: {stopped[1]})"
        print(line)
    print("  (ab4 restarts its history, with rk4 steps, whenever an input changes)")


def ops(plan) -> None:
    from bikesim.bench.ops import rhs_operations
    print("arithmetic operations (+ - * / and negation) in the source, per call:")
    for what, count in rhs_operations():
        print(f"  {count:6d}  {what}")


def gym(plan) -> None:
    from bikesim.bench.gym import gym_benchmark
    from bikesim.bench.physics import numba_threads
    print("Gymnasium vector environments: env steps/s (control 100 Hz, physics 1 kHz, "
          f"best of {plan.repeats}, {numba_threads()} threads):")
    for env_id, n, integrator, rate, single in gym_benchmark(repeats=plan.repeats):
        print(f"  {env_id:24s} {integrator} N = {n:4d}: {rate:10,.0f} on blocks of 8, "
              f"{single:10,.0f} a bicycle at a time ({rate / single:.2f}x)")


def sweep(plan) -> None:
    from bikesim.bench.sweep import sweep_benchmark
    print("sweeps (wall time from start to the results written, workers included):")
    for task, count, backend, workers, seconds in sweep_benchmark():
        print(f"  {task:6s} {count:6,d} bicycles, {backend:9s} {workers} worker"
              f"{'s' if workers > 1 else ' '}: {seconds:7.1f} s "
              f"({count / seconds:8,.0f} bicycles/s)", flush=True)


def soak(plan) -> None:
    from bikesim.bench.loop import soak as soak_run
    print(f"soak: {plan.soak:g} s on the figure eight, path rider, CSV log at 100 Hz")
    rows = soak_run(plan.soak)
    if len(rows) > 1:
        print(f"memory from the first report to the last: RSS "
              f"{rows[-1][2] - rows[0][2]:+.1f} MB, Python heap "
              f"{rows[-1][3] - rows[0][3]:+.2f} MB")


def steps(plan) -> None:
    from bikesim.bench.physics import run
    from bikesim.physics.model import Model
    t0 = time.perf_counter()
    Model()
    print(f"model ready in {time.perf_counter() - t0:.2f} s "
          "(compiles once, then numba's cache)")
    rows, rhs_cost = run(plan.seconds, repeats=plan.repeats)
    sampled, _ = run(plan.seconds, repeats=plan.repeats, output_every=10)
    print(f"{plan.seconds:g} s rides at 1 kHz, best of {plan.repeats}:")
    for (name, us, factor), (_, us10, factor10) in zip(rows, sampled):
        print(f"  {name}: {us:6.3f} us/step  {factor:7.0f} x real time; with the "
              f"outputs at 100 Hz {us10:6.3f} us/step  {factor10:6.0f} x")
    print(f"  one RHS evaluation: {rhs_cost[False]:.3f} us "
          f"(the outputs, contact forces, torques, energy: {rhs_cost[True]:.3f} us)")
    from bikesim.bench.physics import resistance_benchmark
    cost = resistance_benchmark(plan.seconds, repeats=plan.repeats)
    print(f"  rk4 with the resistances off {cost['off']:.3f} us/step, on (drag, rolling, "
          f"pedalling power) {cost['on']:.3f} us ({cost['on'] / cost['off'] - 1:+.1%}), "
          f"in a wind {cost['wind']:.3f} us ({cost['wind'] / cost['off'] - 1:+.1%})")


def batch(plan) -> None:
    from bikesim.bench.physics import batch_benchmark
    print("simulate_batch, RK4 at 1 kHz, each bicycle its own parameters (M bicycle-steps/s;"
          " one bicycle's RK4 step rate beside it, measured with each N):")
    for n_bikes, fast, one, scalar, single, threads in batch_benchmark(repeats=plan.repeats):
        print(f"  N = {n_bikes:4d}: {fast / 1e6:5.2f} on {threads} threads, {one / 1e6:5.2f} on "
              f"one ({one / single:.2f}x one bicycle's {single / 1e6:.2f}); scalar lanes "
              f"{scalar / 1e6:5.2f} on one ({scalar / single:.2f}x)")


def render(plan) -> None:
    """The scene's frame time (on the plan's course, if any) and the first
    frame from a fresh process."""
    from bikesim.bench.render import first_frame_benchmark, render_benchmark
    course = plan.course
    renderer, rows = render_benchmark(course=course)
    print(f"scene at 1280x720 on {renderer} (median of 60 frames"
          + (f", at the start of {course.name}" if course else "") + "):")
    for samples, phys, rend in rows:
        print(f"  MSAA {samples or 'off'}: {phys + rend:5.1f} ms/frame "
              f"({1000 / (phys + rend):3.0f} fps): physics {phys:.2f} ms, "
              f"drawing {rend:.1f} ms")
    first = first_frame_benchmark()
    if first is not None:
        imports, load, window = first
        print(f"first frame of a keyboard ride, from a fresh process (warm cache, best "
              f"of 3): {sum(first):.2f} s = imports {imports:.2f} + the model from "
              f"the cache {load:.2f} + window, scene, assist and frame {window:.2f}")


def ride(plan) -> None:
    from bikesim.bench.loop import ride_benchmark, rider_benchmark
    print("headless 60 s ride at 1 kHz, CSV log at 100 Hz, events on:")
    for name in ("rk4", "ab4"):
        wall, bare = ride_benchmark(name, repeats=plan.repeats)
        print(f"  {name}: {wall:.3f} s ({60 / wall:.0f}x real time); "
              f"bare steps {bare:.3f} s ({60 / bare:.0f}x): loop and "
              f"logging {wall - bare:.3f} s = {(wall - bare) / bare:.0%} "
              "of the physics")
    rows = rider_benchmark(repeats=plan.repeats)
    base = rows[0][1]
    print("a rider in the loop (60 s headless, rk4, no log): " + ", ".join(
        f"{name} {t:.3f} s" + (f" ({(t - base) / base:+.1%})" if t is not base else "")
        for name, t in rows))
