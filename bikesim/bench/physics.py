"""Benchmarks of the physics layer: microseconds per step and the
real-time factor for each integrator, one right-hand side's cost, the
work-precision table and many bicycles per call (simulate_batch)."""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from bikesim.bench.timing import best, best_interleaved
from bikesim.physics import core
from bikesim.physics.model import STATUS_TEXT, Inputs, Model

NEVER = 10 ** 9     # output_every: no outputs (the state only)


@njit(**core.HOT)
def _rhs_loop(n, y, u, par, dy, out, want_out, work):
    trig, wi, loads, red = work.trig, work.wi, work.loads, work.red
    for _ in range(n):
        if want_out:
            core.outputs(y, u, par, out, work)
        else:
            core.rhs(y, u, par, dy, trig, wi, loads, red)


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
        t = best(ride, repeats)
        rows.append((name, t / n * 1e6, dt / (t / n)))
    model = Model()
    st = model.state(speed=5.0, lean=0.1, steer=0.05, lean_rate=0.2)
    y, u = st.vector.copy(), Inputs().as_array()
    dy, out, work = np.zeros(core.N_STATE), np.zeros(core.N_OUT), core.new_work()
    core.project(y, model.par, work)
    m = 200_000
    rhs_cost = {}
    for want_out in (False, True):
        _rhs_loop(10, y, u, model.par, dy, out, want_out, work)
        t = best(lambda: _rhs_loop(m, y, u, model.par, dy, out, want_out,
                                    work), repeats)
        rhs_cost[want_out] = t / m * 1e6
    return rows, rhs_cost


def road_parameters():
    """Road resistances (drag 0.5 m^2, crosswind area 1 m^2, Crr 0.004 on
    both tyres; the resistance benchmark's and bench.terrain's) and the
    pedalling power that holds about 5 m/s against them on the level."""
    from bikesim.physics.parameters import ModelParameters
    from bikesim.physics.resistance import Resistance, static_normal_forces
    on = ModelParameters(resistance=Resistance(CdA=0.5, CdA_side=1.0, Crr_front=0.004,
                                               Crr_rear=0.004))
    r = on.resistance
    rolling = sum(crr * load for crr, load in zip(
        (r.Crr_rear, r.Crr_front), static_normal_forces(on.bicycle)))
    power = 5.0 * (0.5 * on.air_density * r.CdA * 25.0 + rolling) / r.drivetrain_efficiency
    return on, power


def resistance_benchmark(seconds=20.0, dt=1e-3, repeats=5, integrator="rk4"):
    """Microseconds per step (CPU time: the rides share the machine with
    whatever else runs) of the same ride, straight at 5 m/s after a lean-rate
    kick (self-stable), with the resistances off, on (drag, rolling
    resistance, and the pedalling power that holds 5 m/s against them) and
    on in a 3 m/s quartering wind; the three alternate within each repeat,
    side by side. Returns {"off": us, "on": us, "wind": us}."""
    from bikesim.physics.parameters import ModelParameters
    n = int(round(seconds / dt))
    on, power = road_parameters()
    cases = {"off": (ModelParameters(), Inputs()),
             "on": (on, Inputs(drive_power=power)),
             "wind": (on, Inputs(drive_power=power, wind_speed=3.0, wind_direction=2.0))}
    rides = {}
    for name, (params, u) in cases.items():
        model = Model(params, integrator=integrator)
        inputs = np.tile(u.as_array(), (n, 1))
        model.simulate(model.state(speed=5.0, lean_rate=0.3), inputs[:10], dt, n + 1)
        rides[name] = (model, inputs)
    fastest = {name: float("inf") for name in cases}
    for _ in range(repeats):
        for name, (model, inputs) in rides.items():
            t = time.process_time()
            _, _, done = model.simulate(model.state(speed=5.0, lean_rate=0.3), inputs, dt,
                                        n + 1)
            fastest[name] = min(fastest[name], time.process_time() - t)
            if done < n:
                raise RuntimeError(f"the {name} ride stopped after {done * dt:g} s")
    return {name: t / n * 1e6 for name, t in fastest.items()}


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
        fastest, states = float("inf"), None
        for _ in range(repeats):
            st = state.copy()
            t0 = time.perf_counter()
            states, outs, done = model.simulate(st, u, dt, n + 1)
            fastest = min(fastest, time.perf_counter() - t0)
        stopped = None
        if done < n:
            stopped = (done * dt, STATUS_TEXT.get(int(outs[done, core.OUT_STATUS]),
                                                  "stopped"))
        return states[: done + 1: every], fastest, stopped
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


def batch_benchmark(sizes=(1, 64, 1024), bike_steps=1_000_000, repeats=3):
    """Bicycle-steps per second of simulate_batch (RK4, 1 kHz, each bicycle
    its own parameters and push) for each N: vectorised (blocks of 8, the
    default) on all cores and on one thread, and the scalar path on one
    thread; and the single-bicycle RK4 step rate (Model.simulate, state
    only) of the same run. Rows (N, vectorised all threads, vectorised one
    thread, scalar one thread, single steps/s, threads)."""
    import dataclasses

    import numba

    from bikesim.physics.batch import simulate_batch
    from bikesim.physics.parameters import Bicycle, ModelParameters
    rows = []
    threads = numba.config.NUMBA_NUM_THREADS
    single = Model()
    s0 = single.state(speed=4.0, lean_rate=0.2)
    # as long a run as a batch's (about half a second): the best of a few
    # short runs finds a quiet moment more often than the best of long
    # ones, which would flatter the single bicycle
    single_u = np.zeros((300_000, core.N_INPUT))
    single.simulate(s0.copy(), single_u[:10], 1e-3, output_every=NEVER)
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
        for vec in (True, False):
            simulate_batch(y0.copy(), u, pars, 1e-3, 10, vectorised=vec)
        def batch(t, vec):
            def run():
                numba.set_num_threads(t)
                simulate_batch(y0.copy(), u, pars, 1e-3, steps, vectorised=vec)
            return run
        kinds = ((threads, True), (1, True), (1, False))
        # in turn within each repeat, the single bicycle's too: the ratio
        # of a block's rate to one bicycle's is then of runs a moment apart
        walls = best_interleaved(
            [batch(t, vec) for t, vec in kinds]
            + [lambda: single.simulate(s0.copy(), single_u, 1e-3, output_every=NEVER)],
            repeats)
        numba.set_num_threads(threads)
        per = {kind: n_bikes * steps / wall for kind, wall in zip(kinds, walls)}
        rows.append((n_bikes, per[threads, True], per[1, True], per[1, False],
                     len(single_u) / walls[-1], threads))
    return rows


def numba_threads() -> int:
    import numba
    return numba.get_num_threads()
