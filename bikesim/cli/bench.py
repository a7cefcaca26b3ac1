"""Benchmark of the model: ``bikesim bench`` (or ``python -m bikesim.cli.bench``).

Prints microseconds per physics step and the real-time factor at the default
1 kHz step for each integrator (full model: rider, constraint solve, Newton
projection; the state alone, and with the outputs at 100 Hz as a log asks),
and the cost of one right-hand side evaluation. Best of several repeats,
since machines are noisy; compare numbers only within one run. Options add a
work-precision table (--accuracy), many bicycles per call (--batch), the
arithmetic one RHS does (--ops), a ride through the engine (--ride), the
renderer (--render) and a long memory soak (--soak).
"""

from __future__ import annotations

import argparse
import ast
import collections
import inspect
import pathlib
import sys
import time

import numpy as np
from numba import njit

from bikesim.physics import core
from bikesim.physics.model import STATUS_TEXT, Inputs, Model


@njit(**core.HOT)
def _rhs_loop(n, y, u, par, dy, out, want_out, work):
    trig, wi, loads, red = work.trig, work.wi, work.loads, work.red
    for _ in range(n):
        if want_out:
            core.outputs(y, u, par, out, work)
        else:
            core.rhs(y, u, par, dy, trig, wi, loads, red)


def _best(fn, repeats):
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def run(seconds=20.0, dt=1e-3, repeats=5, integrators=("rk4", "ab4"), output_every=0):
    """Best time per step of a ride at 1 kHz for each integrator: the state
    alone (output_every=0), or with the outputs (contact forces, energy,
    torques) every output_every-th step."""
    n = int(round(seconds / dt))
    every = output_every or n + 1
    rows = []
    for name in integrators:
        model = Model(integrator=name)
        inputs = np.tile(Inputs(steer_torque=0.1).as_array(), (n, 1))
        model.simulate(model.state(speed=5.0, lean_rate=0.3), inputs[:10], dt, every)

        def ride():
            model.simulate(model.state(speed=5.0, lean_rate=0.3), inputs, dt, every)
        t = _best(ride, repeats)
        rows.append((name, t / n * 1e6, dt / (t / n)))
    model = Model()
    st = model.state(speed=5.0, lean=0.1, steer=0.05, lean_rate=0.2)
    y, u = st.vector.copy(), Inputs().as_array()
    dy, out, work = np.zeros(core.N_STATE), np.zeros(core.N_OUT), core.make_work()
    core.project(y, model.par, work)
    m = 200_000
    rhs_cost = {}
    for want_out in (False, True):
        _rhs_loop(10, y, u, model.par, dy, out, want_out, work)
        t = _best(lambda: _rhs_loop(m, y, u, model.par, dy, out, want_out,
                                    work), repeats)
        rhs_cost[want_out] = t / m * 1e6
    return rows, rhs_cost


def ride_benchmark(integrator, seconds=60.0, repeats=3):
    """Wall time of a headless engine run with a 100 Hz CSV log, and of the
    same steps bare (model.simulate alone)."""
    import pathlib
    import tempfile

    from bikesim.loop import config
    from bikesim.loop.engine import Engine, ZeroSource
    from bikesim.loop.log import open_log
    cfg = config.load(sets=[f'physics.integrator="{integrator}"'])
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
    return _best(engine_run, repeats), _best(bare, repeats)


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
    path_cfg = config.load(sets=["initial.speed=4"])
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
    return [(name, _best(fn, repeats)) for name, fn in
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
    cfg = config.load(sets=["initial.speed=5"])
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


ACCURACY_STEPS_MS = (0.25, 0.5, 1.0, 2.0, 5.0)


def accuracy_table(seconds=10.0, reference_ms=0.05, repeats=3):
    """Work and precision: for each integrator and step, the largest
    departure of lean, steer and heading (rad) and of the rear contact (m)
    from the model's own tight solution (RK4 at reference_ms) over a
    perturbed ride (5 m/s, a lean-rate kick, a 0.5 N m steer-torque pulse
    from 1 to 1.5 s, held between steps as every input is), sampled every
    10 ms; and the wall time of the ride. Rows (integrator, step ms, angle
    error, position error, wall s, None or the time (s) and status of a ride
    that stopped)."""
    def ride(integrator, dt):
        model = Model(integrator=integrator)
        n = int(round(seconds / dt))
        u = np.zeros((n, core.N_INPUT))
        t = dt * np.arange(n)
        u[:, core.IN_STEER_TORQUE] = np.where((t >= 1.0) & (t < 1.5), 0.5, 0.0)
        state = model.state(speed=5.0, lean_rate=0.4)
        every = int(round(0.01 / dt))
        best, states = float("inf"), None
        for _ in range(repeats):
            st = state.copy()
            t0 = time.perf_counter()
            states, outs, done = model.simulate(st, u, dt, n + 1)
            best = min(best, time.perf_counter() - t0)
        stopped = None
        if done < n:
            stopped = (done * dt, STATUS_TEXT.get(int(outs[done, core.OUT_STATUS]),
                                                  "stopped"))
        return states[: done + 1: every], best, stopped
    ref, _, _ = ride("rk4", reference_ms * 1e-3)
    rows = []
    a = [core.LEAN, core.STEER, core.YAW]
    for integrator in ("rk4", "ab4"):
        for ms in ACCURACY_STEPS_MS:
            states, wall, stopped = ride(integrator, ms * 1e-3)
            n = min(len(states), len(ref))
            angle = float(np.abs(states[:n, a] - ref[:n, a]).max())
            pos = float(np.abs(states[:n, [core.X, core.Y]] - ref[:n, [core.X, core.Y]]).max())
            rows.append((integrator, ms, angle, pos, wall, stopped))
    return rows


ARITHMETIC = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)


def operation_counts(source: str, names) -> dict:
    """Arithmetic operations (+ - * / ** and unary minus, each one) and
    function calls in each named function of Python source, counted on its
    syntax tree: every line is run once, so for straight-line generated code
    this is the work of one call. {name: (operations, Counter of calls)}."""
    found = {}
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef) and node.name in names:
            ops, calls = 0, collections.Counter()
            for sub in ast.walk(node):
                if isinstance(sub, ast.BinOp) and isinstance(sub.op, ARITHMETIC):
                    ops += 1
                elif isinstance(sub, ast.UnaryOp) and isinstance(sub.op, ast.USub):
                    ops += 1
                elif isinstance(sub, ast.Call):
                    calls[ast.unparse(sub.func)] += 1
            found[node.name] = (ops, calls)
    return found


def rhs_operations() -> list:
    """What one RHS evaluates: the generated reduced equations and the
    scalar code around them (core.rhs_of_trig, all four mode branches
    counted, so a bound), and for comparison the full path the outputs
    take. Rows (what, operations)."""
    import bikesim._data.generated_eom.whipple as whipple
    generated = operation_counts(pathlib.Path(whipple.__file__).read_text(),
                                 ("reduced", "eom", "constraint_jacobian"))
    scalar = operation_counts(inspect.getsource(core), ("rhs_of_trig",))["rhs_of_trig"][0]
    return [("reduced equations (generated)", generated["reduced"][0]),
            ("free accelerations, state derivative (core.rhs_of_trig)", scalar),
            ("one RHS in all", generated["reduced"][0] + scalar),
            ("the outputs' path: mass matrix and forcing (generated eom)", generated["eom"][0]),
            ("the outputs' path: constraint Jacobian (generated)",
             generated["constraint_jacobian"][0])]


def batch_benchmark(sizes=(1, 64, 1024), bike_steps=1_000_000, repeats=3):
    """Bicycle-steps per second of simulate_batch (RK4, 1 kHz, each bicycle
    its own parameters and push) for each N, on all cores and on one
    thread: rows (N, steps/s all threads, steps/s one thread, threads)."""
    import dataclasses

    import numba

    from bikesim.physics.batch import simulate_batch
    from bikesim.physics.parameters import Bicycle, ModelParameters
    rows = []
    threads = numba.config.NUMBA_NUM_THREADS
    for n_bikes in sizes:
        steps = max(100, bike_steps // n_bikes)
        models = [Model(ModelParameters(bicycle=dataclasses.replace(
            Bicycle(), c=0.06 + 0.04 * k / max(1, n_bikes - 1)))) for k in range(min(n_bikes, 16))]
        pars = np.array([models[k % len(models)].par for k in range(n_bikes)])
        y0 = np.array([models[k % len(models)].state(speed=4.0 + 2.0 * (k % 7) / 7,
                                                      lean_rate=0.2).vector
                       for k in range(n_bikes)])
        u = np.zeros((n_bikes, core.N_INPUT))
        u[:, core.IN_STEER_TORQUE] = np.linspace(-0.1, 0.1, n_bikes)
        simulate_batch(y0.copy(), u, pars, 1e-3, 10)
        per = {}
        for t in (threads, 1):
            numba.set_num_threads(t)
            best = _best(lambda: simulate_batch(y0.copy(), u, pars, 1e-3, steps), repeats)
            per[t] = n_bikes * steps / best
        numba.set_num_threads(threads)
        rows.append((n_bikes, per[threads], per[1], threads))
    return rows


FIRST_FRAME = r"""
import json, time
t0 = time.perf_counter()
import numba, numpy, pygame, moderngl  # noqa: F401
from bikesim.loop import config
from bikesim.physics.model import Model
from bikesim.render.app import App
t1 = time.perf_counter()
cfg = config.load()
model = Model()
t2 = time.perf_counter()
app = App(model, cfg, (1280, 720))
app.run(max_frames=1)
app.ctx.finish()
t3 = time.perf_counter()
app.close()
print(json.dumps([t1 - t0, t2 - t1, t3 - t2]))
"""


def first_frame_benchmark(repeats=3):
    """Seconds from a fresh process's start to the window's first frame
    (the default keyboard ride, warm numba cache), best of repeats, split
    into (imports, the model from the cache, window + scene + assist + the
    frame). Under SDL's offscreen driver when there is no display."""
    import json
    import os
    import subprocess
    import sys
    env = dict(os.environ, SDL_AUDIODRIVER="dummy", PYGAME_HIDE_SUPPORT_PROMPT="1")
    # a warm cache includes Python's own bytecode, as an installed bikesim has
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        env["SDL_VIDEODRIVER"] = "offscreen"
    best = None
    for _ in range(repeats):
        r = subprocess.run([sys.executable, "-c", FIRST_FRAME], env=env,
                           capture_output=True, text=True, timeout=300)
        if r.returncode != 0:
            return None
        parts = json.loads(r.stdout.strip().splitlines()[-1])
        if best is None or sum(parts) < sum(best):
            best = parts
    return best


def render_benchmark(size=(1280, 720), frames=60, course=None):
    """Per-frame cost of the default scene drawn offscreen (chase camera,
    HUD, tracks) with and without 4x MSAA, and the physics of one 60 Hz
    frame (17 steps through the engine)."""
    import statistics

    from bikesim.loop import config
    from bikesim.loop.engine import Engine, ZeroSource
    from bikesim.render.camera import Camera
    from bikesim.render.hud import Hud
    from bikesim.render.scene import Renderer, create_offscreen_context
    ctx = create_offscreen_context()
    target = ctx.framebuffer(color_attachments=[ctx.texture(size, 3)])
    from bikesim.cli.common import course_start
    cfg = config.load(sets=course_start(course))
    model = Model()
    rows = []
    for samples in (4, 0):
        eng = Engine(model, cfg, ZeroSource(50.0, 0.2, 0.2))
        renderer = Renderer(ctx, model.params, size, samples)
        renderer.set_course(course)
        cam, hud = Camera(model.params), Hud()
        physics, render = [], []
        for k in range(frames + 5):
            t0 = time.perf_counter()
            eng.advance(17)
            t1 = time.perf_counter()
            y = eng.state.vector
            _, out, _, _ = model.evaluate(eng.state)
            hud.record(eng.t, y[core.LEAN], y[core.STEER])
            info = dict(steer_mode="torque", speed_mode="free", t=eng.t,
                        time_scale=1.0, fps=60.0, warnings=[], camera="chase",
                        assist="balance")
            if course is not None:            # as the app shows a course
                info.update(course_lines=[f"{course.name}: cones 0", f"time {eng.t:.1f} s"],
                            minimap=(course, y[core.X], y[core.Y], y[core.YAW]))
            renderer.render(y, cam, target, hud=hud.overlays(y, out, info, size))
            ctx.finish()
            t2 = time.perf_counter()
            if k >= 5:
                physics.append(t1 - t0)
                render.append(t2 - t1)
        rows.append((renderer.samples, statistics.median(physics) * 1e3,
                     statistics.median(render) * 1e3))
    return ctx.info["GL_RENDERER"], rows


def numba_threads() -> int:
    import numba
    return numba.get_num_threads()


def gym_benchmark(sizes=(1, 64, 1024), repeats=3, integrators=("ab4", "rk4")):
    """Environment steps per second of the vector environments (control at
    100 Hz, physics at 1 kHz, zero actions, autoreset on), best of repeats:
    rows (env id, N, integrator, steps/s)."""
    import gymnasium as gym

    import bikesim.gym  # noqa: F401  (registers the environments)
    rows = []
    for env_id in ("bikesim/Balance-v0", "bikesim/PathFollow-v0"):
        for integrator in integrators:
            for n in sizes:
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
                rows.append((env_id, n, integrator, n * steps / best))
                envs.close()
    return rows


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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0,
                    help="simulated seconds per repeat (default 20)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--course", metavar="NAME", help="with --render: on a course "
                    "(its road, cones and scenery drawn)")
    ap.add_argument("--render", action="store_true",
                    help="also the 3D scene's frame time at 1280x720")
    ap.add_argument("--ride", action="store_true",
                    help="also time a 60 s headless ride through the engine "
                    "with logging")
    ap.add_argument("--accuracy", action="store_true",
                    help="only the work-precision table: error against the model's own "
                         "tight solution and wall time, for rk4 and ab4 at 0.25 to 5 ms")
    ap.add_argument("--batch", action="store_true",
                    help="also simulate_batch: bicycle-steps per second for N = 1, 64, "
                    "1024 on all cores and on one")
    ap.add_argument("--ops", action="store_true",
                    help="only the arithmetic operations one RHS evaluates, counted in the source")
    ap.add_argument("--gym", action="store_true",
                    help="only the Gymnasium vector environments' steps per second "
                    "for N = 1, 64, 1024 (ab4 and rk4)")
    ap.add_argument("--sweep", action="store_true",
                    help="only the sweeps: 10,000 bicycles' linear stability and 1,000 "
                    "ten-second rides, serial and on 2 workers (processes, Dask)")
    ap.add_argument("--soak", type=float, metavar="SECONDS",
                    help="only ride the figure eight with the path rider and a CSV "
                    "log this long (simulated s), reporting memory as it goes")
    args = ap.parse_args(argv)
    if args.accuracy:
        print("work and precision over a 10 s perturbed ride at 5 m/s (reference: rk4 "
              "at 0.05 ms; errors sampled every 10 ms):")
        print(f"  {'integrator':10s} {'step ms':>8s} {'lean/steer/yaw rad':>19s} "
              f"{'position m':>11s} {'wall s':>8s} {'x real time':>11s}")
        for integrator, ms, angle, pos, wall, stopped in accuracy_table(repeats=args.repeats):
            line = (f"  {integrator:10s} {ms:8.2f} {angle:19.2e} {pos:11.2e} {wall:8.4f} "
                    f"{10.0 / wall:11.0f}")
            if stopped:
                line += f"  (stopped at {stopped[0]:.3f} s: {stopped[1]})"
            print(line)
        print("  (ab4 restarts its history, with rk4 steps, whenever an input changes)")
        return 0
    if args.ops:
        print("arithmetic operations (+ - * / and negation) in the source, per call:")
        for what, ops in rhs_operations():
            print(f"  {ops:6d}  {what}")
        return 0
    if args.gym:
        print("Gymnasium vector environments: env steps/s (control 100 Hz, physics 1 kHz, "
              f"best of {args.repeats}, {numba_threads()} threads):")
        for env_id, n, integrator, rate in gym_benchmark(repeats=args.repeats):
            print(f"  {env_id:24s} {integrator} N = {n:4d}: {rate:10,.0f}")
        return 0
    if args.sweep:
        print("sweeps (wall time from start to the results written, workers included):")
        for task, count, backend, workers, seconds in sweep_benchmark():
            print(f"  {task:6s} {count:6,d} bicycles, {backend:9s} {workers} worker"
                  f"{'s' if workers > 1 else ' '}: {seconds:7.1f} s "
                  f"({count / seconds:8,.0f} bicycles/s)", flush=True)
        return 0
    if args.soak:
        print(f"soak: {args.soak:g} s on the figure eight, path rider, CSV log at 100 Hz")
        rows = soak(args.soak)
        if len(rows) > 1:
            print(f"memory from the first report to the last: RSS "
                  f"{rows[-1][2] - rows[0][2]:+.1f} MB, Python heap "
                  f"{rows[-1][3] - rows[0][3]:+.2f} MB")
        return 0
    t0 = time.perf_counter()
    Model()
    print(f"model ready in {time.perf_counter() - t0:.2f} s "
          "(compiles once, then numba's cache)")
    rows, rhs_cost = run(args.seconds, repeats=args.repeats)
    sampled, _ = run(args.seconds, repeats=args.repeats, output_every=10)
    print(f"{args.seconds:g} s rides at 1 kHz, best of {args.repeats}:")
    for (name, us, factor), (_, us10, factor10) in zip(rows, sampled):
        print(f"  {name}: {us:6.3f} us/step  {factor:7.0f} x real time; with the "
              f"outputs at 100 Hz {us10:6.3f} us/step  {factor10:6.0f} x")
    print(f"  one RHS evaluation: {rhs_cost[False]:.3f} us "
          f"(the outputs, contact forces, torques, energy: {rhs_cost[True]:.3f} us)")
    if args.batch:
        print("simulate_batch, RK4 at 1 kHz, each bicycle its own parameters:")
        for n_bikes, fast, one, threads in batch_benchmark(repeats=args.repeats):
            print(f"  N = {n_bikes:4d}: {fast / 1e6:5.2f} M bicycle-steps/s on {threads} "
                  f"threads, {one / 1e6:5.2f} M on one ({fast / one:.2f}x)")
    if args.render:
        course = None
        if args.course:
            from bikesim.world.course import CourseError, load
            try:
                course = load(args.course)
            except CourseError as e:
                print(f"bikesim: {e}", file=sys.stderr)
                return 2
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
    if args.ride:
        print("headless 60 s ride at 1 kHz, CSV log at 100 Hz, events on:")
        for name in ("rk4", "ab4"):
            ride, bare = ride_benchmark(name, repeats=args.repeats)
            print(f"  {name}: {ride:.3f} s ({60 / ride:.0f}x real time); "
                  f"bare steps {bare:.3f} s ({60 / bare:.0f}x): loop and "
                  f"logging {ride - bare:.3f} s = {(ride - bare) / bare:.0%} "
                  "of the physics")
        rows = rider_benchmark(repeats=args.repeats)
        base = rows[0][1]
        print("a rider in the loop (60 s headless, rk4, no log): " + ", ".join(
            f"{name} {t:.3f} s" + (f" ({(t - base) / base:+.1%})" if t is not base else "")
            for name, t in rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
