"""Files that travel inside the wheel: ``assets/``, ``config/`` and the
generated equations of motion ``generated_eom/`` (``pyproject.toml`` maps the
checkout's top-level folders to ``bikesim/_data/...``).

In a source checkout and an editable install the folders stay at the top of
the checkout, where the derivation writes ``generated_eom/``. So that code
imports the equations one way everywhere (``bikesim._data.generated_eom``),
this package then loads the checkout's folder under that name. Imports
nothing of the project.
"""

from __future__ import annotations

import importlib.util
import pathlib
import sys

_HERE = pathlib.Path(__file__).resolve().parent
_CHECKOUT = _HERE.parents[1]
_EOM = _CHECKOUT / "generated_eom"


def _load_from_checkout():
    """Import the checkout's generated_eom/ as bikesim._data.generated_eom."""
    name = f"{__name__}.generated_eom"
    spec = importlib.util.spec_from_file_location(
        name, _EOM / "__init__.py", submodule_search_locations=[str(_EOM)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


# a wheel has bikesim/_data/generated_eom/ and needs nothing done
if (not (_HERE / "generated_eom").is_dir() and (_CHECKOUT / "pyproject.toml").is_file()
        and (_EOM / "__init__.py").is_file()):
    generated_eom = _load_from_checkout()
