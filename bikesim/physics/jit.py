"""Compiling the model as a step of its own.

numba compiles the model's functions on first use (up to a minute, once) and
caches them; later runs load them in a fraction of a second. ``prepare()``
does that work up front, entry point by entry point, so that a command can
say once that it compiles, show how far it has got, and start its clocks
(real-time factor, ETA) only afterwards. ``cache_report()`` tells what is in
the cache without compiling anything. Where the cache lives:
``bikesim.jitcache``.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from bikesim import jitcache
from bikesim.physics import core
from bikesim.physics.parameters import ModelParameters


def _sample():
    """Arguments of the types the program uses (the parameter array is
    read-only, which is part of numba's signature)."""
    par = ModelParameters().as_array()
    work = core.new_work()
    y = np.zeros(core.N_STATE)
    y[core.REAR_WHEEL_RATE] = 10.0
    u = np.zeros(core.N_INPUT)
    inputs = np.zeros((1, core.N_INPUT))
    states = np.zeros((2, core.N_STATE))
    outs = np.zeros((1, core.N_OUT))
    return par, work, y, u, inputs, states, outs


_EXTRA = []      # entry points of the layers above (the rider's loop)

# what the layers above need compiled first, by default: their loops call
# the core's step, so they type its parts and its outputs
CORE_NEEDS = ("outputs", "stepping parts")


@dataclasses.dataclass(frozen=True)
class Entry:
    """One piece of the compile step: what a person would call it, the
    dispatchers it compiles (cached when all of them are), how to call it
    (with the argument types it is used with), and the pieces whose
    compiled code it calls (compiled first: jit_parallel compiles the
    pieces whose needs are met side by side, in processes of their own)."""
    name: str
    dispatchers: tuple
    call: object
    needs: tuple = ()


def register(name, dispatcher, call, needs=CORE_NEEDS) -> None:
    """Add a compiled entry point of a layer above the physics to the
    compile step: call() compiles it with the argument types it is used
    with; needs: the entries it calls into (Entry)."""
    if all(e.dispatchers[0] is not dispatcher for e in _EXTRA):
        _EXTRA.append(Entry(name, (dispatcher,), call, tuple(needs)))


def sample_arguments():
    """(par, work, y, u, inputs, states, outs): arguments of the types the
    stepping loops are called with, for registered entry points."""
    return _sample()


def _stepping_parts(y, u, par, work, out):
    """The step's parts that are functions of their own (core.step inlines
    the rest), for the types core.simulate calls them with: the stepping
    loop and the rider's loop then only type themselves and load these.
    (Compiled, not called: they have no Python entry, compiled_only.)"""
    core.apply_rheonomic(y, u, par)
    core._make_consistent.compile_for(y, u, par, out, work)
    core._stages.compile_for(y, u, par, 1e-3, core.RK4, work.stages, work.y_stage,
                             work.trig_start, work.trig, work.wi, work.loads, work.red,
                             work.history, work.ab4_rates, work.ab4_inputs)
    core._ab4_remember.compile_for(work)
    core._all_finite.compile_for(y)
    core._finish.compile_for(y, par, work)


def _outputs_parts(y, u, par, work, out):
    """full_rhs's callees, for the types it calls them with: a piece of
    their own, so that they compile beside the stepping parts and the
    outputs' piece then only types full_rhs and links them."""
    from bikesim.physics import full_equations as fe
    from bikesim.physics.compiled_only import compile_for
    fe._partition.compile_for(y, par, work)
    compile_for(fe.eom, work.trig, work.w, work.eom_loads, par, work.M, work.F, work.gamma)
    compile_for(fe.vertical_row, work.trig, work.w, work.eom_loads, par, work.vrow)
    fe._reduce.compile_for(par, work)
    fe._couple_rolling.compile_for(u, par, work)
    fe._accelerations.compile_for(u, par, work.M4, work.F4, work.acc, work.fidx, work.sol,
                                  work.A)
    fe._outputs.compile_for(u, par, work, out)


# the functions a run calls from Python. core.step is inlined (numba's
# inline="always") into the stepping loops, which compile it as part of
# themselves; the right-hand side is not: core._stages holds it, once, in a
# loop over the stages (with three copies in RK4's stages and one more in
# every stepping loop, a first headless ride compiled 4 to 6 s longer; its
# warm RK4 step measured from as fast to a third slower, over two sittings).
# "stepping parts" are the stepping loop's own
# callees, a piece of their own so that they compile beside "outputs"
def entries() -> tuple:
    """The compile step's pieces (Entry), the core's then those
    registered by the layers above, in the order they compile one by one."""
    from bikesim.physics import full_equations as fe
    par, work, y, u, inputs, states, outs = _sample()
    dy, out, heights = np.zeros(core.N_STATE), np.zeros(core.N_OUT), np.zeros(2)
    return (
        Entry("contact constraints", (core.project,), lambda: core.project(y, par, work)),
        Entry("outputs' parts", (fe._partition, fe.eom, fe._couple_rolling, fe._outputs),
              lambda: _outputs_parts(y, u, par, work, out)),
        Entry("outputs", (core.full_rhs,),
              lambda: core.full_rhs(y, u, par, dy, out, True, work), ("outputs' parts",)),
        Entry("stepping parts", (core._make_consistent, core._stages, core._finish),
              lambda: _stepping_parts(y, u, par, work, out)),
        Entry("stepping loop", (core.simulate,),
              lambda: core.simulate(y, inputs, par, 1e-3, states, outs, work, core.RK4, 1, 0),
              CORE_NEEDS),
        Entry("outputs of a state", (core.configuration, core.contact),
              lambda: core.outputs_from_python(y, u, par, out, work), ("outputs",)),
        # the compiled scratch maker, which the batch's, the environments'
        # and the terrain's loops call (Python calls core.new_work)
        Entry("scratch", (core.make_work,), core.make_work),
        Entry("ground check", (core.lowest_heights,),
              lambda: core.lowest_heights(states, par, heights)),
        Entry("history reset", (core.reset_history,), lambda: core.reset_history(work)),
        Entry("front contacts", (core.front_contacts,),
              lambda: core.front_contacts(states, par, np.zeros((len(states), 2)))),
    ) + tuple(_EXTRA)


def cached(entry) -> bool:
    """Are current compiled versions of all of entry's functions in numba's
    cache?"""
    return all(_cached(d) for d in entry.dispatchers)


def _cached(dispatcher) -> bool:
    """Is a current compiled version of this function in numba's cache?"""
    try:
        return bool(dispatcher._cache._cache_file._load_index())
    except Exception:          # numba internals moved: say "not cached"
        return False


def cache_folder() -> str:
    try:
        return core.simulate.stats.cache_path
    except Exception:
        return "(unknown)"


def cache_report() -> dict:
    """What the cache holds, without compiling: entry points cached and
    current, their total, the folder, and the fallback's reason if any."""
    pieces = entries()
    return {"cached": [e.name for e in pieces if cached(e)], "total": len(pieces),
            "folder": cache_folder(), "fallback": jitcache.reason}


_done = False           # True: no compile step in this process (a worker's)
_running = False
_prepared = set()       # the pieces a prepare() of this process has loaded


def prepare(say=None, processes=None, tick=None) -> float:
    """Load the compiled model, compiling what the cache lacks. ``say(text,
    end)`` shows progress (nothing is said when everything is cached).
    processes: how many compile side by side (jit_parallel; None: as many
    as the machine has cores, up to jit_parallel.MAX_PROCESSES, or
    BIKESIM_COMPILE_PROCESSES; 1: all in this process). ``tick(done,
    total)``: the pieces compiled so far, called while it compiles (about
    ten times a second side by side, between pieces in one process): a
    window's progress (render.splash). Returns the seconds
    spent compiling (0 when it all came from the cache). Does the work once
    per process, and again only for pieces registered since."""
    global _running
    if _done or _running:       # (a piece's call may construct what calls prepare)
        return 0.0
    if _prepared and all(e.name in _prepared for e in entries()):
        return 0.0
    _running = True
    try:
        return _prepare(say, processes, tick)
    finally:
        _running = False


def _prepare(say, processes, tick):
    from bikesim.physics import jit_parallel
    pieces = [e for e in entries() if e.name not in _prepared]
    missing = [e for e in pieces if not cached(e)]
    _prepared.update(e.name for e in pieces)
    if not missing:
        for e in pieces:
            e.call()
        return 0.0
    t0 = time.perf_counter()
    n = jit_parallel.processes(processes, len(missing))
    if say:
        where = cache_folder()
        side = f", {n} processes side by side" if n > 1 else ""
        est = jit_parallel.estimate(missing, n)
        say(f"compiling the model, once (about {est:.0f} s on a 2-core machine{side}; "
            f"cached in {where}"
            + (f" because {jitcache.reason}" if jitcache.reason else "") + "):", " ")

    finished = []

    def done(name, seconds):
        finished.append(name)
        if say:
            say(f"{name} {seconds:.1f} s,", " ")
        if tick:
            tick(len(finished), len(missing))
    if tick:
        tick(0, len(missing))
    loaded = []
    left = (jit_parallel.compile_side_by_side(missing, n, done, tick,
                                              lambda e: (e.call(), loaded.append(e)))
            if n > 1 else missing)
    for e in pieces:              # loads what the processes compiled
        if e in loaded:
            continue
        t = time.perf_counter()
        e.call()
        if e in left:
            done(e.name, time.perf_counter() - t)
    seconds = time.perf_counter() - t0
    if say:
        say(f"done in {seconds:.1f} s", "\n")
    return seconds
