"""physics/rolling.py: the rolling couples at the dynamic normal forces,
solved by the rank-two update, against one dense solve of the coupled
system (accelerations and normal forces together)."""
import numpy as np
import pytest

from bikesim.physics.rolling import couple_rolling, dense_reference, normal_forces


@pytest.mark.parametrize("seed", range(5))
def test_rank_two_update_matches_the_dense_coupled_solve(seed):
    rng = np.random.default_rng(seed)
    S = rng.normal(size=(4, 4))
    M4 = S @ S.T + 4 * np.eye(4)
    F4 = rng.normal(size=4)
    G = rng.normal(size=(4, 2))
    Nrow = rng.normal(size=(2, 4)) * 30
    N0 = rng.uniform(200, 600, size=2)
    Ng = rng.normal(size=(2, 2))
    k_rear, k_front = 0.004 * 0.34, -0.005 * 0.3      # (a fade may be negative)
    a_ref, N_ref = dense_reference(M4, F4, G, Nrow, N0, Ng, k_rear, k_front)
    M, F = M4.copy(), F4.copy()
    couple_rolling(M, F, G, Nrow, N0, Ng, k_rear, k_front)
    a = np.linalg.solve(M, F)
    N = np.zeros(2)
    normal_forces(Nrow, N0, Ng, k_rear, k_front, a, N)
    np.testing.assert_allclose(a, a_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(N, N_ref, rtol=1e-12)
    # and the couples change the answer (the test is not vacuous)
    assert abs(a - np.linalg.solve(M4, F4)).max() > 1e-6


def test_no_rolling_leaves_the_equations_alone():
    M4, F4 = np.eye(4) * 2.0, np.arange(4.0)
    M, F = M4.copy(), F4.copy()
    couple_rolling(M, F, np.ones((4, 2)), np.ones((2, 4)), np.ones(2), np.ones((2, 2)), 0.0, 0.0)
    assert (M == M4).all() and (F == F4).all()
