"""Feature standardisation with statistics from the prior training set.

The new task's samples are scaled with the priors' statistics (not their own), so
prior models and new samples live in the same space. Constant features get scale 1
(their standardised value is 0) instead of a division by zero.

With ``metric="within_class"`` the standardiser also carries a linear map learned
from the *labelled* prior set, so what transfers to a new task is not only the prior
models but the priors' metric: the standardised descriptors are expressed in the
principal axes of the prior classes' within-class covariance, each axis divided by
its within-class standard deviation shrunk towards the mean one (the Mahalanobis
metric of the prior classes, regularised). Directions along which prior textures
vary little from trial to trial, and so tell textures apart, weigh more.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from transfer_learner.errors import ConfigError, NonFiniteError, ShapeError
from transfer_learner.validation import FloatArray, as_matrix

Metric = Literal["standard", "within_class"]
METRICS: tuple[Metric, ...] = ("standard", "within_class")
WHITEN_SHRINKAGE = 0.1
"""Within-class variances are shrunk towards their mean by this fraction (docs/results.md)."""


@dataclass(frozen=True)
class Standardizer:
    """``z = ((x - mean) / scale) @ projection`` (no projection: identity); see :meth:`fit`."""

    mean: FloatArray
    scale: FloatArray
    projection: FloatArray | None = None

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
        if self.projection is not None:
            proj = np.asarray(self.projection, dtype=np.float64)
            if proj.shape != (mean.size, mean.size):
                raise ShapeError(
                    f"standardizer projection must be {mean.size} x {mean.size}, "
                    f"got {proj.shape}"
                )
            if not np.all(np.isfinite(proj)):
                raise NonFiniteError("standardizer projection must be finite")
            object.__setattr__(self, "projection", proj)

    @property
    def n_features(self) -> int:
        """Dimension the statistics were computed for."""
        return int(self.mean.shape[0])

    @classmethod
    def fit(
        cls,
        X: ArrayLike,
        rel_tol: float = 1e-12,
        labels: Sequence[str] | None = None,
        metric: Metric = "standard",
    ) -> Standardizer:
        """Statistics of X; a feature whose std is below ``rel_tol·(|mean| + 1)`` is constant.

        The within-class metric needs the prior ``labels`` (one per row).
        """
        arr = as_matrix(X, "X")
        if arr.shape[0] == 0:
            raise ShapeError("cannot standardise with no samples")
        if metric not in METRICS:
            raise ConfigError(f"metric must be one of {METRICS}, got {metric!r}")
        mean = arr.mean(axis=0)
        std = arr.std(axis=0)
        constant = std <= rel_tol * (np.abs(mean) + 1.0)
        scale = np.where(constant, 1.0, std)
        if not np.all(np.isfinite(scale)):
            raise NonFiniteError("feature statistics overflowed; rescale the descriptors")
        plain = cls(mean=mean, scale=scale)
        if metric == "standard":
            return plain
        if labels is None or len(labels) != arr.shape[0]:
            raise ShapeError(f"metric {metric!r} needs one label per sample")
        projection = _within_class_map(plain.transform(arr), labels)
        return cls(mean=mean, scale=scale, projection=projection)

    @classmethod
    def identity(cls, n_features: int) -> Standardizer:
        """A no-op standardiser (mean 0, scale 1)."""
        return cls(mean=np.zeros(n_features), scale=np.ones(n_features))

    def transform(self, X: FloatArray) -> FloatArray:
        """Standardise the rows of X (or a single vector) of ``n_features`` finite values.

        The input is not checked again (the façade validated it where it entered); the
        output is, because finite values far beyond the priors' range can overflow.
        """
        with np.errstate(over="ignore", invalid="ignore"):
            out: FloatArray = (X - self.mean) / self.scale
            if self.projection is not None:
                out = out @ self.projection
        if not np.all(np.isfinite(out)):
            raise NonFiniteError("standardised values are not finite (input too large)")
        return out


def _within_class_map(Z: FloatArray, labels: Sequence[str]) -> FloatArray:
    """The (d, d) whitening map of the within-class covariance of standardised rows Z."""
    y = np.asarray([str(v) for v in labels])
    centred = Z.copy()
    for c in np.unique(y):
        rows = y == c
        centred[rows] -= Z[rows].mean(axis=0)
    within = centred.T @ centred / Z.shape[0]
    var, axes = np.linalg.eigh(within)
    var = np.maximum(var, 0.0)
    spread = (1.0 - WHITEN_SHRINKAGE) * var + WHITEN_SHRINKAGE * float(var.mean())
    # An axis along which the prior set does not vary at all (constant features, or more
    # features than prior samples) carries no evidence for a weight: it keeps weight 1, as
    # the standardiser treats constant features, instead of the largest amplification.
    total = (Z @ axes).var(axis=0)
    flat = total <= 1e-12 * max(float(total.max()), 1e-300)
    tiny = 1e-12 * max(float(spread.max()), 1e-300)
    spread = np.where(flat | (spread <= tiny), 1.0, spread)
    projection: FloatArray = axes / np.sqrt(spread)
    return projection
