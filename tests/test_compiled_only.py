"""Functions compiled without a Python entry point (physics.compiled_only):
compiled callers call them; a Python call raises a TypeError that says what
to do (the missing wrapper would otherwise crash the interpreter);
compile_for compiles them for given arguments. And the compile step's
shared callees are compiled for one signature, not one per caller."""

import numpy as np
import pytest
from numba import njit

from bikesim.physics import core, jit
from bikesim.physics.compiled_only import CompiledOnlyDispatcher, compiled_only


@compiled_only(cache=False)
def _add_one(a):
    a[0] += 1.0


@njit(cache=False)
def _caller(a):
    _add_one(a)
    _add_one(a)
    return a[0]


def test_a_compiled_caller_calls_it():
    assert _caller(np.zeros(3)) == 2.0


def test_a_python_call_is_a_clear_error_not_a_crash():
    a = np.zeros(3)
    with pytest.raises(TypeError, match=r"_add_one is compiled without a Python entry point"):
        _add_one(a)
    assert a[0] == 0.0


def test_compile_for_compiles_it_for_the_arguments_types():
    @compiled_only(cache=False)
    def twice(a, b):
        a[0] = 2.0 * b[0]
    assert twice.signatures == []
    twice.compile_for(np.zeros(2), np.zeros(4))
    assert len(twice.signatures) == 1
    twice.compile_for(np.zeros(2), np.zeros(4))        # the same types: nothing new
    assert len(twice.signatures) == 1


def test_the_step_parts_are_compiled_only_and_the_stepping_loop_steps():
    """The core's parts (core._stages and the rest) have no Python entry,
    and the compile step prepares them: a ride steps through them."""
    for f in (core._stages, core._finish, core._make_consistent):
        assert isinstance(f, CompiledOnlyDispatcher)
    jit.prepare()
    from bikesim.physics.model import Inputs, Model
    model = Model()
    states, _, completed = model.simulate(model.state(speed=5.0, lean_rate=0.2),
                                          np.tile(Inputs().as_array(), (50, 1)), 1e-3)
    assert completed == 50
    assert np.all(np.isfinite(states)) and states[-1, core.X] == pytest.approx(0.25, rel=1e-2)


def test_the_outputs_full_equations_are_compiled_once_for_every_caller():
    """The stepping loop calls full_rhs (through core.outputs) with the
    types Python calls it with: a literal True would compile it a second
    time (1.7 s of a cold ride). After the compile step, numba's cache
    holds one full_rhs."""
    jit.prepare()
    index = core.full_rhs._cache._cache_file._load_index()
    assert len(index) == 1, [str(k[0][5]) for k in index]


def test_under_numba_disable_jit_the_functions_stay_python():
    """NUMBA_DISABLE_JIT=1 (debugging in Python) gives plain functions,
    which have no class to swap: the model still imports."""
    import os
    import subprocess
    import sys
    code = ("import bikesim.physics.core as core, types\n"
            "import bikesim._data.generated_eom.whipple as w\n"
            "print(isinstance(core._stages, types.FunctionType),"
            " isinstance(w.reduced, types.FunctionType))")      # direct_jit's too
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "True True"
