"""Feature standardisation with statistics from the prior training set.

The new task's samples are scaled with the priors' statistics (not their own), so
prior models and new samples live in the same space. Constant features get scale 1
(their standardised value is 0) instead of a division by zero.
"""



from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from transfer_learner.errors import NonFiniteError, ShapeError
from transfer_learner.validation import FloatArray, as_matrix


@dataclass(frozen=True)
class Standardizer:
    """``z = (x - mean) / scale`` per feature; build with :meth:`fit`."""

    mean: FloatArray
    scale: FloatArray

    def __post_init__(self) -> None:
        mean = np.asarray(self.mean, dtype=np.float64)
        scale = np.asarray(self.scale, dtype=np.float64)
        if mean.ndim != 1 or scale.shape != mean.shape or mean.size == 0:
            raise ShapeError(
                f"standardizer mean and scale must be equal-length vectors, "
                f"got {mean.shape} and {scale.shape}"
            )
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(scale))):
            raise NonFiniteError("standardizer statistics must be finite")
        if np.any(scale <= 0.0):
            raise ShapeError("standardizer scales must be > 0")
        object.__setattr__(self, "mean", mean)
        object.__setattr__(self, "scale", scale)

    @property
    def n_features(self) -> int:
        """Dimension the statistics were computed for."""
        return int(self.mean.shape[0])

    @classmethod
    def fit(cls, X: ArrayLike, rel_tol: float = 1e-12) -> "Standardizer":
        """Statistics of X; a feature whose std is below ``rel_tol·(|mean| + 1)`` is constant."""
        arr = as_matrix(X, "X")
        if arr.shape[0] == 0:
            raise ShapeError("cannot standardise with no samples")
        mean = arr.mean(axis=0)
        std = arr.std(axis=0)
        constant = std <= rel_tol * (np.abs(mean) + 1.0)
        scale = np.where(constant, 1.0, std)
        if not np.all(np.isfinite(scale)):
            raise NonFiniteError("feature statistics overflowed; rescale the descriptors")
        return cls(mean=mean, scale=scale)

    @classmethod
    def identity(cls, n_features: int) -> "Standardizer":
        """A no-op standardiser (mean 0, scale 1)."""
        return cls(mean=np.zeros(n_features), scale=np.ones(n_features))

    def transform(self, X: ArrayLike) -> FloatArray:
        """Standardise the rows of X (or a single vector)."""
        arr = np.asarray(X, dtype=np.float64)
        if arr.shape[-1:] != (self.n_features,):
            raise ShapeError(f"expected {self.n_features} features, got shape {arr.shape}")
        with np.errstate(over="ignore", invalid="ignore"):
            out: FloatArray = (arr - self.mean) / self.scale
        if not np.all(np.isfinite(out)):
            raise NonFiniteError("standardised values are not finite (input too large)")
        return out
