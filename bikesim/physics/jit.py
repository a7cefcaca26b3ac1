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

import time

import numpy as np

from bikesim import jitcache
from bikesim.physics import core
from bikesim.physics.parameters import ModelParameters


def _sample():
    """Arguments of the types the program uses (the parameter array is
    read-only, which is part of numba's signature)."""
    par = ModelParameters().as_array()
    work = core.make_work()
    y = np.zeros(core.N_STATE)
    y[core.REAR_WHEEL_RATE] = 10.0
    u = np.zeros(core.N_INPUT)
    inputs = np.zeros((1, core.N_INPUT))
    states = np.zeros((2, core.N_STATE))
    outs = np.zeros((1, core.N_OUT))
    return par, work, y, u, inputs, states, outs


_EXTRA = []      # entry points of the layers above (the rider's loop)


def register(name, dispatcher, call) -> None:
    """Add a compiled entry point of a layer above the physics to the
    compile step: call() compiles it with the argument types it is used
    with."""
    if all(d is not dispatcher for _, d, _ in _EXTRA):
        _EXTRA.append((name, dispatcher, call))


def sample_arguments():
    """(par, work, y, u, inputs, states, outs): arguments of the types the
    stepping loops are called with, for registered entry points."""
    return _sample()


# (what a person would call it, the dispatcher, how to call it): the
# functions a run calls from Python. core.step and core.rhs_of_trig are
# inlined (numba's inline="always") into the stepping loops, which compile
# them as part of themselves; compiled on their own as well, they cost a
# first headless ride about 5 s more (58 against 63 s, the means of four
# cold runs each, alternated) and no run calls them (core.rhs and
# core.step from Python: benchmarks and tests, which compile them when
# first called)
def _entry_points():
    par, work, y, u, inputs, states, outs = _sample()
    dy, out, heights = np.zeros(core.N_STATE), np.zeros(core.N_OUT), np.zeros(2)
    return (
        ("contact constraints", core.project, lambda: core.project(y, par, work)),
        ("outputs", core.full_rhs,
         lambda: core.full_rhs(y, u, par, dy, out, True, work)),
        ("stepping loop", core.simulate,
         lambda: core.simulate(y, inputs, par, 1e-3, states, outs, work, core.RK4, 1, 0)),
        ("outputs of a state", core.outputs, lambda: core.outputs(y, u, par, out, work)),
        ("ground check", core.lowest_heights,
         lambda: core.lowest_heights(states, par, heights)),
        ("history reset", core.reset_history, lambda: core.reset_history(work)),
        ("front contacts", core.front_contacts,
         lambda: core.front_contacts(states, par, np.zeros((len(states), 2)))),
    ) + tuple(_EXTRA)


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
    entries = _entry_points()
    cached = [name for name, d, _ in entries if _cached(d)]
    return {"cached": cached, "total": len(entries), "folder": cache_folder(),
            "fallback": jitcache.reason}


_done = False


def prepare(say=None) -> float:
    """Load the compiled model, compiling what the cache lacks. ``say(text,
    end)`` shows progress (nothing is said when everything is cached).
    Returns the seconds spent compiling (0 when it all came from the
    cache). Does the work once per process."""
    global _done
    if _done:
        return 0.0
    entries = _entry_points()
    missing = [e for e in entries if not _cached(e[1])]
    if not missing:
        for _, _, call in entries:
            call()
        _done = True
        return 0.0
    t0 = time.perf_counter()
    if say:
        where = cache_folder()
        say(f"compiling the model, once (a minute or two; cached in {where}"
            + (f" because {jitcache.reason}" if jitcache.reason else "") + "):", " ")
    for k, (name, _, call) in enumerate(entries, start=1):
        t = time.perf_counter()
        call()
        if say and (name, _, call) in missing:
            say(f"{name} {time.perf_counter() - t:.1f} s,", " ")
    seconds = time.perf_counter() - t0
    if say:
        say(f"done in {seconds:.1f} s", "\n")
    _done = True
    return seconds
