"""The compile step side by side (physics.jit_parallel): pieces compiled in
worker processes land in numba's cache, where this process loads them
without compiling; a piece waits for the pieces it needs; a worker that
fails or dies leaves its piece to the caller. Small stand-in pieces, so
that no test compiles the model."""

import sys
import textwrap

import pytest

from bikesim.errors import InputError
from bikesim.physics import jit, jit_parallel

PIECES = '''
import os
from numba import njit
from bikesim.physics import jit

@njit(cache=True)
def first(x):
    return x + 1.0

@njit(cache=True)
def second(x):
    return first(x) * 2.0

@njit(cache=True)
def broken(x):
    return x - 1.0

@njit(cache=True)
def lost(x):
    return x * 3.0

@njit(cache=True)
def slow(x):
    return first(x) - 2.0

def _slowly():
    import time
    time.sleep(1.0)
    return slow(1.0)

def _fail():
    raise RuntimeError("a piece that cannot compile")

def _die():
    os._exit(3)

@njit(cache=True)
def tidy(x):
    return x

def _without_the_collector():
    import gc
    if gc.isenabled():
        raise RuntimeError("the garbage collector runs in the worker")
    return tidy(1.0)

def register_compile():
    jit.register("first", first, lambda: first(1.0), needs=())
    jit.register("second", second, lambda: second(1.0), needs=("first",))
    jit.register("broken", broken, _fail, needs=())
    jit.register("lost", lost, _die, needs=("broken",))
    jit.register("slow", slow, _slowly, needs=("first",))
    jit.register("tidy", tidy, _without_the_collector, needs=())
'''


@pytest.fixture
def pieces(tmp_path, monkeypatch):
    """The stand-in pieces registered from a module of their own (which the
    workers import), with the core's pieces counted as cached."""
    name = f"bikesim_test_pieces_{tmp_path.name.replace('-', '_')}"
    (tmp_path / f"{name}.py").write_text(textwrap.dedent(PIECES))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    monkeypatch.setattr(jit, "_EXTRA", [])
    module = __import__(name)
    module.register_compile()
    yield module, list(jit._EXTRA)
    sys.modules.pop(name, None)


def test_pieces_compiled_side_by_side_are_loaded_from_the_cache(pieces):
    module, extra = pieces
    first, second, broken, lost, slow, tidy = extra
    said = []
    left = jit_parallel.compile_side_by_side([first, second, broken, lost], 2,
                                             lambda name, s: said.append(name))
    # the failed piece and the one whose worker died are the caller's
    assert [e.name for e in left] == ["broken", "lost"]
    assert sorted(said) == ["first", "second"]
    assert said.index("first") < said.index("second")     # second needs first
    for e in (first, second):
        assert jit.cached(e), e.name
    assert not jit.cached(broken)
    hits = sum(module.second.stats.cache_hits.values())
    assert module.second(1.0) == 4.0
    assert sum(module.second.stats.cache_hits.values()) == hits + 1    # loaded, not compiled


def test_the_caller_loads_a_compiled_piece_while_a_process_waits(pieces):
    module, (first, second, broken, lost, slow, _) = pieces
    loaded, said = [], []
    left = jit_parallel.compile_side_by_side(
        [first, slow], 2, lambda name, s: said.append(name), load=loaded.append)
    assert left == [] and said == ["first", "slow"]
    # slow needs first and takes a second: one process has nothing to do
    # meanwhile, and the caller loads first then, not after the step
    assert loaded[:1] == [first]


def test_a_piece_waits_for_the_pieces_it_needs(pieces):
    module, (first, second, broken, lost, slow, _) = pieces
    done = set()
    assert jit_parallel._ready([second, lost, first], done, {"first", "broken"}) == [first]
    done.add("first")
    assert jit_parallel._ready([second, lost], done, {"first", "broken"}) == [second]
    # a need no piece of the step provides does not hold a piece back
    assert jit_parallel._ready([lost], done, {"first"}) == [lost]


def test_the_costliest_ready_piece_starts_first():
    a = jit.Entry("history reset", (), None)
    b = jit.Entry("stepping parts", (), None)
    c = jit.Entry("outputs", (), None)
    assert [e.name for e in jit_parallel._ready([a, c, b], set(), set())] == [
        "stepping parts", "outputs", "history reset"]


def test_a_worker_compiles_without_the_garbage_collector(pieces):
    """A worker's garbage goes when it ends: its collector's passes over
    numba's objects (a sixth of a compile) are not run."""
    module, extra = pieces
    tidy = extra[-1]
    assert jit_parallel.compile_side_by_side([tidy], 1) == []
    assert jit.cached(tidy)


def test_how_many_processes(monkeypatch):
    monkeypatch.delenv(jit_parallel.ENV, raising=False)
    monkeypatch.setattr(jit_parallel.os, "cpu_count", lambda: 16)
    assert jit_parallel.processes(None, 10) == jit_parallel.MAX_PROCESSES
    assert jit_parallel.processes(None, 2) == 2          # no more than the pieces
    monkeypatch.setattr(jit_parallel.os, "cpu_count", lambda: None)
    assert jit_parallel.processes(None, 10) == 1
    monkeypatch.setenv(jit_parallel.ENV, "3")
    assert jit_parallel.processes(None, 10) == 3
    assert jit_parallel.processes(1, 10) == 1            # asked wins
    monkeypatch.setenv(jit_parallel.ENV, "two")
    with pytest.raises(InputError, match="BIKESIM_COMPILE_PROCESSES='two': expected a whole"):
        jit_parallel.processes(None, 10)


def test_a_worker_that_cannot_start_leaves_every_piece(pieces, monkeypatch):
    module, extra = pieces

    def no_process(*a, **k):
        raise OSError("no processes here")
    monkeypatch.setattr(jit_parallel.subprocess, "Popen", no_process)
    assert jit_parallel.compile_side_by_side(extra, 2) == extra


def test_the_estimate_follows_the_schedule():
    outputs = jit.Entry("outputs", (), None)
    parts = jit.Entry("stepping parts", (), None)
    loop = jit.Entry("stepping loop", (), None, jit.CORE_NEEDS)
    cost = jit_parallel.COST
    one = jit_parallel.estimate([outputs, parts, loop], 1)
    assert one == pytest.approx(cost["outputs"] + cost["stepping parts"] + cost["stepping loop"])
    # side by side the loop waits for the longer of the two it needs
    two = jit_parallel.estimate([outputs, parts, loop], 2)
    assert two == pytest.approx(max(cost["outputs"], cost["stepping parts"])
                                + cost["stepping loop"])


def test_a_piece_that_calls_prepare_does_not_start_it_again(monkeypatch):
    """(an environment's task calls prepare, and the environments' piece
    constructs tasks)"""
    from numba import njit

    @njit
    def piece(x):
        return x

    nested = []
    monkeypatch.setattr(jit, "_EXTRA", [])
    monkeypatch.setattr(jit, "_prepared", set())
    jit.register("nested", piece, lambda: nested.append(jit.prepare(processes=1)), needs=())
    jit.prepare(processes=1)
    assert nested == [0.0]
    assert "nested" in jit._prepared and not jit._running
    assert jit.prepare(processes=1) == 0.0 and nested == [0.0]     # once: nothing new


def test_prepare_ticks_its_progress_side_by_side(pieces, monkeypatch):
    module, (first, second, broken, lost, slow, _) = pieces
    monkeypatch.setattr(jit, "_EXTRA", [first, second])
    monkeypatch.setattr(jit, "_prepared", set())
    monkeypatch.setattr(jit_parallel, "TICK", 0.01)
    ticks = []
    jit.prepare(processes=2, tick=lambda done, total: ticks.append((done, total)))
    assert ticks[0] == (0, 2) and ticks[-1] == (2, 2)
    assert [d for d, _ in ticks] == sorted(d for d, _ in ticks)     # never backwards
