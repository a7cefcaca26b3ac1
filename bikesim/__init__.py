"""bikesim: a real-time bicycle riding simulator (the Carvallo-Whipple
bicycle with a leaning rider, Seville formulation).

Layers, each importing only those below it (tests/test_layout.py keeps it
so)::

    cli, bench  >  gym, sweep  >  render, teach  >  ride, devices  >  world, rider
        >  loop  >  physics  >  errors, files, schema, userdirs, resources, jitcache,
        generated_eom

The base modules (``errors``, ``files``, ``resources``, ``userdirs``,
``jitcache``) import nothing of the project; ``schema`` only ``errors`` and
``files``. The most used names are importable from here: ``Model``, ``State``,
``Inputs``, ``RunData`` (``bikesim.physics.model``), ``ModelParameters``
(``bikesim.physics.parameters``) and ``Engine`` (``bikesim.loop.engine``);
they load on first use, so ``import bikesim`` stays cheap. Conventions are
written down in ``bikesim/physics/derive.py``."""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_API = {
    "Model": "bikesim.physics.model",
    "State": "bikesim.physics.model",
    "Inputs": "bikesim.physics.model",
    "RunData": "bikesim.physics.model",
    "ModelParameters": "bikesim.physics.parameters",
    "Engine": "bikesim.loop.engine",
}
__all__ = ["__version__", *_API]


def __getattr__(name):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'bikesim' has no attribute {name!r}")
