"""The physics: the bicycle model and everything that only computes it.

``model`` (``Model`` constants, ``State`` data, one ``step``), ``core`` (the
numba kernel: coordinate partitioning, reduced ODE, integrators, Newton),
``derive`` (the sympy derivation that writes ``generated_eom/``; conventions
written down there), ``parameters`` and the bicycle files (``bicycles``,
``bp_format``), ``conventions`` (other authors' variables), ``linear`` and
``closed_form`` (the linearised model). Nothing here knows about time,
pygame or OpenGL."""

from bikesim import jitcache

jitcache.choose()       # numba's cache folder, before any decorator runs
