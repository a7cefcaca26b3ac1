"""Check 1: the numerically linearised nonlinear model against Meijaard 2007."""
import numpy as np
import pytest
from conftest import load_reference

from bikesim.physics.linear import (TO_MEIJAARD, LinearBicycle, canonical_matrices,
                                    forcing_matrix)

REF = load_reference("benchmark_linear.json")


@pytest.fixture(scope="module")
def matrices(model):
    return dict(zip(("M", "C1", "K0", "K2"), canonical_matrices(model)))


@pytest.fixture(scope="module")
def linear(matrices):
    return LinearBicycle(matrices["M"], matrices["C1"], matrices["K0"],
                         matrices["K2"])


@pytest.mark.parametrize("name", ["M", "C1", "K0", "K2"])
def test_canonical_matrices_match_meijaard(matrices, name):
    ref = np.array(REF["matrices"][name])
    got = matrices[name]
    # relative to each entry; exact-zero entries relative to the matrix scale
    scale = np.where(ref != 0, np.abs(ref), np.abs(ref).max())
    err = np.abs(got - ref) / scale
    assert err.max() < 1e-8, (name, got, err)


def test_full_and_bare_models_linearise_identically(model, bare_model):
    for a, b in zip(canonical_matrices(model), canonical_matrices(bare_model)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_meijaard_map_is_identity_and_forcing_is_inverse_mass(model, matrices):
    assert TO_MEIJAARD.tolist() == [1.0, 1.0]
    # roll torque and steer torque enter as f = [T_phi, T_delta]
    np.testing.assert_allclose(forcing_matrix(model),
                               np.linalg.inv(matrices["M"]), rtol=1e-9)


@pytest.mark.parametrize("row", REF["eigenvalues_table2"],
                         ids=lambda r: f"v={r['v']}")
def test_eigenvalues_match_table2(linear, row):
    v = row["v"]
    got = linear.eigenvalues(v)
    ref = np.array([complex(re, im) for re, im in row["eigenvalues"]])
    assert np.abs(got - ref).max() < 1e-8, (v, got, ref)
    modes = linear.modes(v)
    assert abs(modes["capsize"] - row["capsize"]) < 1e-8
    assert abs(modes["castor"] - row["castor"]) < 1e-8
    if row["weave_re"] is None:
        np.testing.assert_allclose(modes["weave_real"], row["weave_real_roots"],
                                   atol=1e-8)
    else:
        assert abs(modes["weave"].real - row["weave_re"]) < 1e-8
        assert abs(modes["weave"].imag - row["weave_im"]) < 1e-8


def test_weave_and_capsize_speeds(linear):
    pub = REF["critical_speeds"]["published"]
    assert abs(linear.weave_speed() - pub["weave_speed_vw"]["value"]) < 1e-8
    assert abs(linear.capsize_speed() - pub["capsize_speed_vc"]["value"]) < 1e-8
    # at the weave speed the pair is on the imaginary axis at the published
    # frequency
    w = linear.modes(linear.weave_speed())["weave"]
    assert abs(w.imag - pub["weave_speed_vw"]["eigenvalue_imag"]) < 1e-8
