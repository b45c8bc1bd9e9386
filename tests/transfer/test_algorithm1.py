"""Algorithm 1 (a): regression targets through the mapping, exact least squares."""

import numpy as np
import pytest

from datlan.transfer.algorithm1 import regress_option_weights, regression_targets


def test_targets_follow_sample_and_action_maps():
    q = np.zeros((3, 2, 4))
    q[2, 1] = [10.0, 11.0, 12.0, 13.0]  # source sample 2, source option 1
    targets = regression_targets(q, np.array([2, 2]), np.array([[3, 2], [0, 0]]), 1)
    assert targets.tolist() == [[13.0, 12.0], [10.0, 10.0]]


def test_regression_recovers_linear_values():
    rng = np.random.default_rng(0)
    psi = rng.normal(size=(40, 5))
    true_w = rng.normal(size=(3, 5))
    w = regress_option_weights(psi, psi @ true_w.T, ridge=1e-10)
    assert np.allclose(w, true_w, atol=1e-8)


def test_ridge_shrinks_and_must_be_positive():
    psi = np.ones((2, 1))
    assert regress_option_weights(psi, np.array([[2.0], [2.0]]), ridge=2.0).tolist() == [[1.0]]  # 4 / (2 + 2)
    with pytest.raises(ValueError, match="ridge"):
        regress_option_weights(psi, np.ones((2, 1)), ridge=0.0)


@pytest.mark.parametrize("n_samples, n_features", [(12, 64), (64, 12), (30, 30)])
def test_regression_is_the_ridge_minimiser_with_fewer_or_more_samples_than_features(n_samples, n_features):
    """Both the (G, G) and the (M, M) systems give the SVD form of the ridge solution."""
    rng = np.random.default_rng(n_samples)
    psi = np.cos(np.pi * rng.random((n_samples, 3)) @ rng.integers(0, 4, (3, n_features)))  # Fourier-like, rank-deficient
    targets = rng.normal(size=(n_samples, 4))
    ridge = 1e-3
    u, s, vt = np.linalg.svd(psi, full_matrices=False)
    expected = (vt.T @ ((s / (s**2 + ridge))[:, None] * (u.T @ targets))).T  # (A, G)
    w = regress_option_weights(psi, targets, ridge)
    assert w.shape == (4, n_features)
    np.testing.assert_allclose(w, expected, rtol=1e-6, atol=1e-9 * np.abs(expected).max())
    # the normal equations hold: Psi^T (Psi w - y) + ridge w = 0
    residual = psi.T @ (psi @ w.T - targets) + ridge * w.T
    assert np.abs(residual).max() < 1e-8 * np.abs(psi.T @ targets).max()

