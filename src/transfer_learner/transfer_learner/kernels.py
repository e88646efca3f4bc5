"""Kernel functions of the LS-SVM priors, Multi-KT and the online learners.

All kernels are evaluated in batches (one matrix product per call) and are
numerically safe: squared distances are clipped at zero so rounding never makes
``exp(-gamma * d2)`` exceed 1, and a kernel matrix of a set with itself is exactly
symmetric with an exact unit diagonal (RBF).
"""

# ruff: noqa: RUF002 -- maths notation of docs/method.md (X, Y, Omega, Greek)

from dataclasses import dataclass
from typing import Literal

import numpy as np

from transfer_learner.errors import ConfigError
from transfer_learner.validation import FloatArray, positive_float

KernelKind = Literal["rbf", "linear"]
KERNEL_KINDS: tuple[KernelKind, ...] = ("rbf", "linear")


def squared_norms(X: FloatArray) -> FloatArray:
    """Row-wise squared Euclidean norms, the cached half of a distance computation."""
    out: FloatArray = np.einsum("ij,ij->i", X, X)
    return out


def squared_distances(
    X: FloatArray,
    Z: FloatArray | None = None,
    x_sq: FloatArray | None = None,
    z_sq: FloatArray | None = None,
) -> FloatArray:
    """Pairwise squared distances ``‖x_i - z_l‖²`` (>= 0), via one matrix product.

    With ``Z`` None the result is the exactly symmetric self-distance matrix with a
    zero diagonal.
    """
    xs = squared_norms(X) if x_sq is None else x_sq
    if Z is None:
        d2 = xs[:, None] + xs[None, :] - 2.0 * (X @ X.T)
        d2 = 0.5 * (d2 + d2.T)
        np.fill_diagonal(d2, 0.0)
    else:
        zs = squared_norms(Z) if z_sq is None else z_sq
        d2 = xs[:, None] + zs[None, :] - 2.0 * (X @ Z.T)
    np.maximum(d2, 0.0, out=d2)
    return d2


def rbf_kernel(X: FloatArray, Z: FloatArray | None = None, gamma: float = 1.0) -> FloatArray:
    """``k(x, z) = exp(-γ‖x - z‖²)`` for all pairs of rows of X and Z (Z None: X with X)."""
    d2 = squared_distances(X, Z)
    d2 *= -gamma
    return np.exp(d2, out=d2)


def linear_kernel(X: FloatArray, Z: FloatArray | None = None) -> FloatArray:
    """``k(x, z) = x·z`` for all pairs; used to compare with linear reference learners."""
    if Z is None:
        G = X @ X.T
        return 0.5 * (G + G.T)
    return X @ Z.T


@dataclass(frozen=True)
class Kernel:
    """A kernel with its parameter, so models carry (and save) how they compare samples."""

    kind: KernelKind = "rbf"
    gamma: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in KERNEL_KINDS:
            raise ConfigError(f"unknown kernel {self.kind!r}; expected one of {KERNEL_KINDS}")
        object.__setattr__(self, "gamma", positive_float(self.gamma, "gamma"))

    def __call__(self, X: FloatArray, Z: FloatArray | None = None) -> FloatArray:
        """Kernel matrix between the rows of X and Z (Z None: the symmetric X-with-X matrix)."""
        if self.kind == "rbf":
            return rbf_kernel(X, Z, self.gamma)
        return linear_kernel(X, Z)

    def row(self, x: FloatArray, Z: FloatArray, x_sq: float, z_sq: FloatArray) -> FloatArray:
        """Kernel values of one sample against many, with cached squared norms (hot path)."""
        dots = Z @ x
        if self.kind == "linear":
            return dots
        d2 = z_sq - 2.0 * dots
        d2 += x_sq
        np.maximum(d2, 0.0, out=d2)
        d2 *= -self.gamma
        return np.exp(d2, out=d2)

    def self_value(self, x_sq: float) -> float:
        """``k(x, x)``: 1 for RBF, ``‖x‖²`` for the linear kernel."""
        return 1.0 if self.kind == "rbf" else float(x_sq)

    def diagonal(self, X: FloatArray) -> FloatArray:
        """``k(x_i, x_i)`` for every row."""
        if self.kind == "rbf":
            return np.ones(X.shape[0])
        return squared_norms(X)


def median_heuristic_gamma(X: FloatArray, max_samples: int = 2000, seed: int = 0) -> float:
    """``1 / median(‖x - z‖²)`` over distinct pairs: a scale-aware centre for a γ grid.

    Falls back to ``1 / n_features`` when all samples coincide, so the result is
    always finite and positive.
    """
    if X.shape[0] > max_samples:
        rng = np.random.default_rng(seed)
        X = X[rng.choice(X.shape[0], max_samples, replace=False)]
    d2 = squared_distances(X)
    iu = np.triu_indices(X.shape[0], k=1)
    pos = d2[iu]
    pos = pos[pos > 0.0]
    if pos.size == 0:
        return 1.0 / float(X.shape[1])
    med = float(np.median(pos))
    return 1.0 / med
