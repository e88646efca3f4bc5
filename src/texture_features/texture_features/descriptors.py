"""Descriptor core: one fixed-length vector per sliding trial (method.md section 6).

Input is a trial window of shape (n_frames, n_fingers, 44) in the shared BioTac
column order, for 1 to 5 sliding fingers. Per-finger blocks are computed for
every sliding finger and averaged over the fingers; cross-finger blocks are
averaged over finger pairs and are 0 for a single finger. The dimension
therefore depends only on the configuration, never on which or how many
fingers slid, so simulated two-finger trials and real one-finger trials share
one feature space.

Every physical channel (tdc, tac, pdc, PAC, each electrode) is centred over
the window before anything else, and every block is either a spread, a
derivative statistic or a level difference inside the window, so a constant
offset per channel (raw ADC counts versus baseline-subtracted data) does not
change the descriptor. PAC is one physical channel: its 22 columns are
flattened to one 2.2 kHz signal and share one offset.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Final

import numpy as np
import numpy.typing as npt
from biotac_driver_sim.layout import (
    ELECTRODES,
    FRAME_RATE_HZ,
    N_COLUMNS,
    N_ELECTRODES,
    N_FINGERS,
    N_PAC,
    PAC,
    PDC,
    TAC,
    TDC,
)

from texture_features.errors import ConfigError, WindowError

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

_FLAT_VARIANCE: Final[float] = 1e-18
"""Variances (counts squared) at or below this are treated as a flat signal."""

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
        blocks = tuple(self.blocks)
        object.__setattr__(self, "blocks", blocks)
        if not blocks:
            raise ConfigError("descriptor config needs at least one block")
        unknown = [b for b in blocks if b not in BLOCKS]
        if unknown:
            raise ConfigError(
                f"unknown descriptor block(s) {', '.join(map(repr, unknown))}; "
                f"known blocks: {', '.join(BLOCKS)}"
            )
        if len(set(blocks)) != len(blocks):
            raise ConfigError(f"descriptor blocks repeated: {blocks}")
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
        ordered = tuple(b for b in BLOCKS if b in blocks)
        object.__setattr__(self, "blocks", ordered)

    @property
    def pac_rate_hz(self) -> float:
        """PAC sampling rate: 22 samples per frame."""
        return self.frame_rate_hz * N_PAC

    @property
    def pac_band_edges_hz(self) -> FloatArray:
        """Log-spaced PAC band edges, pac_bands + 1 values."""
        return np.array(_band_edges(self.pac_band_low_hz, self.pac_band_high_hz, self.pac_bands))


@lru_cache(maxsize=16)
def _band_edges(low_hz: float, high_hz: float, n_bands: int) -> tuple[float, ...]:
    return tuple(float(e) for e in np.geomspace(low_hz, high_hz, n_bands + 1))


DEFAULT_CONFIG: Final[DescriptorConfig] = DescriptorConfig()


# ---------------------------------------------------------------- primitives


def _ratio(num: FloatArray, den: FloatArray) -> FloatArray:
    """num / den, 0 where den is 0, so flat signals give 0 instead of NaN."""
    out = np.zeros(np.broadcast(num, den).shape)
    np.divide(num, den, out=out, where=den > 0)
    return out


def _dot(a: FloatArray, b: FloatArray) -> float:
    """Inner product without BLAS: OpenBLAS threads a 17,600-sample dot, which costs
    more than it saves and competes with the node's other threads for the cores."""
    return float(np.einsum("i,i->", a, b))


def _centred_variance(d: FloatArray) -> FloatArray:
    """Population variance along the last axis, centring d in place (two-pass).

    Centring in place keeps the number of large temporaries down: on a
    17,600-sample PAC window the allocations, not the arithmetic, dominate.
    """
    n = d.shape[-1]
    if n == 0:
        return np.zeros(d.shape[:-1])
    d -= d.mean(axis=-1, keepdims=True)
    return np.asarray(np.einsum("...i,...i->...", d, d) / n, dtype=np.float64)


def hjorth_rows(x: FloatArray, rate_hz: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Hjorth activity, mobility and complexity along the last axis of x.

    Differences are scaled by the sampling rate, so mobility is in Hz.
    Mobility is 0 for a flat signal (variance <= 1e-18) and complexity is 0
    where either mobility is 0; signals shorter than 2 or 3 samples give 0 for
    the quantities they cannot define.
    """
    x = np.asarray(x, dtype=np.float64)
    return _hjorth_rows(x, rate_hz, centred=False)


def _hjorth_rows(
    x: FloatArray, rate_hz: float, *, centred: bool
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """hjorth_rows; ``centred`` says x already has zero mean per row (saves a copy)."""
    if centred:
        v0 = np.asarray(np.einsum("...i,...i->...", x, x) / x.shape[-1], dtype=np.float64)
    else:
        v0 = _centred_variance(x.copy())
    d1 = np.subtract(x[..., 1:], x[..., :-1])
    d1 *= rate_hz
    # differences of the centred d1 equal those of d1: centre it in place and reuse it
    v1 = _centred_variance(d1)
    d2 = np.subtract(d1[..., 1:], d1[..., :-1])
    d2 *= rate_hz
    v2 = _centred_variance(d2)
    v0 = np.where(v0 > _FLAT_VARIANCE, v0, 0.0)
    v1 = np.where(v1 > _FLAT_VARIANCE, v1, 0.0)
    mobility = np.sqrt(_ratio(v1, v0))
    mobility_d1 = np.sqrt(_ratio(v2, v1))
    complexity = _ratio(mobility_d1, mobility)
    return v0, mobility, complexity


def hjorth(signal: npt.ArrayLike, rate_hz: float) -> tuple[float, float, float]:
    """Hjorth activity (variance), mobility (Hz) and complexity of one signal.

    Same definitions and guards as hjorth_rows, on a single signal.
    """
    return _hjorth_1d(np.asarray(signal, dtype=np.float64).reshape(-1), rate_hz, centred=False)


def _hjorth_1d(s: FloatArray, rate_hz: float, *, centred: bool) -> tuple[float, float, float]:
    """hjorth; ``centred`` says s already has zero mean (saves a copy)."""
    if s.size == 0:
        return 0.0, 0.0, 0.0
    v0 = _dot(s, s) / s.size if centred else float(_centred_variance(s.copy()))
    d1 = np.subtract(s[1:], s[:-1])
    d1 *= rate_hz
    v1 = float(_centred_variance(d1))
    d2 = np.subtract(d1[1:], d1[:-1])
    d2 *= rate_hz
    v2 = float(_centred_variance(d2))
    v0 = v0 if v0 > _FLAT_VARIANCE else 0.0
    v1 = v1 if v1 > _FLAT_VARIANCE else 0.0
    mobility = math.sqrt(v1 / v0) if v0 > 0 else 0.0
    mobility_d1 = math.sqrt(v2 / v1) if v1 > 0 else 0.0
    complexity = mobility_d1 / mobility if mobility > 0 else 0.0
    return v0, mobility, complexity


def percentiles(x: FloatArray, qs: tuple[float, ...]) -> FloatArray:
    """Percentiles along the last axis, numpy's default linear interpolation.

    A partition-based equivalent of ``np.percentile(x, qs, axis=-1)``, several
    times faster on the (19, 800) electrode block.
    """
    n = x.shape[-1]
    pos = np.asarray(qs, dtype=np.float64) / 100.0 * (n - 1)
    lo = np.floor(pos).astype(np.int64)
    hi = np.minimum(lo + 1, n - 1)
    part = np.partition(x, np.unique(np.concatenate([lo, hi])), axis=-1)
    frac = pos - lo
    out = part[..., lo] + (part[..., hi] - part[..., lo]) * frac
    return np.asarray(np.moveaxis(out, -1, 0), dtype=np.float64)


def pearson(a: FloatArray, b: FloatArray) -> float:
    """Pearson correlation, 0 when either signal is flat."""
    ac = a - a.mean()
    bc = b - b.mean()
    saa = _dot(ac, ac)
    sbb = _dot(bc, bc)
    if saa <= _FLAT_VARIANCE * a.size or sbb <= _FLAT_VARIANCE * b.size:
        return 0.0
    return float(np.clip(_dot(ac, bc) / math.sqrt(saa * sbb), -1.0, 1.0))


@lru_cache(maxsize=64)
def _hann(n: int) -> tuple[FloatArray, float]:
    """Periodic Hann window of n samples and its energy (cached per length)."""
    window = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)
    window.setflags(write=False)
    return window, _dot(window, window)


@lru_cache(maxsize=64)
def _band_weights(n: int, rate_hz: float, edges: tuple[float, ...]) -> tuple[IntArray, FloatArray]:
    """Per rfft bin of n samples: its band index and the factor turning |X|^2 into power.

    Band b holds bins with edges[b] <= f < edges[b+1]; the last band also holds
    f == edges[-1]. The factor is the one-sided periodogram density scaling
    times df (0 for bins outside every band, which then count for band 0).
    """
    _, wss = _hann(n)
    freqs = np.fft.rfftfreq(n, 1.0 / rate_hz)
    e = np.asarray(edges)
    idx = (np.searchsorted(e, freqs, side="right") - 1).astype(np.int64)
    idx[freqs == e[-1]] = len(e) - 2
    outside = (freqs < e[0]) | (freqs > e[-1])
    factor = np.full(freqs.size, 2.0)
    factor[0] = 1.0
    if n % 2 == 0:
        factor[-1] = 1.0
    factor *= 1.0 / (wss * n) if wss > 0 else 0.0
    factor[outside] = 0.0
    idx[outside] = 0
    idx.setflags(write=False)
    factor.setflags(write=False)
    return idx, factor


def band_powers(x: FloatArray, rate_hz: float, edges: FloatArray | tuple[float, ...]) -> FloatArray:
    """Power of x in each band: periodic-Hann periodogram density summed times df.

    Equals scipy.signal.periodogram(x, fs, window="hann", detrend="constant",
    scaling="density") integrated over each band, in counts squared.
    """
    return _band_powers(x - x.mean(), rate_hz, tuple(float(v) for v in edges))


def _band_powers(centred: FloatArray, rate_hz: float, edges: tuple[float, ...]) -> FloatArray:
    """band_powers of a signal that already has zero mean (the descriptor's PAC)."""
    n = centred.size
    window, _ = _hann(n)
    idx, factor = _band_weights(n, float(rate_hz), edges)
    spec = np.fft.rfft(centred * window)
    power = np.square(spec.real)
    power += np.square(spec.imag)
    power *= factor
    return np.bincount(idx, weights=power, minlength=len(edges) - 1).astype(np.float64)


def edge_level(x: FloatArray, edge_frames: int) -> float:
    """Mean of the last edge_frames samples minus the mean of the first ones."""
    k = min(edge_frames, x.shape[-1])
    return float(x[-k:].mean() - x[:k].mean())


# ---------------------------------------------------------------- per finger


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
        return _hjorth_rows(self.ele, self.config.frame_rate_hz, centred=True)

    @cached_property
    def ele_mean(self) -> FloatArray:
        return np.asarray(self.ele.mean(axis=0), dtype=np.float64)

    @cached_property
    def pac_envelope(self) -> FloatArray:
        """Per-frame RMS of PAC about its window mean (100 Hz)."""
        ms = (self.pac.reshape(self.n, N_PAC) ** 2).mean(axis=1)
        return np.asarray(np.sqrt(ms), dtype=np.float64)

    def hjorth_block(self, x: FloatArray, rate_hz: float, centred: bool = False) -> FloatArray:
        a, m, c = _hjorth_1d(x, rate_hz, centred=centred)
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
    edges = _band_edges(cfg.pac_band_low_hz, cfg.pac_band_high_hz, cfg.pac_bands)
    return f.log(_band_powers(f.pac, cfg.pac_rate_hz, edges))


def _pdc_levels(f: _Finger) -> FloatArray:
    spread = _spread_levels(f.pdc)
    return np.append(spread, edge_level(f.pdc, f.config.level_edge_frames))


def _electrode_levels(f: _Finger) -> FloatArray:
    p5, p95 = percentiles(f.ele, (5.0, 95.0))
    return np.asarray(p95 - p5, dtype=np.float64)


def _electrode_activity_pattern(f: _Finger) -> FloatArray:
    la = f.log(f.ele_hjorth[0])
    return np.asarray(la - la.mean(), dtype=np.float64)


def _mean_abs_rate(x: FloatArray, rate_hz: float) -> float:
    if x.shape[-1] < 2:
        return 0.0
    return float(np.abs(x[..., 1:] - x[..., :-1]).mean() * rate_hz)


def _derivatives(f: _Finger) -> FloatArray:
    cfg = f.config
    rates = [
        _mean_abs_rate(f.pac, cfg.pac_rate_hz),
        _mean_abs_rate(f.pdc, cfg.frame_rate_hz),
        _mean_abs_rate(f.ele, cfg.frame_rate_hz),
    ]
    return f.log(np.array(rates))


def _thermal(f: _Finger) -> FloatArray:
    k = f.config.level_edge_frames
    out = []
    for s in (f.tdc, f.tac):
        p5, p95 = percentiles(s, (5.0, 95.0))
        out += [edge_level(s, k), float(p95 - p5)]
    return np.array(out)


# -------------------------------------------------------------- cross finger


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


# ------------------------------------------------------------------- names


def _hjorth_names(prefix: str) -> tuple[str, ...]:
    return (f"{prefix}_log_activity", f"{prefix}_mobility", f"{prefix}_complexity")


def _band_names(config: DescriptorConfig) -> tuple[str, ...]:
    e = config.pac_band_edges_hz
    return tuple(
        f"pac_band{k:02d}_{e[k]:.4g}_{e[k + 1]:.4g}hz_log_power" for k in range(config.pac_bands)
    )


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


# -------------------------------------------------------------------- core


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


def compute_descriptor(
    window: npt.ArrayLike,
    config: DescriptorConfig = DEFAULT_CONFIG,
    *,
    context: str = "window",
) -> FloatArray:
    """Descriptor of one trial window (n_frames, n_fingers, 44); see the module doc."""
    w = validate_window(window, context)
    fingers = [_Finger(w[:, i, :], config) for i in range(w.shape[1])]
    parts: list[FloatArray] = []
    for block in config.blocks:
        if block == "cross_finger":
            parts.append(_cross_finger(fingers))
        else:
            fn = _PER_FINGER[block]
            parts.append(np.mean([fn(f) for f in fingers], axis=0))
    out = np.concatenate(parts)
    if not np.isfinite(out).all():
        raise WindowError(f"{context}: descriptor is not finite (values too large?)")
    return out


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
