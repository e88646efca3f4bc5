"""The simulator's flat-slide protocol against the real recordings, on held-out materials.

Run from the project root::

    python -m experiments.run sim-vs-real --out results      # or: make experiment NAME=sim-vs-real
    python -m experiments.sim_vs_real --fit                   # re-calibrate the sensor model
    python -m experiments.sim_vs_real --fit-vibration         # only the noise/vibration split

The real dataset (``../shared/datasets/biotac_slide_20_50``, read in place) has 20 flat
materials. The odd-numbered ones (1, 3, ..., 19: the library's "prior" role) are the
calibration half, the even-numbered ones (2, 4, ..., 20) the held-out half; the split was
fixed before any result was seen. ``--fit`` fits the flat-slide sensor constants
(``biotac_driver_sim.flat_slide.FlatSlideSensor``) to the calibration half and prints
them; the run compares the shipped constants with the real data on the held-out half,
statistic by statistic (those of ``docs/simulator.md``, computed by
``experiments.compare_real``), and writes ``<out>/sim-vs-real.json`` and two figures.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import sys
import time
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Final

import numpy as np
from biotac_driver_sim.flat_slide import (
    FlatSlideDraw,
    FlatSlideSensor,
    draw_flat_slide,
    sense_flat_slide,
)
from biotac_driver_sim.objects import ObjectLibrary, materials_library
from numpy.typing import NDArray
from scipy import signal
from tactile_common.layout import ELECTRODES, N_PAC, PAC, PAC_RATE_HZ, PDC
from texture_features.descriptors import DEFAULT_CONFIG, descriptor_names
from texture_features.trial import TrialWindow
from threadpoolctl import threadpool_limits

from biotac_driver_sim import flat_slide
from experiments import compare_real
from experiments.compare_real import (
    DEFAULT_DATA,
    TRIAL_STATISTICS,
    WELCH_SEGMENT,
    TrialStats,
    real_trials,
)
from experiments.datasets import DescriptorSet
from experiments.protocol import Protocol
from experiments.suite import CURVE_SPECS, RunContext, real_choose, real_data, run_curves

NAME: Final[str] = "sim-vs-real"
"""The run's name: it writes ``<out>/sim-vs-real.json`` and its figures, and names the
learning comparison ``sim-vs-real-learning``."""
DEFAULT_PER_MATERIAL: Final[int] = 20
"""Simulated flat-slide trials per material in the comparison (the real data has 50 per
material; 20 give stable medians in a few minutes)."""
FIT_PER_MATERIAL: Final[int] = 6
"""Simulated trials per calibration material at each step of the sensor fit (``--fit``)."""
TRACE_MATERIAL: Final[str] = "Cork"
"""The material whose real and simulated traces the figure shows side by side."""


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


def _electrode_medians(stats: Sequence[TrialStats]) -> NDArray[np.float64]:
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
    return [table_row(name, _defined(real, key), _defined(sim, key))
            for name, key in VIBRATION_STATISTICS]


def _defined(stats: Sequence[VibrationStats], key: str) -> list[float]:
    values = [float(getattr(t, key)) for t in stats]
    return [v for v in values if math.isfinite(v)]


# ---- calibration -------------------------------------------------------------------------
PAC_LOW_GRID_HZ: Final[tuple[float, ...]] = (2.0, 3.5, 6.0, 10.0)
DRAG_BANDWIDTH_GRID_HZ: Final[tuple[float, ...]] = (4.0, 8.0, 16.0, 32.0)
RELAXED_FRACTION_GRID: Final[tuple[float, ...]] = (0.1, 0.2, 0.35, 0.55)
RELAXATION_TIME_GRID_S: Final[tuple[float, ...]] = (1.0, 2.0, 4.0, 8.0)
CONTACT_GAIN_GRID: Final[tuple[float, ...]] = (0.0, 0.03, 0.1, 0.3)
STAGE_SHARE_GRID: Final[tuple[float, ...]] = (0.0, 0.25, 0.5, 0.75, 0.9, 1.0)
"""Shares of the force fluctuation that the stage imposes whatever the material."""
_SPECTRAL: Final[tuple[int, ...]] = (1, 2, 3, 4)
"""Rows of TRIAL_STATISTICS the band-pass and drag bandwidth are chosen on (mean
frequency and the three band fractions)."""
_CONTACT: Final[tuple[int, ...]] = (5, 6, 7, 8)
"""Rows the force relaxation is chosen on (PDC, largest electrode, count, mean std)."""


def _clip(name: str, value: float) -> float:
    low, high = flat_slide.PHYSICAL_RANGES[name]
    return float(np.clip(value, low, high))


def _friction_scale(library: ObjectLibrary, materials: Sequence[str]) -> float:
    """Median ``µk·(1 + stick_slip)`` of ``materials``: the friction term at a typical one."""
    return float(np.median([library[m].friction.kinetic * (1.0 + library[m].friction.stick_slip)
                            for m in materials]))


def with_stage_share(
    sensor: FlatSlideSensor, share: float, level: float, friction_scale: float
) -> FlatSlideSensor:
    """The drag constants giving relative force fluctuation ``level`` on a material of
    typical friction, ``share`` of it from the stage (independent of the material)."""
    return sensor.replace(
        stage_fluctuation=_clip("stage_fluctuation", share * level),
        drag_fluctuation=_clip("drag_fluctuation", (1.0 - share) * level / friction_scale),
    )


VIBRATION_GAIN_GRID: Final[tuple[float, ...]] = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 6.5, 7.0, 7.5, 8.0)
"""Texture-vibration gains the noise/vibration split tries."""


def _vibration_split(
    sensor: FlatSlideSensor, draws: Sequence[FlatSlideDraw],
    real_vib: Sequence[VibrationStats], fraction: tuple[float, float, float],
    gains: Sequence[float] = VIBRATION_GAIN_GRID,
) -> tuple[FlatSlideSensor, list[dict[str, float]]]:
    """For each of ``gains`` the PAC noise (bisection) that keeps the
    median 100-1100 Hz fraction at ``fraction[1]``; the gain scored on that fraction and
    the ``VIBRATION_STATISTICS`` medians against the real ones, ((sim - real) / IQR)²."""
    target_rows = vibration_table(real_vib, real_vib)

    def simulate(cand: FlatSlideSensor) -> tuple[float, list[VibrationStats]]:
        stats = []
        for d in draws:
            st, (offsets, _) = compare_real.trial_offsets(sense_flat_slide(d, sensor=cand))
            stats.append((st, offsets))
        got = float(np.median([st.band_fraction[2] for st, _ in stats]))
        return got, [vibration_stats(st, offsets) for st, offsets in stats]

    def z(value: float, q: tuple[float, float, float]) -> float:
        return (value - q[1]) / max(q[2] - q[0], 1e-6)

    best, best_cost, table = sensor, math.inf, []
    noise = sensor.pac_noise_counts
    for gain in gains:
        low, high = flat_slide.PHYSICAL_RANGES["pac_noise_counts"]
        for _ in range(12):
            cand = sensor.replace(vibration_gain=gain, pac_noise_counts=noise)
            got, vib = simulate(cand)
            if abs(math.log(got / fraction[1])) < 0.02:
                break
            if got > fraction[1]:
                high = noise
            else:
                low = noise
            noise = math.sqrt(low * high)
        rows = vibration_table(vib, vib)
        c = z(got, fraction) ** 2 + sum(
            z(r["sim_median"], (t["real_q25"], t["real_median"], t["real_q75"])) ** 2
            for r, t in zip(rows, target_rows, strict=True))
        table.append({"vibration_gain": gain, "pac_noise_counts": noise, "fraction": got,
                      **{key: r["sim_median"] for (_, key), r in
                         zip(VIBRATION_STATISTICS, rows, strict=True)}, "cost": c})
        print(f"vibration gain {gain:g}: PAC noise {noise:.2f}, fraction {got:.4f}, "
              + ", ".join(f"{key} {r['sim_median']:.3f} (real {t['real_median']:.3f})"
                          for (_, key), r, t in zip(VIBRATION_STATISTICS, rows, target_rows,
                                                    strict=True))
              + f", cost {c:.3f}", file=sys.stderr)
        if c < best_cost:
            best, best_cost = cand, c
    return best, table


def _real_vibration(
    real: Sequence[TrialStats], real_frames: Sequence[NDArray[np.float64]],
    materials: Sequence[str],
) -> tuple[list[VibrationStats], tuple[float, float, float]]:
    """The real trials' vibration statistics and 100-1100 Hz fraction quartiles over
    ``materials``."""
    wanted = set(materials)
    keep = [i for i, t in enumerate(real) if t.label in wanted]
    return ([vibration_stats(real[i], real_frames[i]) for i in keep],
            quartiles([float(real[i].band_fraction[2]) for i in keep]))


def calibrate_vibration(
    real: Sequence[TrialStats], real_frames: Sequence[NDArray[np.float64]],
    library: ObjectLibrary, materials: Sequence[str],
    per_material: int = FIT_PER_MATERIAL, seed: int = 0,
    sensor: FlatSlideSensor = flat_slide.FLAT_SLIDE_SENSOR,
    gains: Sequence[float] = VIBRATION_GAIN_GRID,
) -> tuple[FlatSlideSensor, list[dict[str, float]]]:
    """Split the 100-1100 Hz PAC power between texture vibration and sensor noise.

    The nine medians fix only the sum (the band's power fraction), so each vibration gain
    of ``gains`` gets the PAC noise that keeps that fraction at the real median of
    ``materials`` and is scored on the two label-free statistics of
    ``VIBRATION_STATISTICS`` (spectral flatness, power-vs-force slope). Calibration half
    only, trials drawn once, only the sensor re-runs; the other constants are kept.
    Returns the constants and one row per gain.
    """
    real_vib, fraction = _real_vibration(real, real_frames, materials)
    rng = np.random.default_rng(seed)
    draws = [draw_flat_slide(library[m], rng) for m in materials for _ in range(per_material)]
    return _vibration_split(sensor, draws, real_vib, fraction, gains)


def calibrate(
    real: Sequence[TrialStats],
    library: ObjectLibrary,
    materials: Sequence[str],
    per_material: int = FIT_PER_MATERIAL,
    seed: int = 0,
    rounds: int = 3,
    start: FlatSlideSensor = flat_slide.FLAT_SLIDE_SENSOR,
    real_frames: Sequence[NDArray[np.float64]] | None = None,
) -> tuple[FlatSlideSensor, float]:
    """Fit the sensor constants to the real statistics of ``materials`` only.

    Moment matching, a few rounds: gains by the ratio of real to simulated medians (PDC
    gain on the PDC delta, PAC noise on the 100-1100 Hz power fraction, each electrode's
    fluid response on its median |delta|), shapes by a small grid (PAC high-pass corner x
    drag bandwidth on the spectral statistics, force relaxation on the contact statistics,
    electrode drop gain on the per-electrode medians); each grid point is scored by the sum
    of ((sim median - real median) / real IQR)². The force fluctuation behind PAC is split
    into a friction part and a stage part by a grid over the stage's share, its level set
    by the ratio of PAC RMS medians at each share, the share scored on the pooled PAC RMS
    quartiles (no material labels: how widely PAC RMS spreads over all the trials). With
    ``real_frames`` (the real trials' offset frames, in ``real``'s order) the PAC noise is
    instead set by the noise/vibration split of :func:`calibrate_vibration`, which also
    fits the vibration gain. The trials are drawn once (common random numbers) and only
    the sensor model re-runs. Returns the constants and the final cost over all statistics.
    """
    wanted = set(materials)
    real_fit = [t for t in real if t.label in wanted]
    target = statistics_table(real_fit, real_fit)
    real_ele = _electrode_medians(real_fit)
    ele_iqr = np.subtract(*np.percentile([t.electrode_delta for t in real_fit], [75, 25], 0))
    rng = np.random.default_rng(seed)
    draws: list[FlatSlideDraw] = [
        draw_flat_slide(library[m], rng) for m in materials for _ in range(per_material)
    ]

    def simulate(sensor: FlatSlideSensor) -> list[TrialStats]:
        return [compare_real.trial_offsets(sense_flat_slide(d, sensor=sensor))[0] for d in draws]

    def medians(sim: Sequence[TrialStats]) -> list[float]:
        return [float(np.median([value(t) for t in sim])) for _, value in TRIAL_STATISTICS]

    def cost(sim: Sequence[TrialStats], rows: Sequence[int] | None = None) -> float:
        got = medians(sim)
        use = range(len(target)) if rows is None else rows
        return float(sum(
            ((got[i] - target[i]["real_median"])
             / max(target[i]["real_q75"] - target[i]["real_q25"], 1e-6)) ** 2
            for i in use
        ))

    def electrode_cost(sim: Sequence[TrialStats]) -> float:
        return float(np.mean(((_electrode_medians(sim) - real_ele) / (ele_iqr + 1.0)) ** 2))

    friction_scale = _friction_scale(library, materials)
    pac_target = np.array([target[0][k] for k in ("real_q25", "real_median", "real_q75")])
    pac_iqr = max(float(pac_target[2] - pac_target[0]), 1e-6)

    def stage_split(sensor: FlatSlideSensor) -> FlatSlideSensor:
        level = sensor.drag_fluctuation * friction_scale + sensor.stage_fluctuation
        best, best_cost = sensor, math.inf
        for share in STAGE_SHARE_GRID:
            cand = with_stage_share(sensor, share, level, friction_scale)
            got = medians(simulate(cand))[0]
            cand = with_stage_share(sensor, share, level * target[0]["real_median"] / got,
                                    friction_scale)
            q = np.percentile([t.pac_rms for t in simulate(cand)], [25, 50, 75])
            c = float(np.sum(((q - pac_target) / pac_iqr) ** 2))
            if c < best_cost:
                best, best_cost = cand, c
        return best

    vibration = (None if real_frames is None
                 else _real_vibration(real, real_frames, materials))
    sensor, final = start, math.inf
    for _ in range(rounds):
        sim = simulate(sensor)
        got = medians(sim)
        sim_ele = _electrode_medians(sim)
        fluid = np.asarray(sensor.electrode_fluid_counts_per_n)
        fluid = np.where(
            (sim_ele > 1.0) & (fluid != 0.0),
            fluid * np.clip(real_ele / np.maximum(sim_ele, 1.0), 0.3, 3.0),
            real_ele / (0.5 * flat_slide.CONTACT_FORCE_N),
        )
        noise = sensor.pac_noise_counts
        if vibration is None:
            noise = _clip("pac_noise_counts", noise * math.sqrt(
                target[4]["real_median"] / max(got[4], 1e-6)))
        sensor = sensor.replace(
            pdc_gain=_clip("pdc_gain", sensor.pdc_gain * target[5]["real_median"] / got[5]),
            pac_noise_counts=noise,
            electrode_fluid_counts_per_n=tuple(
                _clip("electrode_fluid_counts_per_n", float(v)) for v in fluid),
        )
        sensor = min(
            (sensor.replace(pac_band_hz=(lo, sensor.pac_band_hz[1]), drag_bandwidth_hz=bw)
             for lo in PAC_LOW_GRID_HZ for bw in DRAG_BANDWIDTH_GRID_HZ),
            key=lambda c: cost(simulate(c), _SPECTRAL),
        )
        sensor = stage_split(sensor)
        if vibration is not None:
            sensor, _ = _vibration_split(sensor, draws, *vibration)
        sensor = min(
            (sensor.replace(relaxed_fraction=r, relaxation_time_s=tau)
             for r in RELAXED_FRACTION_GRID for tau in RELAXATION_TIME_GRID_S),
            key=lambda c: cost(simulate(c), _CONTACT),
        )
        sensor = min(
            (sensor.replace(electrode_contact_gain=g) for g in CONTACT_GAIN_GRID),
            key=lambda c: electrode_cost(simulate(c)),
        )
        final = cost(simulate(sensor))
        print(f"calibration round: cost {final:.3f}", file=sys.stderr)
    return sensor, final


FORCE_SPREAD_GRID: Final[tuple[float, ...]] = (0.0, 0.025, 0.05, 0.075, 0.1, 0.15, 0.2)
"""Relative standard deviations of the touch-down force the protocol fit tries."""
RELAXATION_SPREAD_GRID: Final[tuple[float, ...]] = (0.0, 0.15, 0.3, 0.45, 0.6)
"""Standard deviations of the log relaxation time the protocol fit tries."""
STAGE_EXPONENT_GRID: Final[tuple[float, ...]] = (0.0, 1.0)
"""How the stage part grows with the touch-down force (``stage_force_exponent``): the same
for every press, or in proportion."""
SPREAD_FIT_PER_MATERIAL: Final[int] = 20


def calibrate_spreads(
    real: Sequence[TrialStats], library: ObjectLibrary, materials: Sequence[str],
    per_material: int = SPREAD_FIT_PER_MATERIAL, seed: int = 0,
    sensor: FlatSlideSensor = flat_slide.FLAT_SLIDE_SENSOR,
    force_grid: Sequence[float] = FORCE_SPREAD_GRID,
    relaxation_grid: Sequence[float] = RELAXATION_SPREAD_GRID,
    exponent_grid: Sequence[float] = STAGE_EXPONENT_GRID,
) -> tuple[tuple[float, float, float], list[dict[str, float]]]:
    """The touch-down force spread, relaxation-time spread and stage force exponent whose
    within-material spreads of PAC RMS and PDC delta (medians over ``materials`` of the
    coefficients of variation, ``WITHIN_MATERIAL_STATISTICS``) are nearest the real ones
    (sum of squared relative differences).

    Constants of the rig's repeatability, fitted like the sensor's on the calibration half
    only: each grid point re-draws the same trials (same seed, so only the force and
    relaxation differ). Returns the chosen (force spread, relaxation spread, exponent) and
    one row per grid point.
    """
    wanted = set(materials)
    real_fit = [t for t in real if t.label in wanted]
    target = {key: float(np.median(within_material_cv(real_fit, key)))
              for _, key in WITHIN_MATERIAL_STATISTICS}
    scores = []
    for exponent, force, relaxation in itertools.product(exponent_grid, force_grid,
                                                         relaxation_grid):
        rng = np.random.default_rng(seed)
        cand = sensor.replace(stage_force_exponent=exponent)
        sim = [compare_real.trial_offsets(sense_flat_slide(
            draw_flat_slide(library[m], rng, force_spread=force,
                            relaxation_spread=relaxation), sensor=cand))[0]
            for m in materials for _ in range(per_material)]
        got = {key: float(np.median(within_material_cv(sim, key))) for key in target}
        cost = sum((got[k] / target[k] - 1.0) ** 2 for k in target)
        scores.append({"stage_force_exponent": exponent, "force_spread": force,
                       "relaxation_spread": relaxation, **got, "cost": cost})
        print(f"stage exponent {exponent:g}, force spread {force:.3f}, relaxation spread "
              f"{relaxation:.2f}: " + ", ".join(f"CV of {k} {got[k]:.3f} (real "
                                                f"{target[k]:.3f})" for k in target)
              + f", cost {cost:.3f}", file=sys.stderr)
    best = min(scores, key=lambda row: row["cost"])
    return (best["force_spread"], best["relaxation_spread"],
            best["stage_force_exponent"]), scores


# ---- learning on simulated and real materials ---------------------------------------------
LEARNING_VARIANTS: Final[tuple[str, ...]] = ("paper",)
LEARNING_REPS: Final[int] = 20


def simulated_materials_set(
    library: ObjectLibrary, per_material: int, seed: int
) -> DescriptorSet:
    """Descriptors of simulated flat-slide trials of every material, processed like the
    real data (the touching finger's ``|x - rest|``, one finger per window)."""
    rows, labels = [], []
    for name in library.names():
        rng = np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(name.encode()), 11]))
        for i in range(per_material):
            trial = sense_flat_slide(draw_flat_slide(library[name], rng))
            offsets = compare_real.trial_offsets(trial)[1][0]
            window = TrialWindow(window=offsets[:, None, :], trial_id=i, label=name,
                                 fingers=trial.sliding_fingers, source="simulator")
            rows.append(window.descriptor(DEFAULT_CONFIG))
            labels.append(name)
    return DescriptorSet(np.vstack(rows), tuple(labels), descriptor_names(DEFAULT_CONFIG),
                         "simulator")


def learning_comparison(out: Path, seed: int, reps: int = LEARNING_REPS) -> dict[str, Any]:
    """The real-data protocol (10 random prior materials, the other 10 new; the same draws)
    on the real descriptors and on simulated flat-slide trials of the same 20 materials."""
    spec = replace(CURVE_SPECS["real"], name=f"{NAME}-learning",
                   variant_names=LEARNING_VARIANTS)
    ctx = RunContext(out=out, seed=seed, protocol=Protocol(), cache_dir=out / "cache",
                     progress=False)
    real = real_data(ctx)
    sim = simulated_materials_set(materials_library(), ctx.protocol.pool_size, seed)
    curves = {}
    for label, data in (("real", real), ("sim", sim)):
        with threadpool_limits(limits=1):  # as experiments.run: small products, few cores
            result = run_curves(spec, ctx, reps, data, real_choose(data, spec.n_priors), {})
        curves[label] = {name: result[name]["mean"] for name in ("hybrid", "no_transfer")}
        curves[label].update({name: v["mean"] for name, v in result["variants"].items()})
    gaps = {
        name: float(np.max(np.abs(np.subtract(curves["sim"][name], curves["real"][name]))))
        for name in curves["real"]
    }
    return {"reps": reps, "curves": curves, "largest_gap": gaps}


def _learning_figure(path: Path, learning: dict[str, Any]) -> Path:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k, name in enumerate(learning["curves"]["real"]):
        for label, style in (("real", "-"), ("sim", "--")):
            y = learning["curves"][label][name]
            ax.plot(np.arange(1, len(y) + 1), y, style, color=f"C{k}", label=f"{name}, {label}")
    ax.set_xlabel("training samples per new material (t)")
    ax.set_ylabel("accuracy on the 10 new materials")
    ax.set_title(f"real-data protocol, {learning['reps']} draws: real vs simulated materials")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ---- the run -------------------------------------------------------------------------------
def run(
    out: Path, seed: int = 0, per_material: int = DEFAULT_PER_MATERIAL,
    data_dir: Path = DEFAULT_DATA, learning_reps: int = LEARNING_REPS,
) -> dict[str, Any]:
    """Compare the shipped flat-slide sensor with the real held-out materials; write the
    JSON and figures into ``out``; returns the JSON dict."""
    t0 = time.perf_counter()
    library = materials_library()
    fit, held_out = split(library)
    real, real_raw, _ = real_trials(data_dir)
    keep = set(held_out)
    real_held = [t for t in real if t.label in keep]
    rng = np.random.default_rng(seed)
    sim, sim_raw = [], []
    for name in held_out:
        for _ in range(per_material):
            trial = sense_flat_slide(draw_flat_slide(library[name], rng))
            stats, frames = compare_real.trial_offsets(trial)
            sim.append(stats)
            sim_raw.append(frames[0])
    real_vib = [vibration_stats(t, real_raw[i]) for i, t in enumerate(real) if t.label in keep]
    sim_vib = [vibration_stats(t, frames) for t, frames in zip(sim, sim_raw, strict=True)]
    rows = (statistics_table(real_held, sim) + vibration_table(real_vib, sim_vib)
            + within_material_table(real_held, sim))
    out.mkdir(parents=True, exist_ok=True)
    figures = [
        _trace_figure(out / f"{NAME}.png", real, real_raw, sim, sim_raw),
        _statistics_figure(out / f"{NAME}-statistics.png", real_held, sim, real_vib, sim_vib),
    ]
    learning = learning_comparison(out, seed, learning_reps) if learning_reps else None
    if learning is not None:
        figures.append(_learning_figure(out / f"{NAME}-learning.png", learning))
    result: dict[str, Any] = {
        "name": NAME,
        "held_out_materials": list(held_out),
        "calibration_materials": list(fit),
        "real_trials": len(real_held),
        "sim_trials_per_material": per_material,
        "seed": seed,
        "protocol": {
            "contact_force_n": flat_slide.CONTACT_FORCE_N,
            "contact_force_spread": flat_slide.CONTACT_FORCE_SPREAD,
            "slide_speed_m_s": flat_slide.SLIDE_SPEED_M_S,
            "durations_s": list(flat_slide.DURATIONS_S),
            "finger": flat_slide.SLIDING_FINGER,
        },
        "sensor": dataclasses.asdict(flat_slide.FLAT_SLIDE_SENSOR),
        "statistics": rows,
        "inside_iqr": sum(r["inside_iqr"] for r in rows),
        "learning": learning,
        "figures": [p.name for p in figures],
        "seconds": time.perf_counter() - t0,
    }
    path = out / f"{NAME}.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(result, indent=1, allow_nan=False) + "\n")
    tmp.replace(path)
    return result


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise SystemExit(f"{NAME} needs matplotlib: {exc}") from exc
    return plt


def _trace_figure(
    path: Path, real: Sequence[TrialStats], real_raw: Sequence[NDArray[np.float64]],
    sim: Sequence[TrialStats], sim_raw: Sequence[NDArray[np.float64]],
) -> Path:
    """One real and one simulated trial of the same held-out material on shared axes."""
    plt = _pyplot()
    r = next(i for i, s in enumerate(real) if s.label == TRACE_MATERIAL)
    s = next(i for i, t in enumerate(sim) if t.label == TRACE_MATERIAL)
    fig, axes = plt.subplots(3, 2, figsize=(11, 7), sharex=True, sharey="row")
    for col, (title, frames) in enumerate(
        ((f"real: {TRACE_MATERIAL} (offsets)", real_raw[r]),
         (f"simulated flat slide: {TRACE_MATERIAL}, |x - rest|", sim_raw[s]))
    ):
        n = frames.shape[0]
        axes[0, col].plot(np.arange(n * 22) / PAC_RATE_HZ, frames[:, PAC].ravel(), lw=0.4)
        axes[0, col].set_title(title)
        axes[1, col].plot(np.arange(n) / 100.0, frames[:, ELECTRODES], lw=0.6)
        axes[2, col].plot(np.arange(n) / 100.0, frames[:, PDC], lw=0.8)
        axes[2, col].set_xlabel("time in trial (s)")
    axes[0, 0].set_ylabel("PAC (counts)")
    axes[1, 0].set_ylabel("electrodes (counts)")
    axes[2, 0].set_ylabel("PDC (counts)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _statistics_figure(
    path: Path, real: Sequence[TrialStats], sim: Sequence[TrialStats],
    real_vib: Sequence[VibrationStats], sim_vib: Sequence[VibrationStats],
) -> Path:
    """Per statistic, the real and simulated distributions over the held-out trials (per
    material for the within-material spreads)."""
    plt = _pyplot()
    fig, axes = plt.subplots(4, 4, figsize=(15, 12))
    panels = [(name, [value(t) for t in real], [value(t) for t in sim])
              for name, value in TRIAL_STATISTICS]
    panels += [(name, _defined(real_vib, key), _defined(sim_vib, key))
               for name, key in VIBRATION_STATISTICS]
    panels += [(f"{name} (per material)", within_material_cv(real, key),
                within_material_cv(sim, key)) for name, key in WITHIN_MATERIAL_STATISTICS]
    for ax, (name, r, s) in zip(axes.ravel(), panels, strict=False):
        ax.boxplot([r, s], showfliers=False)
        ax.set_xticks([1, 2], ["real", "sim"])
        ax.set_title(name, fontsize=9)
    for ax in axes.ravel()[len(panels):]:
        ax.set_axis_off()
    fig.suptitle("held-out materials: real (box = IQR) and simulated flat slide")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def print_table(rows: Sequence[dict[str, Any]]) -> None:
    print("| statistic (held-out materials) | real median [IQR] | sim median [IQR] | inside |")
    print("|---|---|---|---|")
    for r in rows:
        print(f"| {r['name']} | {r['real_median']:.3g} [{r['real_q25']:.3g}, "
              f"{r['real_q75']:.3g}] | {r['sim_median']:.3g} [{r['sim_q25']:.3g}, "
              f"{r['sim_q75']:.3g}] | {'yes' if r['inside_iqr'] else 'no'} |")


def _fmt(curve: Sequence[float]) -> str:
    return " ".join(f"{v:.3f}" for v in curve)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the comparison (or ``--fit`` the calibration); returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m experiments.sim_vs_real",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA, help="real dataset folder")
    parser.add_argument("--out", type=Path, default=Path("results"), help="output directory")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--per-material", type=int, default=DEFAULT_PER_MATERIAL)
    parser.add_argument("--fit", action="store_true",
                        help="fit the sensor constants on the calibration half and print them")
    parser.add_argument("--fit-vibration", action="store_true",
                        help="fit the texture-vibration gain and PAC noise (then the "
                             "spreads) on the calibration half")
    parser.add_argument("--fit-spread", action="store_true",
                        help="fit only the touch-down force and relaxation spreads on the "
                             "calibration half")
    parser.add_argument("--rounds", type=int, default=3, help="calibration rounds (--fit)")
    parser.add_argument("--learning-reps", type=int, default=LEARNING_REPS,
                        help="draws of the real-data learning protocol (0: skip it)")
    args = parser.parse_args(argv)
    if args.per_material < 2:
        parser.error("--per-material must be at least 2")
    try:
        if args.fit or args.fit_vibration or args.fit_spread:
            library = materials_library()
            fit, _ = split(library)
            real, real_raw, _ = real_trials(args.data)
            sensor = flat_slide.FLAT_SLIDE_SENSOR
            if args.fit:
                sensor, cost = calibrate(real, library, fit, seed=args.seed,
                                         rounds=args.rounds, real_frames=real_raw)
                print(f"# cost {cost:.3f} on {', '.join(fit)}")
            elif args.fit_vibration:
                sensor, _ = calibrate_vibration(real, real_raw, library, fit, seed=args.seed,
                                                sensor=sensor)
                print(f"# vibration gain {sensor.vibration_gain:g}, "
                      f"PAC noise {sensor.pac_noise_counts:.3g}")
            if args.fit or args.fit_vibration:
                print(repr(sensor))
            (force, relaxation, exponent), _ = calibrate_spreads(
                real, library, fit, seed=args.seed, sensor=sensor)
            print(f"CONTACT_FORCE_SPREAD = {force}\nRELAXATION_SPREAD = {relaxation}\n"
                  f"stage_force_exponent = {exponent}")
            return 0
        result = run(args.out, args.seed, args.per_material, args.data, args.learning_reps)
    except FileNotFoundError as exc:
        print(f"{NAME}: {exc}", file=sys.stderr)
        return 2
    print_table(result["statistics"])
    if result["learning"]:
        for name, gap in result["learning"]["largest_gap"].items():
            print(f"learning, {name}: real {_fmt(result['learning']['curves']['real'][name])}")
            print(f"learning, {name}: sim  {_fmt(result['learning']['curves']['sim'][name])}"
                  f"  (largest gap {gap:.3f})")
    print(f"{result['inside_iqr']} of {len(result['statistics'])} simulated medians inside "
          f"the real IQR; wrote {args.out / (NAME + '.json')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
