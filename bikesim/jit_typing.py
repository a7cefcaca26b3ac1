"""A memo for numba's typing of arithmetic on numbers, which halves the
compile of the generated equations.

numba types every operation of a function on its own: for ``a * b`` on two
float64 it tries each of ``operator.mul``'s templates in turn (numpy's
ufunc loops among them) until one matches, and lowering asks again for
every operation with a constant operand. The generated equations are
thousands of such operations on a handful of types, so most of their
compile (``reduced``: some 3.5 s, of which 0.4 s is LLVM's) went on
answering the same question. ``install()`` remembers the answer per
(function type, typing context's class, target, argument types) for the
operator module's functions on numbers and booleans only, where numba's
answer depends on nothing else; anything else, and any miss, goes to
numba as before, so the compiled code is the same (a test holds the
signatures equal to numba's own and the machine code's results bit for
bit).

A memo entry is used only while the function type still holds the
implementation key numba recorded with it (``_impl_keys``, which lowering
reads); ``BIKESIM_TYPING_MEMO=0`` turns the memo off. Imports nothing of
the project (``jitcache.choose`` installs it before anything compiles).
"""
from __future__ import annotations

import operator
import os

_OPERATORS = frozenset(getattr(operator, name) for name in dir(operator)
                       if not name.startswith("_") and callable(getattr(operator, name)))

installed = False
memo: dict = {}
numba_get_call_type = None     # numba's own, kept for the misses and the tests


def install() -> bool:
    """Put the memo in front of numba's function typing (idempotent).
    Returns whether it is installed: not where BIKESIM_TYPING_MEMO=0 or
    numba's internals moved."""
    global installed, numba_get_call_type
    if installed:
        return True
    if os.environ.get("BIKESIM_TYPING_MEMO", "1").strip() == "0":
        return False
    try:
        from numba.core import types
        from numba.core.target_extension import get_local_target
        from numba.core.types.functions import BaseFunction
        original = BaseFunction.get_call_type
    except (ImportError, AttributeError):
        return False
    scalar = (types.Number, types.Boolean)

    def get_call_type(self, context, args, kws):
        if (kws or getattr(self, "typing_key", None) not in _OPERATORS
                or not all(isinstance(a, scalar) for a in args)):
            return original(self, context, args, kws)
        key = (self, type(context), get_local_target(context), args)
        sig = memo.get(key)
        if sig is not None and sig.args in self._impl_keys:
            return sig
        sig = original(self, context, args, kws)
        memo[key] = sig
        return sig

    numba_get_call_type = original
    BaseFunction.get_call_type = get_call_type
    installed = True
    return True
