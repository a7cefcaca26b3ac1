"""bikesim: a real-time bicycle riding simulator (the Carvallo-Whipple
bicycle with a leaning rider, Seville formulation).

The model lives in ``bikesim.model`` (``Model``, ``State``, ``Inputs``);
conventions are written down in ``bikesim/derive.py``."""

__version__ = "0.1.0"
