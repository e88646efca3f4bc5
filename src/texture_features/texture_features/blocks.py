"""The descriptor blocks: what each computes from one finger (or a finger pair), and its names.

Every physical channel (tdc, tac, pdc, PAC, each electrode) is centred over the
window before anything else, and every block is either a spread, a derivative
statistic or a level difference inside the window, so a constant offset per
channel (raw ADC counts versus baseline-subtracted data) does not change the
descriptor. PAC is one physical channel: its 22 columns are flattened to one
2.2 kHz signal and share one offset. Per-finger blocks are averaged over the
sliding fingers; cross-finger blocks are averaged over finger pairs and are 0
for a single finger.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import cached_property
from typing import Final

import numpy as np
from tactile_common.layout import ELECTRODES, N_ELECTRODES, N_PAC, PAC, PDC, TAC, TDC

from texture_features.descriptor_config import BLOCKS, DEFAULT_CONFIG, DescriptorConfig
from texture_features.errors import ConfigError
from texture_features.signals import (
    FloatArray,
    band_powers,
    edge_level,
    hjorth,
    hjorth_rows,
    mean_abs_rate,
    pearson,
    percentiles,
)


class _Finger:
    """Centred signals of one finger, with shared intermediate results cached."""

    def __init__(self, frames: FloatArray, config: DescriptorConfig) -> None:
        self.config = config
        self.frames = frames
        self.n = frames.shape[0]

    def _centred(self, column: int) -> FloatArray:
        x = self.frames[:, column]
        return np.asarray(x - x.mean(), dtype=np.float64)

    @cached_property
    def pac(self) -> FloatArray:
        """PAC as one signal at 2.2 kHz, mean removed."""
        pac = self.frames[:, PAC].reshape(-1)
        return np.asarray(pac - pac.mean(), dtype=np.float64)

    @cached_property
    def ele(self) -> FloatArray:
        """Electrodes as (19, n_frames), each mean removed."""
        ele = np.ascontiguousarray(self.frames[:, ELECTRODES].T)
        return np.asarray(ele - ele.mean(axis=1, keepdims=True), dtype=np.float64)

    @cached_property
    def pdc(self) -> FloatArray:
        return self._centred(PDC)

    @cached_property
    def tdc(self) -> FloatArray:
        return self._centred(TDC)

    @cached_property
    def tac(self) -> FloatArray:
        return self._centred(TAC)

    def log(self, x: FloatArray | float) -> FloatArray:
        return np.log(np.asarray(x, dtype=np.float64) + self.config.log_floor)

    @cached_property
    def ele_hjorth(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        return hjorth_rows(self.ele, self.config.frame_rate_hz, centred=True)

    @cached_property
    def ele_mean(self) -> FloatArray:
        return np.asarray(self.ele.mean(axis=0), dtype=np.float64)

    @cached_property
    def pac_envelope(self) -> FloatArray:
        """Per-frame RMS of PAC about its window mean (100 Hz)."""
        ms = (self.pac.reshape(self.n, N_PAC) ** 2).mean(axis=1)
        return np.asarray(np.sqrt(ms), dtype=np.float64)

    def hjorth_block(self, x: FloatArray, rate_hz: float, centred: bool = False) -> FloatArray:
        a, m, c = hjorth(x, rate_hz, centred=centred)
        return np.array([math.log(a + self.config.log_floor), m, c])


def _spread_levels(x: FloatArray) -> FloatArray:
    """(median - p5, p95 - p5) per column: contact level and range, offset-free."""
    p5, p50, p95 = percentiles(x, (5.0, 50.0, 95.0))
    return np.array([p50 - p5, p95 - p5])


def _pac_hjorth(f: _Finger) -> FloatArray:
    return f.hjorth_block(f.pac, f.config.pac_rate_hz, centred=True)


def _electrode_hjorth(f: _Finger) -> FloatArray:
    a, m, c = f.ele_hjorth
    return np.array([f.log(a).mean(), m.mean(), c.mean()])


def _electrode_mean_hjorth(f: _Finger) -> FloatArray:
    return f.hjorth_block(f.ele_mean, f.config.frame_rate_hz)


def _pdc_hjorth(f: _Finger) -> FloatArray:
    return f.hjorth_block(f.pdc, f.config.frame_rate_hz, centred=True)


def _pac_envelope_hjorth(f: _Finger) -> FloatArray:
    return f.hjorth_block(f.pac_envelope, f.config.frame_rate_hz)


def _pac_bands(f: _Finger) -> FloatArray:
    cfg = f.config
    return f.log(band_powers(f.pac, cfg.pac_rate_hz, cfg.pac_band_edges, centred=True))


def _pdc_levels(f: _Finger) -> FloatArray:
    spread = _spread_levels(f.pdc)
    return np.append(spread, edge_level(f.pdc, f.config.level_edge_frames))


def _electrode_levels(f: _Finger) -> FloatArray:
    p5, p95 = percentiles(f.ele, (5.0, 95.0))
    return np.asarray(p95 - p5, dtype=np.float64)


def _electrode_activity_pattern(f: _Finger) -> FloatArray:
    la = f.log(f.ele_hjorth[0])
    return np.asarray(la - la.mean(), dtype=np.float64)


def _derivatives(f: _Finger) -> FloatArray:
    cfg = f.config
    rates = [
        mean_abs_rate(f.pac, cfg.pac_rate_hz),
        mean_abs_rate(f.pdc, cfg.frame_rate_hz),
        mean_abs_rate(f.ele, cfg.frame_rate_hz),
    ]
    return f.log(np.array(rates))


def _thermal(f: _Finger) -> FloatArray:
    k = f.config.level_edge_frames
    out = []
    for s in (f.tdc, f.tac):
        p5, p95 = percentiles(s, (5.0, 95.0))
        out += [edge_level(s, k), float(p95 - p5)]
    return np.array(out)


def _cross_finger(fingers: list[_Finger]) -> FloatArray:
    """Mean pairwise correlation of electrode-mean signals and PAC envelopes."""
    if len(fingers) < 2:
        return np.zeros(2)
    ele_corr = []
    env_corr = []
    for i in range(len(fingers)):
        for j in range(i + 1, len(fingers)):
            ele_corr.append(pearson(fingers[i].ele_mean, fingers[j].ele_mean))
            env_corr.append(pearson(fingers[i].pac_envelope, fingers[j].pac_envelope))
    return np.array([np.mean(ele_corr), np.mean(env_corr)])


_PER_FINGER: Final[dict[str, Callable[[_Finger], FloatArray]]] = {
    "pac_hjorth": _pac_hjorth,
    "electrode_hjorth": _electrode_hjorth,
    "electrode_mean_hjorth": _electrode_mean_hjorth,
    "pdc_hjorth": _pdc_hjorth,
    "pac_envelope_hjorth": _pac_envelope_hjorth,
    "pac_bands": _pac_bands,
    "pdc_levels": _pdc_levels,
    "electrode_levels": _electrode_levels,
    "electrode_activity_pattern": _electrode_activity_pattern,
    "derivatives": _derivatives,
    "thermal": _thermal,
}


def block_values(window: FloatArray, config: DescriptorConfig) -> FloatArray:
    """The configured blocks of a checked float64 (n_frames >= 1, 1..5 fingers, 44) window."""
    fingers = [_Finger(window[:, i, :], config) for i in range(window.shape[1])]
    parts: list[FloatArray] = []
    for block in config.blocks:
        if block == "cross_finger":
            parts.append(_cross_finger(fingers))
        else:
            fn = _PER_FINGER[block]
            parts.append(np.mean([fn(f) for f in fingers], axis=0))
    return np.concatenate(parts)


# ------------------------------------------------------------------- names


def _hjorth_names(prefix: str) -> tuple[str, ...]:
    return (f"{prefix}_log_activity", f"{prefix}_mobility", f"{prefix}_complexity")


def _band_names(config: DescriptorConfig) -> tuple[str, ...]:
    e = config.pac_band_edges
    return tuple(
        f"pac_band{k:02d}_{e[k]:.4g}_{e[k + 1]:.4g}hz_log_power" for k in range(config.pac_bands)
    )


_ELECTRODE_IDS: Final[range] = range(1, N_ELECTRODES + 1)


def block_names(block: str, config: DescriptorConfig = DEFAULT_CONFIG) -> tuple[str, ...]:
    """Names of the values one block contributes under config."""
    fixed: dict[str, tuple[str, ...]] = {
        "pac_hjorth": _hjorth_names("pac"),
        "electrode_hjorth": _hjorth_names("electrode"),
        "electrode_mean_hjorth": _hjorth_names("electrode_mean"),
        "pdc_hjorth": _hjorth_names("pdc"),
        "pac_envelope_hjorth": _hjorth_names("pac_envelope"),
        "pdc_levels": ("pdc_median_minus_p5", "pdc_p95_minus_p5", "pdc_end_minus_start"),
        "electrode_levels": tuple(f"electrode{e}_p95_minus_p5" for e in _ELECTRODE_IDS),
        "electrode_activity_pattern": tuple(
            f"electrode{e}_relative_log_activity" for e in _ELECTRODE_IDS
        ),
        "derivatives": (
            "pac_log_mean_abs_rate",
            "pdc_log_mean_abs_rate",
            "electrode_log_mean_abs_rate",
        ),
        "thermal": (
            "tdc_end_minus_start",
            "tdc_p95_minus_p5",
            "tac_end_minus_start",
            "tac_p95_minus_p5",
        ),
        "cross_finger": ("cross_finger_electrode_mean_corr", "cross_finger_pac_envelope_corr"),
    }
    if block == "pac_bands":
        return _band_names(config)
    if block not in fixed:
        raise ConfigError(f"unknown descriptor block {block!r}; known blocks: {', '.join(BLOCKS)}")
    return fixed[block]


def descriptor_names(config: DescriptorConfig = DEFAULT_CONFIG) -> tuple[str, ...]:
    """One name per descriptor value, in order."""
    return tuple(name for block in config.blocks for name in block_names(block, config))


def block_of_names(config: DescriptorConfig = DEFAULT_CONFIG) -> tuple[str, ...]:
    """The block each descriptor value belongs to (same length as the names)."""
    return tuple(block for block in config.blocks for _ in block_names(block, config))
