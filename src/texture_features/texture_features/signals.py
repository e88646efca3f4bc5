"""Signal statistics the descriptor blocks are built from, on float64 numpy arrays.

Hjorth parameters (Hjorth 1970), Pearson correlation, percentiles, band powers of a
periodic-Hann periodogram, level differences and mean absolute rates. Every function
returns 0 rather than NaN for a flat or too short signal, so a descriptor is finite for
any finite window. The inputs are trusted: a window is checked once, where it enters
(see :mod:`texture_features.descriptors`), and these functions add no checks of their own.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache
from typing import Final

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

_FLAT_VARIANCE: Final[float] = 1e-18
"""Variances (counts squared) at or below this are treated as a flat signal."""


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


def hjorth_rows(
    x: FloatArray, rate_hz: float, *, centred: bool = False
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Hjorth activity, mobility and complexity along the last axis of x.

    Differences are scaled by the sampling rate, so mobility is in Hz.
    Mobility is 0 for a flat signal (variance <= 1e-18) and complexity is 0
    where either mobility is 0; signals shorter than 2 or 3 samples give 0 for
    the quantities they cannot define. ``centred`` says x already has zero mean
    per row (saves a copy).
    """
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


def hjorth(s: FloatArray, rate_hz: float, *, centred: bool = False) -> tuple[float, float, float]:
    """Hjorth activity (variance), mobility (Hz) and complexity of one 1-D signal.

    Same definitions and guards as hjorth_rows, in scalar arithmetic: on one
    signal that is cheaper than hjorth_rows' array temporaries.
    """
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

    The same values as ``np.percentile(x, qs, axis=-1)`` (bit for bit on the real
    dataset) from one partition at the needed ranks; measured with numpy 2.4 on
    the real trials' (19, 800) electrode blocks it takes 390 µs to np.percentile's
    540, and 70 to 150 µs on one 800-frame channel.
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


def band_powers(
    x: FloatArray, rate_hz: float, edges: Sequence[float] | FloatArray, *, centred: bool = False
) -> FloatArray:
    """Power of x in each band: periodic-Hann periodogram density summed times df.

    Equals scipy.signal.periodogram(x, fs, window="hann", detrend="constant",
    scaling="density") integrated over each band, in counts squared. ``centred``
    says x already has zero mean (the descriptor's PAC).
    """
    centred_x = x if centred else x - x.mean()
    bands = tuple(float(v) for v in edges)
    n = centred_x.size
    window, _ = _hann(n)
    idx, factor = _band_weights(n, float(rate_hz), bands)
    spec = np.fft.rfft(centred_x * window)
    power = np.square(spec.real)
    power += np.square(spec.imag)
    power *= factor
    return np.bincount(idx, weights=power, minlength=len(bands) - 1).astype(np.float64)


def edge_level(x: FloatArray, edge_frames: int) -> float:
    """Mean of the last edge_frames samples minus the mean of the first ones."""
    k = min(edge_frames, x.shape[-1])
    return float(x[-k:].mean() - x[:k].mean())


def mean_abs_rate(x: FloatArray, rate_hz: float) -> float:
    """Mean absolute first difference over all of x, times the rate (0 below 2 samples)."""
    if x.shape[-1] < 2:
        return 0.0
    return float(np.abs(x[..., 1:] - x[..., :-1]).mean() * rate_hz)
