"""Input checks shared by the estimators, so every boundary fails the same clear way."""

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from transfer_learner.errors import ConfigError, LabelError, NonFiniteError, ShapeError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def _as_array(x: ArrayLike, name: str, ndim: int, n_features: int | None) -> FloatArray:
    """x as a finite float64 array of ``ndim`` (1: a vector (d,), 2: a matrix (n, d))."""
    kind, count, shape = (("vector", "values", "1-D") if ndim == 1
                          else ("matrix", "features", "2-D (n_samples, n_features)"))
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name} must be a numeric {kind}: {exc}") from None
    if arr.ndim != ndim:
        raise ShapeError(f"{name} must be {shape}, got shape {arr.shape}")
    if arr.shape[-1] == 0:
        raise ShapeError(f"{name} is empty" if ndim == 1 else f"{name} has no features")
    if n_features is not None and arr.shape[-1] != n_features:
        raise ShapeError(f"{name} has {arr.shape[-1]} {count}, expected {n_features}")
    if not np.isfinite(arr).all():
        bad = int(np.count_nonzero(~np.isfinite(arr)))
        raise NonFiniteError(f"{name} contains {bad} non-finite value(s) (NaN or inf)")
    return arr


def as_matrix(X: ArrayLike, name: str = "X", n_features: int | None = None) -> FloatArray:
    """Return X as a finite float64 matrix (n, d), with a clear error otherwise."""
    return _as_array(X, name, 2, n_features)


def as_vector(x: ArrayLike, name: str = "x", n_features: int | None = None) -> FloatArray:
    """Return x as a finite float64 vector (d,), with a clear error otherwise."""
    return _as_array(x, name, 1, n_features)


def as_labels(labels: Sequence[object], n: int, name: str = "labels") -> list[str]:
    """Return labels as a list of n valid label strings (see :func:`check_label`)."""
    if isinstance(labels, str | bytes):
        raise LabelError(f"{name} must be a sequence of strings, not a single string")
    try:
        seq = list(labels)
    except TypeError:
        raise LabelError(f"{name} must be a sequence of strings") from None
    if len(seq) != n:
        raise ShapeError(f"{name} has {len(seq)} entries, expected {n} (one per sample)")
    return [check_label(v, name) for v in seq]


def check_label(value: object, name: str = "label", max_length: int = 256) -> str:
    """Return a label as a non-empty, printable string of bounded length."""
    if isinstance(value, np.str_):
        value = str(value)
    if not isinstance(value, str):
        raise LabelError(f"{name} must be a string, got {type(value).__name__}")
    if not value.strip():
        raise LabelError(f"{name} must not be empty")
    if len(value) > max_length:
        raise LabelError(f"{name} is {len(value)} characters long, limit {max_length}")
    if not value.isprintable():
        raise LabelError(f"{name} {value!r} contains non-printable characters")
    return value


def positive_float(value: float, name: str) -> float:
    """Return value as a finite float > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0.0:
        raise ConfigError(f"{name} must be finite and > 0, got {value!r}")
    return v


def positive_grid(values: Sequence[float] | ArrayLike, name: str) -> FloatArray:
    """Return a non-empty 1-D grid of finite positive floats."""
    try:
        arr = np.asarray(values, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a sequence of numbers") from None
    if arr.size == 0:
        raise ConfigError(f"{name} must not be empty")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ConfigError(f"{name} must contain finite values > 0, got {arr.tolist()}")
    return arr


def bounded_grid(
    values: Sequence[float] | ArrayLike, name: str, item: str, lo: float, hi: float,
    hint: str = "",
) -> FloatArray:
    """Return a grid of finite floats, each in ``[lo, hi]``; ``item`` names one value.

    The message of a value outside says which one, the range, and ``hint`` (why, what to do).
    """
    arr = positive_grid(values, name)
    bad = arr[(arr < lo) | (arr > hi)]
    if bad.size:
        raise ConfigError(
            f"{item} {float(bad[0])!r} is outside [{lo:g}, {hi:g}]" + (f": {hint}" if hint else "")
        )
    return arr
