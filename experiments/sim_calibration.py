"""Calibration of the flat-slide sensor constants on the calibration half of the materials.

Every fit here moves sensor or rig constants (``FlatSlideSensor``, the force and
relaxation spreads), never a material's parameters, and sees only the odd-numbered
materials (``experiments.sim_stats.split``). ``python -m experiments.sim_vs_real --fit``
(``--fit-vibration``, ``--fit-spread``) runs them.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import sys
from collections.abc import Iterable, Sequence
from typing import Any, Final

import numpy as np
from biotac_driver_sim.flat_slide import (
    FlatSlideDraw,
    FlatSlideSensor,
    draw_flat_slide,
    sense_flat_slide,
)
from biotac_driver_sim.flat_slide_experimental import EXPERIMENTAL_OFF, FlatSlideExperimental
from biotac_driver_sim.objects import ObjectLibrary
from numpy.typing import NDArray

from biotac_driver_sim import flat_slide
from experiments import compare_real
from experiments.compare_real import TRIAL_STATISTICS, TrialStats
from experiments.sim_pac_time import simulated_draws
from experiments.sim_stats import (
    VIBRATION_STATISTICS,
    WITHIN_MATERIAL_STATISTICS,
    VibrationStats,
    electrode_medians,
    pdc_relaxation,
    quartiles,
    statistics_table,
    vibration_stats,
    vibration_table,
    within_material_cv,
)

FIT_PER_MATERIAL: Final[int] = 6
"""Simulated trials per calibration material at each step of the sensor fit (``--fit``)."""


PAC_LOW_GRID_HZ: Final[tuple[float, ...]] = (2.0, 3.5, 6.0, 10.0)
"""PAC high-pass corners the shape fits try (the data sheet's is 10 Hz)."""
DRAG_BANDWIDTH_GRID_HZ: Final[tuple[float, ...]] = (4.0, 8.0, 16.0, 32.0)
CONTACT_GAIN_GRID: Final[tuple[float, ...]] = (0.0, 0.03, 0.1, 0.3)
STAGE_SHARE_GRID: Final[tuple[float, ...]] = (0.0, 0.25, 0.5, 0.75, 0.9, 1.0)
"""Shares of the force fluctuation that the stage imposes whatever the material."""
SPECTRAL_ROWS: Final[tuple[int, ...]] = (1, 2, 3, 4)
"""Rows of TRIAL_STATISTICS the band-pass and drag bandwidth are chosen on (mean
frequency and the three band fractions)."""
CONTACT_ROWS: Final[tuple[int, ...]] = (5, 6, 7, 8)
"""Rows the force relaxation is chosen on (PDC, largest electrode, count, mean std)."""


def clip_to_range(name: str, value: float) -> float:
    """``value`` clipped to sensor field ``name``'s ``PHYSICAL_RANGES``."""
    low, high = flat_slide.PHYSICAL_RANGES[name]
    return float(np.clip(value, low, high))


def simulate_stats(draws: Sequence[FlatSlideDraw], sensor: FlatSlideSensor) -> list[TrialStats]:
    """The statistics of the drawn trials as ``sensor`` reads them (the draws fixed: common
    random numbers, so only the sensor model differs between candidates)."""
    return [compare_real.trial_offsets(sense_flat_slide(d, sensor=sensor))[0] for d in draws]


def trial_medians(stats: Sequence[TrialStats]) -> list[float]:
    """The median of each ``TRIAL_STATISTICS`` row over ``stats``."""
    return [float(np.median([value(t) for t in stats])) for _, value in TRIAL_STATISTICS]


def median_z(got: Sequence[float], target: Sequence[dict[str, Any]], rows: Iterable[int]
             ) -> list[float]:
    """(simulated median - real median) / real IQR of each of ``rows`` (``statistics_table``
    rows of the real trials as ``target``): every fit's score is the sum of their squares."""
    return [(got[i] - target[i]["real_median"])
            / max(target[i]["real_q75"] - target[i]["real_q25"], 1e-6) for i in rows]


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
        stage_fluctuation=clip_to_range("stage_fluctuation", share * level),
        drag_fluctuation=clip_to_range("drag_fluctuation", (1.0 - share) * level / friction_scale),
    )


VIBRATION_GAIN_GRID: Final[tuple[float, ...]] = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 6.5, 7.0, 7.5, 8.0)
PATCH_VIBRATION_GAIN_GRID: Final[tuple[float, ...]] = (5.0, 5.25, 5.5, 5.75, 6.0, 6.5, 7.0, 8.0,
                                                      10.0, 14.0, 20.0)
"""The gains tried for a tried model whose texture pickup is weaker (the fine roughness
averaged over the contact patch), up to the physical range's 20."""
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
    experimental: FlatSlideExperimental = EXPERIMENTAL_OFF,
) -> tuple[FlatSlideSensor, list[dict[str, float]]]:
    """Split the 100-1100 Hz PAC power between texture vibration and sensor noise
    (``experimental``: the tried models the trials are drawn with; off by default).

    The nine medians fix only the sum (the band's power fraction), so each vibration gain
    of ``gains`` gets the PAC noise that keeps that fraction at the real median of
    ``materials`` and is scored on the two label-free statistics of
    ``VIBRATION_STATISTICS`` (spectral flatness, power-vs-force slope). Calibration half
    only, trials drawn once, only the sensor re-runs; the other constants are kept.
    Returns the constants and one row per gain.
    """
    real_vib, fraction = _real_vibration(real, real_frames, materials)
    rng = np.random.default_rng(seed)
    draws = [draw_flat_slide(library[m], rng, experimental=experimental)
             for m in materials for _ in range(per_material)]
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
    fit_shapes: bool = True,
) -> tuple[FlatSlideSensor, float]:
    """Fit the sensor constants to the real statistics of ``materials`` only.

    Moment matching, a few rounds: gains by the ratio of real to simulated medians (PDC gain
    on the PDC delta, PAC noise on the 100-1100 Hz power fraction, each electrode's fluid
    response on its median |delta|), shapes by a small grid (PAC high-pass corner x drag
    bandwidth on the spectral statistics, electrode drop gain on the per-electrode medians);
    each grid point is scored by the sum of ((sim median - real median) / real IQR)². The
    fingertip's compliance and creep come from :func:`calibrate_contact`'s grid (with PDC
    gain and fluid responses) on the same trials. The force fluctuation behind PAC is split
    into a friction part and a stage part by a grid over the stage's share, its level set by
    the ratio of PAC RMS medians at each share, the share scored on the pooled PAC RMS
    quartiles (no material labels: how widely PAC RMS spreads over all the trials). With
    ``real_frames`` (the real trials' offset frames, in ``real``'s order) the PAC noise is
    instead set by the noise/vibration split of :func:`calibrate_vibration`, which also fits
    the vibration gain. The trials are drawn once (common random numbers) and only the
    sensor model re-runs. With ``fit_shapes`` False the two shape grids (PAC corner x drag
    bandwidth, electrode drop) are skipped and keep ``start``'s values: a re-fit of the
    levels only. Returns the constants and the final cost over all statistics.
    """
    wanted = set(materials)
    real_fit = [t for t in real if t.label in wanted]
    target = statistics_table(real_fit, real_fit)
    real_ele = electrode_medians(real_fit)
    ele_iqr = np.subtract(*np.percentile([t.electrode_delta for t in real_fit], [75, 25], 0))
    rng = np.random.default_rng(seed)
    draws: list[FlatSlideDraw] = [
        draw_flat_slide(library[m], rng) for m in materials for _ in range(per_material)
    ]

    def simulate(sensor: FlatSlideSensor) -> list[TrialStats]:
        return simulate_stats(draws, sensor)

    def cost(sim: Sequence[TrialStats], rows: Sequence[int] | None = None) -> float:
        use = range(len(target)) if rows is None else rows
        return float(sum(z ** 2 for z in median_z(trial_medians(sim), target, use)))

    def electrode_cost(sim: Sequence[TrialStats]) -> float:
        return float(np.mean(((electrode_medians(sim) - real_ele) / (ele_iqr + 1.0)) ** 2))

    friction_scale = _friction_scale(library, materials)
    pac_target = np.array([target[0][k] for k in ("real_q25", "real_median", "real_q75")])
    pac_iqr = max(float(pac_target[2] - pac_target[0]), 1e-6)

    def stage_split(sensor: FlatSlideSensor) -> FlatSlideSensor:
        level = sensor.drag_fluctuation * friction_scale + sensor.stage_fluctuation
        best, best_cost = sensor, math.inf
        for share in STAGE_SHARE_GRID:
            cand = with_stage_share(sensor, share, level, friction_scale)
            got = trial_medians(simulate(cand))[0]
            cand = with_stage_share(sensor, share, level * target[0]["real_median"] / got,
                                    friction_scale)
            q = np.percentile([t.pac_rms for t in simulate(cand)], [25, 50, 75])
            c = float(np.sum(((q - pac_target) / pac_iqr) ** 2))
            if c < best_cost:
                best, best_cost = cand, c
        return best

    vibration = (None if real_frames is None
                 else _real_vibration(real, real_frames, materials))
    relaxation = (None if real_frames is None else
                  [pdc_relaxation(real_frames[i]) for i, t in enumerate(real) if t.label in wanted])
    sensor, final = start, math.inf
    for _ in range(rounds):
        sim = simulate(sensor)
        got = trial_medians(sim)
        sim_ele = electrode_medians(sim)
        fluid = np.asarray(sensor.electrode_fluid_counts_per_n)
        fluid = np.where(
            (sim_ele > 1.0) & (fluid != 0.0),
            fluid * np.clip(real_ele / np.maximum(sim_ele, 1.0), 0.3, 3.0),
            real_ele / (0.5 * flat_slide.CONTACT_FORCE_N),
        )
        noise = sensor.pac_noise_counts
        if vibration is None:
            noise = clip_to_range("pac_noise_counts", noise * math.sqrt(
                target[4]["real_median"] / max(got[4], 1e-6)))
        sensor = sensor.replace(
            pdc_gain=clip_to_range("pdc_gain", sensor.pdc_gain * target[5]["real_median"] / got[5]),
            pac_noise_counts=noise,
            electrode_fluid_counts_per_n=tuple(
                clip_to_range("electrode_fluid_counts_per_n", float(v)) for v in fluid),
        )
        if fit_shapes:
            sensor = min(
                (sensor.replace(pac_band_hz=(lo, sensor.pac_band_hz[1]), drag_bandwidth_hz=bw)
                 for lo in PAC_LOW_GRID_HZ for bw in DRAG_BANDWIDTH_GRID_HZ),
                key=lambda c: cost(simulate(c), SPECTRAL_ROWS),
            )
        sensor, _ = _contact_grid(sensor, draws, real_fit, relaxation)
        sensor = stage_split(sensor)
        if vibration is not None:
            sensor, _ = _vibration_split(sensor, draws, *vibration)
        if fit_shapes:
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
    within-material spreads of PAC RMS and PDC delta (quartiles over ``materials`` of the
    coefficients of variation, ``WITHIN_MATERIAL_STATISTICS``) are nearest the real ones
    (sum of squared differences relative to the real median): how much the trials of a
    material vary, and how much that differs from material to material (on the real rig
    PDC varies little on the foams, much on wood and paper, as a varying relaxation does
    and a varying touch-down force does not).

    Constants of the rig's repeatability, fitted like the sensor's on the calibration half
    only: each grid point re-draws the same trials (same seed, so only the force and
    relaxation differ). Returns the chosen (force spread, relaxation spread, exponent) and
    one row per grid point.
    """
    wanted = set(materials)
    real_fit = [t for t in real if t.label in wanted]
    target = {key: quartiles(within_material_cv(real_fit, key))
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
        got = {key: quartiles(within_material_cv(sim, key)) for key in target}
        cost = sum(_quartile_cost(got[k], target[k]) for k in target)
        scores.append({"stage_force_exponent": exponent, "force_spread": force,
                       "relaxation_spread": relaxation,
                       **{k: q[1] for k, q in got.items()},
                       **{f"{k}_iqr": q[2] - q[0] for k, q in got.items()}, "cost": cost})
        print(f"stage exponent {exponent:g}, force spread {force:.3f}, relaxation spread "
              f"{relaxation:.2f}: " + ", ".join(
                  f"CV of {k} " + " ".join(f"{v:.3f}" for v in got[k]) + " (real "
                  + " ".join(f"{v:.3f}" for v in target[k]) + ")" for k in target)
              + f", cost {cost:.3f}", file=sys.stderr)
    best = min(scores, key=lambda row: row["cost"])
    return (best["force_spread"], best["relaxation_spread"],
            best["stage_force_exponent"]), scores


TRIAL_STAGE_GRID: Final[tuple[float, ...]] = (0.0, 0.04, 0.06, 0.08, 0.1, 0.12, 0.15)
"""Log SDs of a stroke's stage factor the stroke-to-stroke fit tries."""


def calibrate_trial_stage(
    real: Sequence[TrialStats], materials: Sequence[str], sensor: FlatSlideSensor,
    options: FlatSlideExperimental, seed: int = 0,
    per_material: int = SPREAD_FIT_PER_MATERIAL, grid: Sequence[float] = TRIAL_STAGE_GRID,
) -> tuple[float, list[dict[str, float]]]:
    """The stroke-to-stroke stage spread (``trial_stage_spread``) of a tried model whose
    within-material spread of PAC RMS (quartiles over ``materials`` of the coefficients of
    variation) is nearest the real one, as :func:`calibrate_spreads` scores it: a constant
    of the rig's repeatability, on the calibration half only, each grid point on the same
    draws (the factor comes from its own spawned stream). Returns the chosen spread and
    one row per grid point."""
    wanted = set(materials)
    target = quartiles(within_material_cv([t for t in real if t.label in wanted], "pac_rms"))
    scores = []
    for spread in grid:
        cand = dataclasses.replace(options, trial_stage_spread=spread)
        sim = simulate_stats(simulated_draws(materials, per_material, seed, cand), sensor)
        got = quartiles(within_material_cv(sim, "pac_rms"))
        cost = _quartile_cost(got, target)
        scores.append({"trial_stage_spread": spread, "pac_rms_cv": got[1], "cost": cost})
        print(f"trial stage spread {spread:.3f}: CV of pac_rms "
              + " ".join(f"{v:.3f}" for v in got) + " (real "
              + " ".join(f"{v:.3f}" for v in target) + f"), cost {cost:.3f}", file=sys.stderr)
    best = min(scores, key=lambda row: row["cost"])
    return best["trial_stage_spread"], scores


def _quartile_cost(got: Sequence[float], target: Sequence[float]) -> float:
    """Sum of the squared differences of simulated from real quartiles, each over the real
    median: how the spread fits score a candidate."""
    return sum(((g - r) / target[1]) ** 2 for g, r in zip(got, target, strict=True))


SKIN_COMPLIANCE_GRID: Final[tuple[float, ...]] = (0.1, 0.25, 0.5, 1.0, 2.0)
"""Fingertip compliances (mm/N) the contact fit tries, in series with each sample's."""
CONTACT_RELAXED_GRID: Final[tuple[float, ...]] = (0.05, 0.1, 0.2)
CONTACT_TIME_GRID_S: Final[tuple[float, ...]] = (1.0, 2.0, 4.0)


def calibrate_contact(
    real: Sequence[TrialStats], real_frames: Sequence[NDArray[np.float64]],
    library: ObjectLibrary, materials: Sequence[str],
    per_material: int = FIT_PER_MATERIAL, seed: int = 0,
    sensor: FlatSlideSensor = flat_slide.FLAT_SLIDE_SENSOR,
) -> tuple[FlatSlideSensor, list[dict[str, float]]]:
    """Fit the fingertip's compliance and creep (how the held press relaxes) on ``materials``.

    For each grid point (fingertip compliance x rigid-sample relaxed fraction x time
    constant) the PDC gain and each electrode's fluid response are set by the ratio of
    real to simulated medians, and the point is scored on the contact rows' medians
    (PDC, largest electrode, count, mean std) plus the pooled quartiles over all the
    trials of the PDC delta and of its relaxation (``pdc_relaxation``), ((sim - real) /
    real IQR)²: how widely the press and its relaxation spread over the calibration half,
    without material labels (a fingertip far more compliant than the samples leaves every
    material relaxing alike, a stiffer one lets the samples' compliance set it). Only sensor
    constants move; the samples' compliances are the library's. ``real_frames`` are the
    real trials' offset frames in ``real``'s order. Returns the constants and one row
    per grid point.
    """
    wanted = set(materials)
    keep = [i for i, t in enumerate(real) if t.label in wanted]
    rng = np.random.default_rng(seed)
    draws = [draw_flat_slide(library[m], rng) for m in materials for _ in range(per_material)]
    return _contact_grid(sensor, draws, [real[i] for i in keep],
                         [pdc_relaxation(real_frames[i]) for i in keep])


def _contact_grid(
    sensor: FlatSlideSensor, draws: Sequence[FlatSlideDraw], real_fit: Sequence[TrialStats],
    real_relaxation: Sequence[float] | None,
) -> tuple[FlatSlideSensor, list[dict[str, float]]]:
    """:func:`calibrate_contact`'s grid on drawn trials, against the real trials of the
    calibration half (and their PDC relaxation, when given)."""
    target = statistics_table(real_fit, real_fit)
    real_ele = electrode_medians(real_fit)
    pooled = {"pdc": np.percentile([t.pdc_delta for t in real_fit], [25, 50, 75])}
    if real_relaxation is not None:
        pooled["relaxation"] = np.percentile(real_relaxation, [25, 50, 75])

    def simulate(cand: FlatSlideSensor) -> tuple[list[TrialStats], dict[str, list[float]]]:
        out: list[TrialStats] = []
        values: dict[str, list[float]] = {"pdc": [], "relaxation": []}
        for d in draws:
            stats, (offsets, _) = compare_real.trial_offsets(sense_flat_slide(d, sensor=cand))
            out.append(stats)
            values["pdc"].append(stats.pdc_delta)
            values["relaxation"].append(pdc_relaxation(offsets))
        return out, values

    scores, best, best_cost = [], sensor, math.inf
    for skin, relaxed, tau in itertools.product(SKIN_COMPLIANCE_GRID, CONTACT_RELAXED_GRID,
                                                CONTACT_TIME_GRID_S):
        cand = sensor.replace(skin_compliance_mm_per_n=skin, relaxed_fraction=relaxed,
                              relaxation_time_s=tau)
        sim, _ = simulate(cand)
        pdc = float(np.median([t.pdc_delta for t in sim]))
        fluid = np.asarray(cand.electrode_fluid_counts_per_n) * np.clip(
            real_ele / np.maximum(electrode_medians(sim), 1.0), 0.3, 3.0)
        cand = cand.replace(
            pdc_gain=clip_to_range("pdc_gain",
                                   cand.pdc_gain * target[5]["real_median"] / max(pdc, 1.0)),
            electrode_fluid_counts_per_n=tuple(
                clip_to_range("electrode_fluid_counts_per_n", float(v)) for v in fluid))
        sim, values = simulate(cand)
        cost = sum(z ** 2 for z in median_z(trial_medians(sim), target, CONTACT_ROWS))
        row: dict[str, float] = {"skin_compliance_mm_per_n": skin, "relaxed_fraction": relaxed,
                                 "relaxation_time_s": tau, "pdc_gain": cand.pdc_gain}
        for key, q_real in pooled.items():
            q = np.percentile(values[key], [25, 50, 75])
            cost += float(np.sum(((q - q_real) / max(q_real[2] - q_real[0], 1e-6)) ** 2))
            row.update({f"{key}_q25": float(q[0]), f"{key}_median": float(q[1]),
                        f"{key}_q75": float(q[2])})
        row["cost"] = float(cost)
        scores.append(row)
        print(f"skin {skin:g} mm/N, relaxed {relaxed:g}, tau {tau:g} s: PDC gain "
              f"{cand.pdc_gain:.3f}, " + ", ".join(
                  f"{key} quartiles {row[key + '_q25']:.3g} {row[key + '_median']:.3g} "
                  f"{row[key + '_q75']:.3g} (real " + " ".join(f"{v:.3g}" for v in q_real)
                  + ")" for key, q_real in pooled.items()) + f", cost {cost:.3f}",
              file=sys.stderr)
        if cost < best_cost:
            best, best_cost = cand, float(cost)
    return best, scores
