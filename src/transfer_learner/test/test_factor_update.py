"""The compiled border equals the batch factor and products of the bordered system."""

import numpy as np
import pytest
from transfer_learner.factor_update import border


def _system(n: int, r: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n + 3))
    return A @ A.T + 0.5 * np.eye(n), rng.normal(size=(n, r))


def _packed(L: np.ndarray, cap: int) -> np.ndarray:
    out = np.zeros(cap * (cap + 1) // 2)
    for i in range(L.shape[0]):
        out[i * (i + 1) // 2 : i * (i + 1) // 2 + i + 1] = L[i, : i + 1]
    return out


@pytest.mark.parametrize("n", [0, 1, 7, 40])
def test_border_gives_the_factor_and_products_of_the_bigger_system(n: int) -> None:
    M, B = _system(n + 1, 5, seed=n)
    L = np.linalg.cholesky(M[:n, :n])
    cap, r = n + 3, B.shape[1]
    W, Z, diag = np.zeros((cap, r + 2)), np.zeros((cap, r + 2)), np.zeros(cap)
    if n:
        W[:n, :r] = np.linalg.solve(L, B[:n])
        Z[:n, :r] = np.linalg.solve(M[:n, :n], B[:n])
        diag[:n] = np.diag(np.linalg.inv(M[:n, :n]))
    chol = _packed(L, cap)
    assert border(chol, M[n, :n].copy(), float(M[n, n]), B[n].copy(), W, Z, diag, n, 1e-9)
    big = np.linalg.cholesky(M)
    np.testing.assert_allclose(chol, _packed(big, cap), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(W[: n + 1, :r], np.linalg.solve(big, B), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(Z[: n + 1, :r], np.linalg.solve(M, B), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(diag[: n + 1], np.diag(np.linalg.inv(M)), rtol=1e-10)
    assert not W[:, r:].any() and not Z[:, r:].any()  # columns past brow are not touched


def test_a_schur_complement_below_the_floor_writes_nothing() -> None:
    M, B = _system(6, 4, seed=1)
    L = np.linalg.cholesky(M[:5, :5])
    chol, W, Z, diag = _packed(L, 8), np.ones((8, 4)), np.ones((8, 4)), np.ones(8)
    before = [a.copy() for a in (chol, W, Z, diag)]
    d2 = float(M[5, 5] - M[5, :5] @ np.linalg.solve(M[:5, :5], M[5, :5]))
    assert not border(chol, M[5, :5].copy(), float(M[5, 5]), B[5].copy(), W, Z, diag, 5,
                      d2 * 1.01)
    for a, b in zip((chol, W, Z, diag), before, strict=True):
        np.testing.assert_array_equal(a, b)
