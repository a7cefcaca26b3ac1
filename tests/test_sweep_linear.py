"""The linear sweep's fast path (bikesim/sweep/linear.py, quartic.py): the
quartics' roots against numpy's eigvals, the crossing polynomials against
the published speeds, the figures against the eigenvalues-only reference
and against their own definition, a chunk at once equal to one at a time."""

import math

import numpy as np
import pytest
from conftest import load_reference

from bikesim.physics import bicycles
from bikesim.physics.closed_form import canonical_matrices
from bikesim.physics.linear import LinearBicycle
from bikesim.physics.parameters import ParameterError
from bikesim.sweep import linear, quartic
from bikesim.sweep.spec import with_values

REF = load_reference("benchmark_linear.json")
SPEEDS = np.arange(101) * 0.1
NAMES = ("c", "head_angle", "mB", "xB", "zB", "IBxx", "mF", "rF", "w")
LOW = np.array([-0.05, 55.0, 40.0, 0.0, -1.4, 5.0, 1.0, 0.2, 0.7])
HIGH = np.array([0.25, 90.0, 120.0, 0.6, -0.5, 15.0, 6.0, 0.45, 1.3])


def random_bicycles(count, seed, low=LOW, high=HIGH):
    """count random bicycles that are bicycles (the others refused)."""
    base = bicycles.load("benchmark")
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < count:
        try:
            found.append(with_values(base, NAMES, low + (high - low) * rng.random(len(NAMES))
                                     ).bicycle)
        except ParameterError:
            pass
    return found


def lin_of(bicycle):
    return LinearBicycle(*canonical_matrices(bicycle), g=bicycle.g)


def test_the_quartics_roots_are_numpys_eigenvalues():
    lins = [lin_of(b) for b in random_bicycles(60, seed=3)]
    matrices = linear._matrices(lins)
    A = linear._state_matrices(*matrices, SPEEDS)
    reference = np.linalg.eigvals(A)
    s, good = quartic.roots(*quartic.coefficients(*matrices, SPEEDS))
    assert good.mean() > 0.99                       # the checks keep nearly all
    scale = np.maximum(1.0, np.abs(reference).max(axis=-1))
    nearest = np.abs(reference[..., :, None] - s[..., None, :]).min(axis=-1).max(axis=-1)
    assert (nearest[good] / scale[good]).max() < 1e-10
    # standstill: exact pairs +-s
    np.testing.assert_array_equal(np.sort_complex(s[:, 0]), np.sort_complex(-s[:, 0]))
    # where every check fails, numpy's eigvals decide: the same, to the bit
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(quartic, "TOLERANCE", -1.0)
        assert not quartic.roots(*quartic.coefficients(*matrices, SPEEDS))[1].any()
        np.testing.assert_array_equal(
            quartic.eigenvalues(*matrices, SPEEDS, lambda: A), reference)


def test_the_crossing_polynomials_vanish_at_the_published_speeds():
    from scipy.optimize import brentq
    pub = REF["critical_speeds"]["published"]
    pair_sum, constant, discriminant = linear.crossing_polynomials(
        lin_of(bicycles.load("benchmark").bicycle))
    assert abs(brentq(pair_sum, 4.0, 4.6, xtol=1e-15) - pub["weave_speed_vw"]["value"]) < 1e-8
    assert abs(brentq(constant, 5.5, 6.5, xtol=1e-15) - pub["capsize_speed_vc"]["value"]) < 1e-8
    # the weave bifurcation: the two positive real roots merge into the weave pair
    lin = lin_of(bicycles.load("benchmark").bicycle)
    merge = brentq(discriminant, 0.1, 1.5, xtol=1e-15)
    assert merge == pytest.approx(lin.weave_bifurcation_speed(), abs=1e-7)


@pytest.mark.parametrize("seed", [11, 12])
def test_the_fast_figures_are_the_eigenvalues_alones(seed):
    """Ordinary bicycles (trail 2-15 cm): every figure as the reference's,
    numpy's eigvals and the search alone, to 1e-9 m/s."""
    low, high = LOW.copy(), HIGH.copy()
    low[0], high[0] = 0.02, 0.15
    bikes = random_bicycles(6, seed, low, high)
    fast = linear.stability_many(bikes, SPEEDS)
    for bike, row in zip(bikes, fast):
        ref = linear.stability(bike, SPEEDS, polynomials=False)
        assert row["stable_at_top"] == ref["stable_at_top"]
        for name in ("weave_speed", "capsize_speed", "self_stable_min", "self_stable_max"):
            assert (row[name] is None) == (ref[name] is None), name
            if row[name] is not None:
                assert row[name] == pytest.approx(ref[name], abs=1e-9), name


def test_every_figure_is_where_its_eigenvalues_change_sign():
    """Over bicycles of every kind (negative trail too, where the modes'
    labels jump): each speed given is one where that figure, on numpy's
    eigenvalues, changes sign (or jumps through zero) within 1e-9 m/s."""
    bikes = random_bicycles(150, seed=5)
    rows = linear.stability_many(bikes, SPEEDS)
    column = {"weave_speed": 0, "capsize_speed": 1, "self_stable_min": 2,
              "self_stable_max": 2}
    checked = gaps = 0
    for bike, row in zip(bikes, rows):
        lin = lin_of(bike)
        for name, i in column.items():
            v = row[name]
            if v is None or v in (SPEEDS[0], SPEEDS[-1]):
                continue
            lo, hi = linear.mode_table(lin, [v - 1e-9, v + 1e-9])[i]
            if not (math.isfinite(lo) and math.isfinite(hi)):
                # the label is undefined across the part (a weave that is
                # two real roots in between, another pair after): the
                # grid's guess, as before; no sign change to hold it to
                gaps += 1
                continue
            assert (lo > 0) != (hi > 0), (name, v, lo, hi)
            checked += 1
    assert checked > 300 and gaps < 0.05 * checked


def test_a_chunk_at_once_is_each_bicycle_on_its_own():
    bikes = random_bicycles(40, seed=8)
    assert linear.stability_many(bikes, SPEEDS) == [linear.stability(b, SPEEDS) for b in bikes]


@pytest.mark.parametrize("trail, head_angle, weave_speed", [
    (-0.05, 70.0, 0.0),      # a weave pair on the axis at rest, stable from there on
    (0.08, 90.0, None),      # on the axis at rest, unstable at every speed after
])
def test_a_weave_pair_at_standstill_leaves_with_the_next_speeds_sign(trail, head_angle,
                                                                     weave_speed):
    """At v = 0 the roots come in pairs +-s: a weave that is an oscillation
    there has a real part of zero, which rounding makes +-1e-17. Whatever
    that rounding, the weave speed is 0 where the weave is stable from rest
    on and is not 0 where it is unstable (it was, half the time, before),
    and bikesim eig's scan says the same."""
    bike = with_values(bicycles.load("benchmark"), ["c", "head_angle"],
                       [trail, head_angle]).bicycle
    lin = lin_of(bike)
    table = [t[0].copy() for t in linear.mode_tables([lin], SPEEDS)]
    assert abs(table[0][0]) < 1e-12 and math.isfinite(table[0][0])   # on the axis
    for sign in (1.0, -1.0):
        table[0][0] = sign * 1e-17
        assert linear._figures(lin, SPEEDS, table, True)["weave_speed"] == weave_speed
    try:
        eig = lin.weave_speed(0.0, 10.0)
    except ValueError:                 # eig: no weave speed in the range
        eig = None
    assert eig == weave_speed


def test_a_fine_grid_is_solved_in_slices_with_the_same_figures(monkeypatch):
    """A grid too fine for one call (points over POINTS_AT_ONCE) goes in
    slices of speeds: the same tables and figures as in one call."""
    bikes = random_bicycles(5, seed=9)
    whole = linear.mode_tables([lin_of(b) for b in bikes], SPEEDS)
    rows = linear.stability_many(bikes, SPEEDS)
    monkeypatch.setattr(linear, "POINTS_AT_ONCE", 100)      # 20 speeds a slice
    sliced = linear.mode_tables([lin_of(b) for b in bikes], SPEEDS)
    for a, b in zip(whole, sliced):
        assert a.shape == b.shape == (5, len(SPEEDS))
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    for a, b in zip(rows, linear.stability_many(bikes, SPEEDS)):
        assert a.keys() == b.keys()
        for k in a:
            assert (a[k] is None) == (b[k] is None)
            if isinstance(a[k], float):
                assert a[k] == pytest.approx(b[k], abs=1e-9)
