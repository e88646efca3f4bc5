"""Which descriptor blocks exist and the few parameters they take.

The block names and their order live here, apart from the blocks' code, so the
configuration can be checked (and a node parameter refused) without computing anything.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Final

import numpy as np
from tactile_common.layout import FRAME_RATE_HZ, N_PAC

from texture_features.errors import ConfigError
from texture_features.names import known_subset
from texture_features.signals import FloatArray

BLOCKS: Final[tuple[str, ...]] = (
    "pac_hjorth",
    "electrode_hjorth",
    "electrode_mean_hjorth",
    "pdc_hjorth",
    "pac_envelope_hjorth",
    "pac_bands",
    "pdc_levels",
    "electrode_levels",
    "electrode_activity_pattern",
    "derivatives",
    "thermal",
    "cross_finger",
)
"""Every block the core can compute, in the order they are concatenated."""

PAPER_BLOCKS: Final[tuple[str, ...]] = ("pac_hjorth", "electrode_hjorth", "cross_finger")
"""The blocks of method.md section 6 (Kaboli et al. 2015)."""

DEFAULT_BLOCKS: Final[tuple[str, ...]] = (
    "pac_hjorth",
    "electrode_hjorth",
    "pdc_hjorth",
    "pac_bands",
    "pdc_levels",
    "cross_finger",
)
"""Default set, chosen by 5-fold CV on the real dataset (docs/features.md)."""


@dataclass(frozen=True)
class DescriptorConfig:
    """Which blocks to compute and their few parameters.

    ``log_floor`` is added inside every logarithm (activities, band powers,
    rates), in counts squared or counts per second, so flat signals and empty
    bands give a finite value instead of -inf.
    """

    blocks: tuple[str, ...] = DEFAULT_BLOCKS
    frame_rate_hz: float = FRAME_RATE_HZ
    pac_bands: int = 16
    pac_band_low_hz: float = 10.0
    pac_band_high_hz: float = 1100.0
    log_floor: float = 1e-3
    level_edge_frames: int = 10

    def __post_init__(self) -> None:
        blocks = known_subset(self.blocks, BLOCKS, "descriptor block", ConfigError)
        if not blocks:
            raise ConfigError("descriptor config needs at least one block")
        object.__setattr__(self, "blocks", blocks)
        if not (math.isfinite(self.frame_rate_hz) and self.frame_rate_hz > 0):
            raise ConfigError(f"frame_rate_hz must be positive, got {self.frame_rate_hz}")
        if self.pac_bands < 1:
            raise ConfigError(f"pac_bands must be at least 1, got {self.pac_bands}")
        nyquist = self.pac_rate_hz / 2.0
        if not (0.0 < self.pac_band_low_hz < self.pac_band_high_hz <= nyquist):
            raise ConfigError(
                "PAC bands need 0 < pac_band_low_hz < pac_band_high_hz <= "
                f"{nyquist:g} Hz (PAC Nyquist), got {self.pac_band_low_hz:g}.."
                f"{self.pac_band_high_hz:g}"
            )
        if not (math.isfinite(self.log_floor) and self.log_floor > 0):
            raise ConfigError(f"log_floor must be positive, got {self.log_floor}")
        if self.level_edge_frames < 1:
            raise ConfigError(f"level_edge_frames must be >= 1, got {self.level_edge_frames}")

    @property
    def pac_rate_hz(self) -> float:
        """PAC sampling rate: 22 samples per frame."""
        return self.frame_rate_hz * N_PAC

    @property
    def pac_band_edges(self) -> tuple[float, ...]:
        """Log-spaced PAC band edges in Hz, pac_bands + 1 values (cached per setting)."""
        return _band_edges(self.pac_band_low_hz, self.pac_band_high_hz, self.pac_bands)

    @property
    def pac_band_edges_hz(self) -> FloatArray:
        """pac_band_edges as an array."""
        return np.array(self.pac_band_edges)


@lru_cache(maxsize=16)
def _band_edges(low_hz: float, high_hz: float, n_bands: int) -> tuple[float, ...]:
    return tuple(float(e) for e in np.geomspace(low_hz, high_hz, n_bands + 1))


DEFAULT_CONFIG: Final[DescriptorConfig] = DescriptorConfig()
