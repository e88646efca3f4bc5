

import numpy as np
import pytest
from sklearn.metrics.pairwise import rbf_kernel as sk_rbf
from transfer_learner.errors import ConfigError
from transfer_learner.kernels import (
    Kernel,
    linear_kernel,
    median_heuristic_gamma,
    rbf_kernel,
    squared_distances,
)


def test_rbf_matches_sklearn_and_is_exactly_symmetric():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(30, 5)) * 100.0
    Z = rng.normal(size=(7, 5))
    assert np.allclose(rbf_kernel(X, Z, 1e-4), sk_rbf(X, Z, gamma=1e-4), atol=1e-12)
    K = rbf_kernel(X, None, 1e-4)
    assert np.array_equal(K, K.T)
    assert np.array_equal(np.diag(K), np.ones(30))
    assert K.max() <= 1.0


def test_distances_never_negative_for_near_duplicates():
    x = np.full((1, 4), 1e8)
    X = np.vstack([x, x + 1e-9])
    assert np.all(squared_distances(X, X) >= 0.0)
    assert np.all(rbf_kernel(X, X, 10.0) <= 1.0)


def test_kernel_row_equals_matrix():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(9, 3))
    x = rng.normal(size=3)
    for k in (Kernel("rbf", 0.7), Kernel("linear")):
        row = k.row(x, X, float(x @ x), np.einsum("ij,ij->i", X, X))
        assert np.allclose(row, k(x[None, :], X)[0], atol=1e-12)
        assert np.allclose(k.diagonal(X), np.diag(k(X)))
    assert np.allclose(linear_kernel(X), X @ X.T)


def test_kernel_row_of_a_near_duplicate_never_exceeds_one():
    """The row clips the squared distance at zero, as the matrix kernel does."""
    x = np.full(4, 1e8)
    X = np.vstack([x, x + 1e-9, x + 1.0])
    row = Kernel("rbf", 10.0).row(x, X, float(x @ x), np.einsum("ij,ij->i", X, X))
    assert np.all(row <= 1.0) and row[0] == 1.0
    assert np.allclose(row, rbf_kernel(x[None, :], X, 10.0)[0], atol=1e-12)


def test_kernel_validation():
    with pytest.raises(ConfigError, match="gamma"):
        Kernel("rbf", 0.0)
    with pytest.raises(ConfigError, match="unknown kernel"):
        Kernel("poly", 1.0)  # type: ignore[arg-type]


def test_median_heuristic_finite_when_all_samples_coincide():
    X = np.ones((5, 3))
    assert median_heuristic_gamma(X) == pytest.approx(1.0 / 3.0)
    rng = np.random.default_rng(2)
    g = median_heuristic_gamma(rng.normal(size=(50, 4)))
    assert 0.01 < g < 1.0
