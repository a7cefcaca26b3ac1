"""Generated equations of motion (``python -m bikesim.physics.derive``
writes ``whipple.py``; never edit it)."""

from bikesim import jitcache

jitcache.choose()       # numba's cache folder, before whipple's decorators run
