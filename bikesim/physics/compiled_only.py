"""Compiled functions that only compiled code calls: no Python entry point.

numba builds two wrappers around every function it compiles: one through
which Python calls it (unboxing each argument into machine types) and one
for calls through a function pointer. Each is code to type, optimise,
emit and cache, and the Python one grows with the arguments: for a function
that takes the Work tuple (37 arrays) the two cost about 0.3 s of a cold
compile, against 0.09 s for the function itself when it is small (numba
0.68, measured on a 2-core machine). Functions that only other compiled
functions call need neither: ``compiled_only`` compiles them without
(numba's ``no_cpython_wrapper`` and ``no_cfunc_wrapper``), cached as the
rest of the hot path.

Called from Python such a function would crash the interpreter (numba
jumps to the wrapper that is not there), so its dispatcher's class is
swapped for one whose call raises a TypeError that says what to do instead;
``compile_for(*args)`` compiles it (or loads it from the cache) for the
types of args, which is how the compile step (``jit``) prepares them.
"""

from __future__ import annotations

from numba import njit, typeof
from numba.core.registry import CPUDispatcher

from bikesim.physics.layout import HOT

FLAGS = dict(HOT, no_cpython_wrapper=True, no_cfunc_wrapper=True)


class CompiledOnlyDispatcher(CPUDispatcher):
    """A numba dispatcher whose function has no Python entry point."""

    def __call__(self, *args, **kwargs):
        raise TypeError(f"{self.py_func.__module__}.{self.py_func.__qualname__} is compiled "
                        "without a Python entry point: call it from compiled code "
                        "(compile_for(*args) compiles it for those arguments' types)")

    def compile_for(self, *args):
        """Compile (or load from the cache) for the types of args."""
        return compile_for(self, *args)


def compile_for(dispatcher, *args):
    """Compile (or load from the cache) any numba dispatcher for the types
    of args, without calling it."""
    return dispatcher.compile(tuple(typeof(a) for a in args))


def compiled_only(fn=None, **options):
    """``@njit(**HOT)`` without the Python and function-pointer wrappers
    (options add to or override FLAGS, e.g. ``inline``)."""
    def wrap(f):
        dispatcher = njit(**dict(FLAGS, **options))(f)
        if isinstance(dispatcher, CPUDispatcher):   # not under NUMBA_DISABLE_JIT:
            dispatcher.__class__ = CompiledOnlyDispatcher   # there f stays Python
        return dispatcher
    return wrap(fn) if fn is not None else wrap
