"""The generated equations compiled without numba's front end
(physics.direct_jit): the same numbers as numba's own compile of the same
Python, bit for bit; a clear error for what it does not translate. (Plain
Python under NUMBA_DISABLE_JIT: test_compiled_only.)"""

import math

import numba
import numpy as np
import pytest

import bikesim._data.generated_eom.whipple as whipple
from bikesim.physics import direct_jit

LANES = 4


def _every_construct(a, M, out, flags, scale):
    """One of each thing direct_jit translates."""
    x = a[0]
    k = 3
    out[0] = -x + 2*x - (1/2)*x + x/3 - -1.5
    out[1] = sqrt(a[1] * a[1]) + sin(x) * cos(a[2])
    out[2] = min(1.0, max(-1.0, 2.0*a[3]))       # NaN in a[3]: as numba's max and min
    out[3] = 1/a[4]                              # a[4] = 0: inf (numpy's error model)
    out[4] = k * x + k + scale * x
    out[5] = 0
    M[1, 0] = M[0, 1] * x
    if flags.shape[0] > 2:
        out[6] = x * x
    else:
        out[6] = -x
    for i in range(LANES):
        out[7 + i] = a[i] * (i + 1)
    if M.shape[1] > 5:
        out[11] = 1.0


sqrt, sin, cos = math.sqrt, math.sin, math.cos


def _arguments(seed, nan=False):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal(6)
    if nan:
        a[3] = np.nan
        a[4] = 0.0
    return [a, rng.standard_normal((3, 3)), np.zeros(12), np.zeros(3), 0.75]


@pytest.mark.parametrize("nan", [False, True])
def test_every_construct_gives_numbas_own_numbers(nan):
    ours = direct_jit.njit(cache=False, error_model="numpy")(_every_construct)
    theirs = numba.njit(cache=False, error_model="numpy")(_every_construct)
    a, b = _arguments(1, nan), _arguments(1, nan)
    ours(*a)
    theirs(*b)
    for x, y in zip(a[:4], b[:4]):
        assert np.array_equal(x, y, equal_nan=True)
        assert np.array_equal(np.signbit(x), np.signbit(y))
    if nan:
        assert np.isnan(a[2][2]) == np.isnan(b[2][2]) and a[2][3] == np.inf
    with np.errstate(divide="ignore"):
        _every_construct(*(c := _arguments(1, nan)))    # and the plain Python's
    assert np.allclose(a[2], c[2], equal_nan=True, rtol=1e-15, atol=0)


def test_a_generated_function_gives_numbas_own_numbers():
    # the rolling equations: fused multiply-adds (fastmath contract), min,
    # max and sqrt, 4,000 operations
    body = whipple.reduced_rolling.py_func.__wrapped__
    theirs = numba.njit(cache=False, _nrt=False, error_model="numpy",
                        fastmath={"contract"})(body)
    rng = np.random.default_rng(7)
    for _ in range(3):
        args = [rng.standard_normal(n) for n in (10, 4, 10, len(whipple.PARAMETER_NAMES), 46)]
        mine = [x.copy() for x in args]
        whipple.reduced_rolling(*mine)
        theirs(*args)
        assert np.array_equal(mine[-1], args[-1])


def test_the_dispatcher_is_numbas_cached_one_under_the_generated_name():
    d = whipple.reduced
    assert isinstance(d, numba.core.registry.CPUDispatcher)
    assert d.__qualname__ == "reduced" and d.py_func.__module__ == whipple.__name__
    assert d.py_func.__code__.co_filename == whipple.__file__
    assert d._cache._cache_file._index_name.startswith("whipple.reduced-")
    names = d.py_func.__code__.co_varnames[:d.py_func.__code__.co_argcount]
    assert names == ("trig", "wi", "loads", "par", "out")


def test_what_it_does_not_translate_is_named_with_its_line():
    def f(a, out):
        out[0] = a[0] ** 2

    d = direct_jit.njit(cache=False)(f)
    with pytest.raises(TypeError, match=r"f line \d+: the operator Pow"):
        d(np.ones(1), np.zeros(1))

    def g(a, out):
        out[0] = abs(a[0])

    with pytest.raises(TypeError, match=r"the call abs"):
        direct_jit.njit(cache=False)(g)(np.ones(1), np.zeros(1))


def test_a_write_into_a_read_only_array_is_refused():
    def h(par, out):
        par[0] = 1.0

    par = np.zeros(2)
    par.flags.writeable = False
    with pytest.raises(TypeError, match="read-only array 'par'"):
        direct_jit.njit(cache=False)(h)(par, np.zeros(1))
