"""Check 2: the nonlinear state of Basu-Mandal 2007 Table 1, and the
coordinate conversions used to get there."""
import math

import numpy as np
import pytest
from conftest import load_reference

from bikesim.physics import conventions as cv
from bikesim.physics import core
from bikesim.physics.model import State

REF = load_reference("basu_mandal_nonlinear.json")
COORDS = {k: v["value"] for k, v in REF["input_coordinates"].items()}
SPEEDS = {k: v["value"] for k, v in REF["input_speeds"].items()}
ACCELS = {k: v["value"] for k, v in REF["output_accelerations"].items()}


def basu_mandal_outputs(model):
    b = model.params.bicycle
    q, u = cv.moore_from_basu_mandal(COORDS, SPEEDS, b.rR, b.lam)
    p, pd = cv.bikesim_from_moore(q, u, b.lam)
    y = np.zeros(core.N_STATE)
    y[:9] = p
    y[core.LEAN_RATE] = pd[core.LEAN]
    y[core.STEER_RATE] = pd[core.STEER]
    y[core.REAR_WHEEL_RATE] = pd[core.REAR_WHEEL]
    assert core.project(y, model.par, core.make_work()) >= 0
    _, _, w, wd = model.evaluate(State(y))
    pdot, pddot = cv.coordinate_derivatives(y[core.YAW], w, wd)
    qm, um, udm = cv.moore_from_bikesim(y[:9], pdot, pddot, b.lam)
    return y, cv.basu_mandal_from_moore(qm, um, udm, b.rR, b.lam)


def assert_nine_accelerations(m):
    _, (coords, speeds, accels) = basu_mandal_outputs(m)
    for name, ref in ACCELS.items():
        assert abs(accels[name] - ref) <= 1e-10 * abs(ref), (name, accels[name], ref)


def test_all_nine_accelerations_full_model(model):
    """The model with the default rider at zero upper-body lean."""
    assert_nine_accelerations(model)


def test_all_nine_accelerations_bare_benchmark(bare_model):
    assert_nine_accelerations(bare_model)


def test_dependent_speeds_and_pitch_follow_from_constraints(model):
    y, (coords, speeds, _) = basu_mandal_outputs(model)
    # pitch solved by Newton equals the published (independently solved) one
    assert abs(coords["phi"] - COORDS["phi"]) < 1e-12
    for name, ref in SPEEDS.items():
        assert abs(speeds[name] - ref) <= 1e-11 * max(1.0, abs(ref)), name


def test_basu_mandal_moore_round_trip():
    rR, lam = 0.3, math.pi / 10
    q, u = cv.moore_from_basu_mandal(COORDS, SPEEDS, rR, lam)
    coords, speeds, _ = cv.basu_mandal_from_moore(q, u, np.zeros(8), rR, lam)
    for k, v in COORDS.items():
        assert abs(coords[k] - v) < 1e-13, k
    for k, v in SPEEDS.items():
        assert abs(speeds[k] - v) < 1e-13, k
    # Moore's computed convention state in the reference file
    ref = REF["moore2012_convention_state_computed"]
    np.testing.assert_allclose(q, [ref["q"][f"q{i}"] for i in range(1, 9)],
                               atol=1e-13)


def test_bikesim_moore_round_trip_and_signs():
    lam = math.pi / 10
    p = np.array([1.0, 2.0, 0.3, 0.2, 0.01, 5.0, -0.1, 7.0, 0.05])
    pd = np.arange(9.0)
    q, u, ud = cv.moore_from_bikesim(p, pd, 2 * pd, lam)
    # Moore: pitch q5 = lambda + pitch; wheel angles negative forward
    assert q[4] == pytest.approx(lam + 0.01)
    assert q[5] == -5.0 and q[7] == -7.0 and q[6] == -0.1
    p2, pd2 = cv.bikesim_from_moore(q, u, lam)
    np.testing.assert_allclose(p2[:8], p[:8], atol=1e-15)
    np.testing.assert_allclose(pd2[:8], pd[:8])


def test_moore_udot_matches_reference(model):
    """The accelerations in Moore's variables (computed in the reference)."""
    b = model.params.bicycle
    y, _ = basu_mandal_outputs(model)
    _, _, w, wd = model.evaluate(State(y))
    pdot, pddot = cv.coordinate_derivatives(y[core.YAW], w, wd)
    _, _, ud = cv.moore_from_bikesim(y[:9], pdot, pddot, b.lam)
    ref = REF["independent_recomputation_computed"]["moore_convention_udot"]
    for i in range(8):
        r = ref[f"u{i + 1}p"]
        assert abs(ud[i] - r) <= 1e-10 * abs(r), i
