"""Statistics of the simulator's flat slide against the real recordings (no fitting).

The per-trial statistics themselves are ``experiments.compare_real``'s; this module makes
goal-table rows of them (real quartiles, simulated median, inside?), adds the
within-material spreads and the two label-free statistics of the high PAC band (how much
of it is texture vibration rather than sensor noise), and splits the 20 materials into
the calibration and held-out halves. ``experiments.sim_calibration`` fits on them and
``experiments.sim_vs_real`` reports them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
from biotac_driver_sim.objects import ObjectLibrary
from numpy.typing import NDArray
from scipy import signal
from tactile_common.layout import N_PAC, PAC, PAC_RATE_HZ, PDC

from experiments.compare_real import TRIAL_STATISTICS, WELCH_SEGMENT, TrialStats

NAME: Final[str] = "sim-vs-real"
"""The run's name: it writes ``<out>/sim-vs-real.json`` and its figures, and names the
learning comparison ``sim-vs-real-learning``."""


def split(library: ObjectLibrary) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(calibration materials, held-out materials): odd and even dataset numbers."""
    names = library.names()
    return names[0::2], names[1::2]


def quartiles(values: Sequence[float]) -> tuple[float, float, float]:
    q1, q2, q3 = np.percentile(np.asarray(values, dtype=np.float64), [25, 50, 75])
    return float(q1), float(q2), float(q3)


def table_row(name: str, real: Sequence[float], sim: Sequence[float]) -> dict[str, Any]:
    """Real quartiles, simulated median and quartiles of one statistic, and inside?"""
    r25, r50, r75 = quartiles(real)
    s25, s50, s75 = quartiles(sim)
    return {
        "name": name, "real_q25": r25, "real_median": r50, "real_q75": r75,
        "sim_q25": s25, "sim_median": s50, "sim_q75": s75,
        "inside_iqr": bool(r25 <= s50 <= r75),
    }


def statistics_table(
    real: Sequence[TrialStats], sim: Sequence[TrialStats]
) -> list[dict[str, Any]]:
    """One row per statistic: real quartiles, simulated median and quartiles, inside?"""
    return [table_row(name, [value(t) for t in real], [value(t) for t in sim])
            for name, value in TRIAL_STATISTICS]


WITHIN_MATERIAL_STATISTICS: Final[tuple[tuple[str, str], ...]] = (
    ("within-material CV of PAC RMS", "pac_rms"),
    ("within-material CV of PDC contact delta", "pdc_delta"),
)
"""Trial-to-trial spread inside one material: (name, TrialStats field); one value per
material, the coefficient of variation (std / mean) of the field over its trials. Part of
the goal table (the touch-down force and relaxation spreads are fitted on them)."""


def within_material_cv(stats: Sequence[TrialStats], key: str) -> list[float]:
    """Per material (in order of first appearance) the coefficient of variation of
    ``key`` over its trials; materials with fewer than two trials are left out."""
    by_label: dict[str, list[float]] = {}
    for t in stats:
        by_label.setdefault(t.label, []).append(float(getattr(t, key)))
    return [float(np.std(v, ddof=1) / np.mean(v)) for v in by_label.values()
            if len(v) > 1 and np.mean(v) > 0]


def within_material_table(
    real: Sequence[TrialStats], sim: Sequence[TrialStats],
    which: Sequence[tuple[str, str]] = WITHIN_MATERIAL_STATISTICS,
) -> list[dict[str, Any]]:
    """Rows like :func:`statistics_table`'s, over materials instead of trials: the real
    quartiles of the per-material spread against the simulated ones."""
    return [table_row(name, within_material_cv(real, key), within_material_cv(sim, key))
            for name, key in which]


def group_spread(values: NDArray[np.float64], groups: NDArray[Any]
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(variance of the group means, mean within-group variance), per column of ``values``
    (axis 0 is the trials): their ratio is how far a cue alone tells the groups apart,
    about 1/n for n trials per group when the groups do not differ."""
    parts = [values[groups == g] for g in np.unique(groups)]
    return (np.asarray(np.var([p.mean(axis=0) for p in parts], axis=0, ddof=1)),
            np.asarray(np.mean([p.var(axis=0, ddof=1) for p in parts], axis=0)))


def electrode_medians(stats: Sequence[TrialStats]) -> NDArray[np.float64]:
    """Median |delta| of each electrode over ``stats``."""
    out: NDArray[np.float64] = np.median([t.electrode_delta for t in stats], axis=0)
    return out


# ---- how much of the high-band PAC power is texture rather than noise (no labels) --------
FLATNESS_BAND_HZ: Final[tuple[float, float]] = (100.0, 1100.0)
"""Band whose spectral flatness is measured: the 100-1100 Hz power fraction's band."""
HIGH_BAND_HZ: Final[tuple[float, float]] = (455.0, 1099.0)
"""The descriptor's high PAC bands (455-1100 Hz), whose power follows the force or not."""
FOLLOW_WINDOW_FRAMES: Final[int] = 25
"""Windows of 0.25 s over which high-band power and PDC are averaged."""
FOLLOW_SKIP_FRAMES: Final[int] = 50
"""The first 0.5 s (touch-down transient) is left out."""
FOLLOW_MIN_PDC: Final[float] = 3.0
"""Windows whose mean PDC offset is below this many counts are left out (log of ~0)."""


def pac_flatness(stats: TrialStats) -> float:
    """Spectral flatness (geometric over arithmetic mean of the PSD) of PAC over
    ``FLATNESS_BAND_HZ``: near 1 for white sensor noise, lower the more of the band's
    power is texture vibration and resonance peaks."""
    freqs = np.fft.rfftfreq(WELCH_SEGMENT, 1.0 / PAC_RATE_HZ)
    band = stats.psd[(freqs >= FLATNESS_BAND_HZ[0]) & (freqs < FLATNESS_BAND_HZ[1])]
    band = np.maximum(band, 1e-12)
    return float(np.exp(np.mean(np.log(band))) / np.mean(band))


_HIGH_SOS: Final[NDArray[np.float64]] = signal.butter(
    4, HIGH_BAND_HZ, btype="bandpass", fs=PAC_RATE_HZ, output="sos")


def high_band_force_slope(frames: NDArray[np.float64]) -> float:
    """Log-log slope of the 455-1100 Hz PAC power against PDC over 0.25 s windows of one
    trial (offset frames, (n, 44)): 0 if that power is sensor noise, which does not follow
    the relaxing contact, about 1 if it is texture vibration (power ∝ force). NaN with
    fewer than five usable windows."""
    pac = frames[:, PAC].ravel()
    high = signal.sosfiltfilt(_HIGH_SOS, pac - pac.mean())
    n = (frames.shape[0] - FOLLOW_SKIP_FRAMES) // FOLLOW_WINDOW_FRAMES
    if n < 5:
        return math.nan
    start = FOLLOW_SKIP_FRAMES
    stop = start + n * FOLLOW_WINDOW_FRAMES
    power = (high[start * N_PAC : stop * N_PAC] ** 2).reshape(n, -1).mean(axis=1)
    pdc = frames[start:stop, PDC].reshape(n, -1).mean(axis=1)
    keep = (pdc > FOLLOW_MIN_PDC) & (power > 0)
    if keep.sum() < 5:
        return math.nan
    return float(np.polyfit(np.log(pdc[keep]), np.log(power[keep]), 1)[0])


RELAXATION_START_FRAMES: Final[tuple[int, int]] = (30, 100)
"""0.3-1 s after touch-down: the press before it relaxes (the PDC rise is over)."""
RELAXATION_END_FRAMES: Final[int] = 100
"""The last second of the trial."""


def pdc_relaxation(frames: NDArray[np.float64]) -> float:
    """PDC offset over the last second over that at 0.3-1 s (offset frames, (n, 44)): how
    much of the press the held indentation keeps (about 0 on the real wood, board and
    paper, a half on the foams and piles)."""
    start = float(frames[slice(*RELAXATION_START_FRAMES), PDC].mean())
    end = float(frames[-RELAXATION_END_FRAMES:, PDC].mean())
    return end / max(start, 1.0)


@dataclass(frozen=True)
class VibrationStats:
    """The label-free statistics of the noise/vibration split of one trial."""

    label: str
    flatness: float
    force_slope: float


def vibration_stats(stats: TrialStats, frames: NDArray[np.float64]) -> VibrationStats:
    return VibrationStats(stats.label, pac_flatness(stats), high_band_force_slope(frames))


VIBRATION_STATISTICS: Final[tuple[tuple[str, str], ...]] = (
    ("PAC spectral flatness 100-1100 Hz", "flatness"),
    ("455-1100 Hz PAC power vs PDC within a trial (log-log slope)", "force_slope"),
)
"""(name, VibrationStats field): how much of the high-band PAC power is texture vibration;
part of the goal table (the vibration gain and PAC noise are fitted on them)."""


def vibration_table(
    real: Sequence[VibrationStats], sim: Sequence[VibrationStats]
) -> list[dict[str, Any]]:
    """Rows like :func:`statistics_table`'s for ``VIBRATION_STATISTICS`` (trials whose
    value is undefined left out)."""
    return [table_row(name, defined_values(real, key), defined_values(sim, key))
            for name, key in VIBRATION_STATISTICS]


def defined_values(stats: Sequence[VibrationStats], key: str) -> list[float]:
    values = [float(getattr(t, key)) for t in stats]
    return [v for v in values if math.isfinite(v)]
