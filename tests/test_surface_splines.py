"""The PROFILE and GRID surfaces (bikesim.physics.surface_splines): their
splines against scipy's B-splines, every derivative of the jet against a
finite difference of the one below it, straight profiles and planes
reproduced exactly, C3 across knots and at a bump's ends, and the
documented behaviour outside."""
import math

import numpy as np
import pytest
from scipy.interpolate import BSpline

from bikesim.physics import surface_splines as ss

# jet slots: (derivative order in x, in y) -> index
SLOT = {(0, 0): 0, (1, 0): 1, (0, 1): 2, (2, 0): 3, (1, 1): 4, (0, 2): 5,
        (3, 0): 6, (2, 1): 7, (1, 2): 8, (0, 3): 9}


def jet_of(surface, x, y):
    jet = np.zeros(10)
    (ss.profile_jet if surface[0] == ss.PROFILE else ss.grid_jet)(surface, x, y, jet)
    return jet


def scipy_spline(coefficients, s0, ds):
    """scipy's quintic B-spline with the same coefficients, clamped by six
    copies of each end's (coefficient j centred at s0 + j ds)."""
    c = np.asarray(coefficients, float)
    ext = np.concatenate([[c[0]] * 6, c, [c[-1]] * 6])
    knots = s0 + ds * (np.arange(len(ext) + 6) - 9)
    return BSpline(knots, ext, 5)


def check_against_differences(surface, points, step=1e-5, tol=2e-6):
    """Each derivative of order 1..3 against a central difference of the
    one below it, at each point (x, y)."""
    worst = 0.0
    for x, y in points:
        jet = jet_of(surface, x, y)
        for (a, b), k in SLOT.items():
            if a + b == 0:
                continue
            lower = (a - 1, b) if a else (a, b - 1)
            dx, dy = (step, 0.0) if a else (0.0, step)
            fd = (jet_of(surface, x + dx, y + dy)[SLOT[lower]]
                  - jet_of(surface, x - dx, y - dy)[SLOT[lower]]) / (2 * step)
            scale = 1.0 + abs(jet[k])
            worst = max(worst, abs(jet[k] - fd) / scale)
    assert worst < tol, worst
    return worst


def test_the_quintic_basis_is_scipys_b_spline_with_clamped_ends():
    rng = np.random.default_rng(1)
    c, s0, ds = rng.normal(size=20), -1.0, 0.7
    surface = ss.profile((0.0, 0.0), 0.0, s0, ds, c)
    spline = scipy_spline(c, s0, ds)
    for s in np.linspace(s0 - 5, s0 + ds * len(c) + 5, 501):
        jet = jet_of(surface, s, 0.3)
        for nu, k in enumerate((0, 1, 3, 6)):
            assert jet[k] == pytest.approx(float(spline(s, nu)), rel=1e-12, abs=1e-11)
    assert ss.BASIS.sum(axis=0) == pytest.approx([1, 0, 0, 0, 0, 0], abs=1e-15)


def test_a_straight_profile_is_the_incline_exactly_in_any_direction():
    grade, b = 0.06, 0.7
    origin = (3.0, -2.0)
    surface = ss.profile_from_points([0.0, 300.0], [0.0, 18.0], spacing=2.0,
                                     origin=origin, heading=b)
    for s, r in [(6.0, 0.0), (10.0, 4.0), (150.0, -30.0), (294.0, 2.0)]:
        x = origin[0] + s * math.cos(b) - r * math.sin(b)
        y = origin[1] + s * math.sin(b) + r * math.cos(b)
        jet = jet_of(surface, x, y)
        # three spacings inside the points' span the spline is the straight line
        assert jet[0] == pytest.approx(grade * s, abs=1e-12)
        assert jet[1:3] == pytest.approx([grade * math.cos(b), grade * math.sin(b)],
                                         abs=1e-13)
        assert jet[3:] == pytest.approx(np.zeros(7), abs=1e-12)
    # past the ends: level at the end heights, smoothly
    assert jet_of(surface, *origin)[0] == pytest.approx(0.0, abs=0.2)
    far = jet_of(surface, origin[0] + 400 * math.cos(b), origin[1] + 400 * math.sin(b))
    assert far[0] == pytest.approx(18.0, abs=1e-12) and np.abs(far[1:]).max() < 1e-15


def test_a_cross_fall_tilts_the_road_to_its_right():
    surface = ss.profile_from_points([0.0, 50.0], [1.0, 1.0], heading=math.pi / 2,
                                     cross_fall=-0.025)
    # heading +90 deg: along +y; its right is -x
    assert jet_of(surface, -2.0, 20.0)[0] == pytest.approx(1.0 - 0.05, abs=1e-12)
    assert jet_of(surface, 0.0, 20.0)[1:3] == pytest.approx([0.025, 0.0], abs=1e-12)


def test_the_profile_jet_is_its_own_derivatives_with_bumps_and_cross_fall():
    rng = np.random.default_rng(2)
    surface = ss.profile_from_points([0, 20, 45, 60, 90], [0, 1.5, -0.5, 2.0, 2.0],
                                     spacing=3.0, origin=(1.0, 2.0), heading=-0.4,
                                     cross_fall=0.03,
                                     bumps=[ss.speed_bump(30.0, 2.0, 0.08),
                                            ss.speed_bump(31.5, 1.0, 0.05)])
    s = rng.uniform(-15, 110, 60)
    s[:10] = rng.uniform(29.0, 32.0, 10)                   # on the bumps
    r = rng.uniform(-5, 5, 60)
    b = -0.4
    pts = [(1 + si * math.cos(b) - ri * math.sin(b), 2 + si * math.sin(b) + ri * math.cos(b))
           for si, ri in zip(s, r)]
    check_against_differences(surface, pts)


def test_a_speed_bump_is_its_formula_and_c3_at_its_ends():
    at, length, height = 10.0, 2.0, 0.07
    surface = ss.profile((0.0, 0.0), 0.0, 0.0, 1.0, [0.0], 0.0,
                         [ss.speed_bump(at, length, height)])
    assert jet_of(surface, at, 0.0)[0] == pytest.approx(height, rel=1e-15)
    u = 0.3
    assert jet_of(surface, at + u, 0.0)[0] == pytest.approx(height * (1 - u * u) ** 4,
                                                            rel=1e-14)
    for end in (at - 1.0, at + 1.0):
        inside = jet_of(surface, end - 1e-4 * np.sign(end - at), 0.0)
        outside = jet_of(surface, end + 1e-4 * np.sign(end - at), 0.0)
        assert np.all(outside == 0)
        # h, h', h'', h''' all tend to zero at the ends: the third to O(eps)
        assert np.abs(inside[[0, 1, 3, 6]]) == pytest.approx(np.zeros(4), abs=0.01)


@pytest.mark.parametrize("kind", ["profile", "grid"])
def test_the_jets_are_c3_across_knots(kind):
    rng = np.random.default_rng(3)
    if kind == "profile":
        surface = ss.profile((0.0, 0.0), 0.0, 0.0, 1.0, rng.normal(size=12))
        knots = [(k, 0.37) for k in range(2, 10)]
    else:
        surface = ss.grid((0.0, 0.0), (1.0, 0.5), rng.normal(size=(8, 9)))
        knots = [(k, 0.5 * m) for k in range(2, 6) for m in range(2, 7)]
    eps = 1e-9
    for x, y in knots:
        for dx, dy in ((eps, 0.0), (0.0, eps), (eps, eps)):
            a, b = jet_of(surface, x - dx, y - dy), jet_of(surface, x + dx, y + dy)
            # third derivatives are continuous too (quintic: C4), to O(eps)
            assert np.abs(a - b).max() < 1e-6, (x, y, np.abs(a - b).max())


def test_the_grid_is_the_product_of_scipys_splines_when_its_heights_are():
    rng = np.random.default_rng(4)
    a, b = rng.normal(size=7), rng.normal(size=5)
    origin, dx, dy = (2.0, -3.0), 1.5, 0.8
    surface = ss.grid(origin, (dx, dy), np.outer(a, b))
    fa, fb = scipy_spline(a, origin[0], dx), scipy_spline(b, origin[1], dy)
    for x, y in rng.uniform([-5, -8], [18, 5], size=(80, 2)):
        jet = jet_of(surface, x, y)
        for (i, j), k in SLOT.items():
            ref = float(fa(x, i)) * float(fb(y, j))
            assert jet[k] == pytest.approx(ref, rel=1e-11, abs=1e-11)


def test_the_grid_jet_is_its_own_derivatives():
    rng = np.random.default_rng(5)
    surface = ss.grid((-5.0, -4.0), (1.0, 1.25), rng.normal(size=(12, 10)))
    check_against_differences(surface, rng.uniform([-8, -7], [12, 12], size=(50, 2)))


def test_a_plane_on_a_grid_is_reproduced_exactly_and_it_is_clamped_outside():
    xs, ys = np.arange(12) * 2.0, np.arange(10) * 2.0
    heights = 0.05 * xs[:, None] - 0.02 * ys[None, :] + 1.0
    surface = ss.grid((0.0, 0.0), 2.0, heights)
    # three spacings inside the edges (beyond, the clamped coefficients bend it)
    for x, y in [(6.0, 6.0), (11.9, 8.2), (16.0, 12.0)]:
        jet = jet_of(surface, x, y)
        assert jet[0] == pytest.approx(1.0 + 0.05 * x - 0.02 * y, abs=1e-12)
        assert jet[1:3] == pytest.approx([0.05, -0.02], abs=1e-13)
        assert jet[3:] == pytest.approx(np.zeros(7), abs=1e-12)
    # far beyond the +x edge: the height along that edge, constant in x
    beyond = jet_of(surface, 100.0, 6.0)
    edge = 1.0 + 0.05 * 22 - 0.02 * 6.0
    assert beyond[0] == pytest.approx(edge, abs=1e-12) and abs(beyond[1]) < 1e-15
    assert beyond[2] == pytest.approx(-0.02, abs=1e-13)
    assert np.all(jet_of(surface, -1e9, 1e9) == jet_of(surface, -50.0, 50.0))


def test_bad_constructor_arguments_are_refused():
    with pytest.raises(ValueError):
        ss.grid((0, 0), 0.0, np.zeros((3, 3)))
    with pytest.raises(ValueError):
        ss.grid((0, 0), 1.0, [[np.nan]])
    with pytest.raises(ValueError):
        ss.profile_from_points([0, 0], [1, 2])
    with pytest.raises(ValueError):
        ss.speed_bump(1.0, 0.0, 0.1)
