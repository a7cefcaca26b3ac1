"""bikesim.jitcache's typing memo in front of numba's typing of arithmetic
gives numba's own answers, and the machine code compiled with it is the
code compiled without it."""
import operator
import os
import pathlib
import subprocess
import sys
import textwrap

import pytest
from numba.core import types
from numba.core.registry import cpu_target

import bikesim.jitcache as jitcache

ROOT = pathlib.Path(__file__).resolve().parents[1]

ARGS = [(types.float64, types.float64), (types.int64, types.float64),
        (types.float64, types.IntegerLiteral(2)), (types.boolean, types.boolean),
        (types.int64, types.int64), (types.float32, types.float64), (types.float64,)]
OPS = [operator.add, operator.sub, operator.mul, operator.truediv, operator.pow,
       operator.floordiv, operator.lt, operator.eq, operator.neg, operator.not_]


def test_the_memo_is_installed_before_anything_compiles():
    jitcache.choose()
    if os.environ.get("BIKESIM_TYPING_MEMO", "1") == "0":
        pytest.skip("turned off by BIKESIM_TYPING_MEMO=0")
    assert jitcache.typing_memo_installed


@pytest.mark.parametrize("op", OPS, ids=lambda op: op.__name__)
def test_the_memo_answers_as_numba_does(op):
    jitcache.choose()
    if not jitcache.typing_memo_installed:
        pytest.skip("the memo is off")
    context = cpu_target.typing_context
    context.refresh()
    fnty = context.resolve_value_type(op)
    answered = 0
    for args in ARGS:
        try:
            own = jitcache.numba_get_call_type(fnty, context, args, {})
        except Exception:
            own = None
        if own is None:        # no such operation (a unary one on two, say)
            continue
        first = fnty.get_call_type(context, args, {})
        again = fnty.get_call_type(context, args, {})          # from the memo
        assert (first.return_type, first.args) == (own.return_type, own.args)
        assert again is first
        answered += 1
    assert answered >= 1


def test_arrays_go_to_numba_not_the_memo():
    jitcache.choose()
    if not jitcache.typing_memo_installed:
        pytest.skip("the memo is off")
    context = cpu_target.typing_context
    fnty = context.resolve_value_type(operator.mul)
    before = len(jitcache.typing_memo)
    array = types.Array(types.float64, 1, "C")
    sig = fnty.get_call_type(context, (array, types.float64), {})
    assert sig.return_type == array
    assert len(jitcache.typing_memo) == before


def test_code_compiled_with_the_memo_is_the_code_without_it(tmp_path):
    script = tmp_path / "ir.py"
    script.write_text(textwrap.dedent("""
        import hashlib
        import bikesim.jitcache as jitcache
        jitcache.choose()
        from numba import njit

        @njit
        def f(a, b, n, flag):
            c = 2 * a + b ** 2 - 0.5 * a * b / (1.0 + n)
            d = -c if flag and c > 0 else c ** 3
            return d + (n // 2) * a - (n % 3) + abs(b)

        value = f(1.5, 2.5, 3, True)
        ir = f.inspect_llvm(f.signatures[0])
        print(jitcache.typing_memo_installed, len(jitcache.typing_memo) > 0,
              hashlib.sha1(ir.encode()).hexdigest(), value.hex())
    """))
    runs = {}
    for memo in ("1", "0"):
        env = dict(os.environ, BIKESIM_TYPING_MEMO=memo, NUMBA_CACHE_DIR=str(tmp_path / memo),
                   PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
        out = subprocess.run([sys.executable, str(script)], env=env, capture_output=True,
                             text=True, check=True).stdout.split()
        runs[memo] = out
    assert runs["1"][:2] == ["True", "True"] and runs["0"][:2] == ["False", "False"]
    assert runs["1"][2:] == runs["0"][2:]
