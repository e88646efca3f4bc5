"""Descriptor core: one fixed-length vector per sliding trial (method.md section 6).

Input is a trial window of shape (n_frames, n_fingers, 44) in the shared BioTac
column order, for 1 to 5 sliding fingers. Per-finger blocks are computed for
every sliding finger and averaged over the fingers; cross-finger blocks are
averaged over finger pairs and are 0 for a single finger. The dimension
therefore depends only on the configuration, never on which or how many
fingers slid, so simulated two-finger trials and real one-finger trials share
one feature space.

This module is the package's descriptor interface. The pieces live by what they do:
:mod:`texture_features.descriptor_config` (which blocks, their parameters),
:mod:`texture_features.blocks` (what each block computes and its value names) and
:mod:`texture_features.signals` (the signal statistics). A window is checked once,
where it enters: ``compute_descriptor`` checks any array; the sources (assembler,
dataset and CSV readers) check their frames as they read them, and their
TrialWindows go through ``window_descriptor`` unchecked.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import numpy.typing as npt
from tactile_common.layout import N_COLUMNS, N_FINGERS

from texture_features.blocks import block_names, block_of_names, block_values, descriptor_names
from texture_features.descriptor_config import (
    BLOCKS,
    DEFAULT_BLOCKS,
    DEFAULT_CONFIG,
    PAPER_BLOCKS,
    DescriptorConfig,
)
from texture_features.errors import WindowError
from texture_features.signals import FloatArray

__all__ = [
    "BLOCKS",
    "DEFAULT_BLOCKS",
    "DEFAULT_CONFIG",
    "PAPER_BLOCKS",
    "DescriptorConfig",
    "DescriptorExtractor",
    "block_names",
    "block_of_names",
    "compute_descriptor",
    "descriptor_names",
    "validate_window",
    "window_descriptor",
]


def validate_window(window: npt.ArrayLike, context: str = "window") -> FloatArray:
    """The window as float64 (n_frames, n_fingers, 44), or a WindowError naming context."""
    try:
        w = np.asarray(window, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise WindowError(f"{context}: not a numeric array ({exc})") from None
    if w.ndim != 3 or w.shape[2] != N_COLUMNS:
        raise WindowError(
            f"{context}: expected shape (n_frames, n_fingers, {N_COLUMNS}), got {w.shape}"
        )
    if not 1 <= w.shape[1] <= N_FINGERS:
        raise WindowError(f"{context}: expected 1 to {N_FINGERS} fingers, got {w.shape[1]}")
    if w.shape[0] == 0:
        raise WindowError(f"{context}: empty window (no frames)")
    if not np.isfinite(w).all():
        raise WindowError(f"{context}: window holds NaN or infinite values")
    return w


def window_descriptor(
    window: FloatArray, config: DescriptorConfig = DEFAULT_CONFIG, context: str = "window"
) -> FloatArray:
    """Descriptor of a window already checked: float64, (n >= 1, 1..5 fingers, 44), finite.

    Finite frames can still overflow (values near 1e300): that is refused here,
    naming context, since no input check could tell.
    """
    out = block_values(window, config)
    if not np.isfinite(out).all():
        raise WindowError(f"{context}: descriptor is not finite (values too large?)")
    return out


def compute_descriptor(
    window: npt.ArrayLike,
    config: DescriptorConfig = DEFAULT_CONFIG,
    *,
    context: str = "window",
) -> FloatArray:
    """Descriptor of any trial window (n_frames, n_fingers, 44), checked first."""
    return window_descriptor(validate_window(window, context), config, context)


class DescriptorExtractor:
    """Stateless descriptor extractor with its value names (estimator-style transform)."""

    def __init__(self, config: DescriptorConfig | None = None) -> None:
        self.config = DEFAULT_CONFIG if config is None else config
        self.names: tuple[str, ...] = descriptor_names(self.config)
        self.blocks: tuple[str, ...] = block_of_names(self.config)

    @property
    def dim(self) -> int:
        """Number of descriptor values."""
        return len(self.names)

    def transform(self, window: npt.ArrayLike, context: str = "window") -> FloatArray:
        """Descriptor of one window."""
        return compute_descriptor(window, self.config, context=context)

    def transform_many(self, windows: Iterable[npt.ArrayLike]) -> FloatArray:
        """Descriptors of several windows as an (n, dim) array."""
        rows = [self.transform(w, context=f"window {i}") for i, w in enumerate(windows)]
        if not rows:
            return np.zeros((0, self.dim))
        return np.vstack(rows)
