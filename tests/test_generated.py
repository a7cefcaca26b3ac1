"""The committed generated code is current."""
import importlib.util
import pathlib

import pytest

import bikesim._data.generated_eom.whipple as gen
from bikesim.physics import core as _core

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_core_was_stamped_with_the_generated_fingerprint():
    # numba caches core.py keyed on its own source: a stale stamp would
    # keep old compiled equations alive
    assert _core.GENERATED_FINGERPRINT == gen.FINGERPRINT


@pytest.mark.skipif(importlib.util.find_spec("sympy") is None,
                    reason="sympy (the dev extra) is needed to regenerate")
def test_derivation_regenerates_the_committed_file_byte_for_byte():
    import sympy

    from bikesim.physics import derive
    if sympy.__version__ != gen.SYMPY_VERSION:
        pytest.fail(f"generated with sympy {gen.SYMPY_VERSION}, installed "
                    f"{sympy.__version__}: install the pinned version")
    assert derive.fingerprint() == gen.FINGERPRINT, \
        "bikesim/physics/derive.py changed: run python -m bikesim.physics.derive"
    text = derive.render(derive.generate(derive.Derivation()),
                         derive.fingerprint())
    assert text == (ROOT / "generated_eom" / "whipple.py").read_text()
