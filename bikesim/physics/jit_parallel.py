"""The compile step on several cores: pieces of it compiled side by side,
each in a process of its own, into numba's cache.

numba compiles in one thread (its compiler holds a lock), and a first run
spends most of its wait there (the outputs' path and the stepping loop's
parts take some 20 s each on a 2-core machine). Pieces that do not call
each other (jit.Entry.needs) can be compiled at the same time by separate
processes: each writes its functions to numba's cache, where the process
that asked loads them in a fraction of a second (jit.prepare). A piece
starts as soon as the pieces it needs are in the cache, the costliest
first (COST), in as many processes as the machine has cores (up to
MAX_PROCESSES; BIKESIM_COMPILE_PROCESSES overrides). numba writes each
cache file under a temporary name and renames it, so processes that
compile a shared callee at the same time leave a whole file either way.

A process that fails or dies costs nothing but time: its piece is left
for the caller, which compiles it itself.

The workers: ``python -m bikesim.physics.jit_parallel MODULE...`` imports
the modules whose pieces were registered (calling their
``register_compile`` where they have one), then compiles the pieces named
on its standard input, one per line, answering each on its standard
output with ``TAG done NAME SECONDS`` or ``TAG failed NAME``.
"""

from __future__ import annotations

import gc
import importlib
import os
import pathlib
import queue
import subprocess
import sys
import threading
import time

from bikesim.errors import InputError

MAX_PROCESSES = 4
ENV = "BIKESIM_COMPILE_PROCESSES"
TAG = "bikesim-compile:"
TICK = 0.1                  # s between progress ticks
# seconds each piece took on a 2-core machine (cold cache, alone): the
# order in which ready pieces start, the longest first; others count 1
COST = {"terrain equations": 24.0, "outputs' parts": 7.0, "outputs": 2.5,
        "stepping parts": 6.5, "scratch": 1.0, "ground check": 0.7, "contact constraints": 0.3,
        "history reset": 0.3, "front contacts": 0.3, "outputs of a state": 0.1,
        "rider in the loop": 12.0, "steady turns": 4.0, "terrain contact and outputs": 9.0,
        "rider on terrain": 16.0,
        "terrain stepping loop": 13.0, "terrain's flat step": 4.0, "stepping loop": 3.0,
        "environments": 5.0, "environments on threads": 9.0, "environments on blocks": 37.0,
        "path preview": 1.5}


def processes(asked, pieces) -> int:
    """How many processes compile side by side: asked, else
    BIKESIM_COMPILE_PROCESSES, else the cores (at most MAX_PROCESSES), and
    never more than the pieces there are."""
    if asked is None:
        raw = os.environ.get(ENV, "").strip()
        if raw:
            try:
                asked = int(raw)
            except ValueError:
                raise InputError(f"{ENV}={raw!r}: expected a whole number of "
                                 "processes (1: compile in this process)") from None
        else:
            asked = min(os.cpu_count() or 1, MAX_PROCESSES)
    return max(1, min(int(asked), pieces))


def estimate(pieces, n) -> float:
    """The seconds pieces take in n processes at COST's pace: the greedy
    schedule compile_side_by_side follows (for the message before it)."""
    names = {e.name for e in pieces}
    pending, finished, free_at, running = list(pieces), set(), [0.0] * n, []
    now = 0.0
    while pending or running:
        for i in range(n):
            ready = _ready(pending, finished, names)
            if free_at[i] <= now and ready:
                pending.remove(ready[0])
                free_at[i] = now + COST.get(ready[0].name, 1.0)
                running.append((free_at[i], ready[0].name))
        if not running:
            break
        running.sort()
        now, name = running.pop(0)
        finished.add(name)
    return now


def _modules(pieces) -> list:
    """The modules whose pieces are registered (jit.register), in order."""
    from bikesim.physics import jit
    out = []
    for e in pieces:
        mod = e.dispatchers[0].py_func.__module__
        if e in jit._EXTRA and mod not in out:
            out.append(mod)
    return out


def _ready(pending, done, known):
    """The pending pieces whose needs are all done (needs no piece of this
    step provides count as met), the costliest first."""
    ready = [e for e in pending if all(n in done or n not in known for n in e.needs)]
    return sorted(ready, key=lambda e: -COST.get(e.name, 1.0))


def _start(modules):
    package_root = str(pathlib.Path(__file__).resolve().parents[2])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [package_root] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    env[ENV] = "1"          # a worker never starts workers of its own
    return subprocess.Popen([sys.executable, "-m", "bikesim.physics.jit_parallel", *modules],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, env=env)


def _read(index, proc, messages):
    for line in proc.stdout:
        if line.startswith(TAG):
            messages.put((index, line[len(TAG):].split()))
    messages.put((index, None))            # the process ended


def compile_side_by_side(pieces, n, done=None, tick=None, load=None) -> list:
    """Compile pieces (jit.Entry, in their order) into numba's cache in n
    worker processes, each piece once its needs are compiled; done(name,
    seconds) as each finishes; tick(done, total) about every TICK seconds
    while they compile (a window's progress); load(piece): the caller
    loads a compiled piece from the cache, called while a process waits
    for work (pieces whose needs are still compiling), so that the loads
    overlap the compile rather than follow it. Returns the pieces left to
    the caller (a worker failed or died on them, or their needs never
    came)."""
    from bikesim.physics import jit
    known = {e.name for e in jit.entries()}
    finished = known - {e.name for e in pieces}          # cached already
    pending = list(pieces)
    left = []
    unloaded = []                   # compiled, not yet loaded by the caller
    messages = queue.Queue()
    modules = _modules(pieces)
    try:
        workers = [_start(modules) for _ in range(n)]
    except OSError:
        return list(pieces)
    for i, w in enumerate(workers):
        threading.Thread(target=_read, args=(i, w, messages), daemon=True).start()
    busy = {}                       # worker index -> the piece it compiles
    alive = set(range(n))
    try:
        while pending or busy:
            for i in sorted(alive - set(busy)):
                ready = _ready(pending, finished, known)
                if not ready:
                    break
                piece = ready[0]
                pending.remove(piece)
                try:
                    workers[i].stdin.write(piece.name + "\n")
                    workers[i].stdin.flush()
                except OSError:
                    alive.discard(i)
                    left.append(piece)
                    continue
                busy[i] = piece
            if not busy:            # nothing runs and nothing can start
                left.extend(pending)
                break
            if load and unloaded and len(busy) < len(alive) and messages.empty():
                load(unloaded.pop(0))           # a core is free: load while it is
                continue
            try:
                i, words = messages.get(timeout=TICK)
            except queue.Empty:
                if tick:
                    tick(len(pieces) - len(pending) - len(busy) - len(left), len(pieces))
                continue
            if words is None:                        # the worker ended
                alive.discard(i)
                if i in busy:
                    left.append(busy.pop(i))
                continue
            piece = busy.pop(i, None)
            if piece is None:
                continue
            if words[0] == "done":
                finished.add(piece.name)
                unloaded.append(piece)
                if done:
                    done(piece.name, float(words[-1]))
            else:
                left.append(piece)
                finished.add(piece.name)    # the caller compiles it: its dependants may go
    except BaseException:           # Ctrl-C, the window closed: stop them now
        for w in workers:
            w.kill()
        raise
    finally:
        for w in workers:
            try:
                w.stdin.close()
            except OSError:
                pass
        for w in workers:
            try:
                w.wait(timeout=60)
            except subprocess.TimeoutExpired:
                w.kill()
    return [e for e in pieces if e in left]


def _worker(modules) -> int:
    # A worker lives for one compile step, and its garbage goes with it:
    # the collector's passes over the objects numba makes were a sixth of
    # its time (a cold headless ride: 22.5-27.2 s of CPU with them, 19.9-21.3
    # s without; a worker's peak memory 260 -> 340 MB, the terrain's 550 ->
    # 870 MB)
    gc.disable()
    from bikesim.physics import jit
    jit._done = True            # the caller's prepare: pieces call no prepare of their own
    for name in modules:
        mod = importlib.import_module(name)
        if hasattr(mod, "register_compile"):
            mod.register_compile()
    pieces = {e.name: e for e in jit.entries()}
    for line in sys.stdin:
        name = line.strip()
        if not name:
            continue
        t = time.perf_counter()
        try:
            pieces[name].call()
        except Exception:                   # the caller compiles it and says why
            print(f"{TAG} failed {name}", flush=True)
            continue
        print(f"{TAG} done {name} {time.perf_counter() - t:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(_worker(sys.argv[1:]))
