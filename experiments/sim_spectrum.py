"""Fit of the PAC spectrum's shape (high-pass corner, force-fluctuation bandwidth) on the
calibration half, with the force fluctuation's level re-set at every point.

``calibrate``'s shape grid keeps the fluctuation's level while it moves the bandwidth, so
a wider band also raises PAC RMS and the grid scores both at once; here each point first
brings the PAC RMS median back to the real one (the level scales, the share between stage
and friction stays) and is then scored on the spectral rows alone (mean frequency and the
three band fractions). Calibration half only, no material labels; run by
``python -m experiments.sim_vs_real --fit-spectrum``.
"""

from __future__ import annotations

import itertools
import sys
from collections.abc import Sequence
from typing import Final

import numpy as np
from biotac_driver_sim.flat_slide import FlatSlideSensor, draw_flat_slide
from biotac_driver_sim.objects import ObjectLibrary

from biotac_driver_sim import flat_slide
from experiments.compare_real import TRIAL_STATISTICS, TrialStats
from experiments.sim_calibration import (
    FIT_PER_MATERIAL,
    PAC_LOW_GRID_HZ,
    SPECTRAL_ROWS,
    clip_to_range,
    median_z,
    simulate_stats,
    trial_medians,
)
from experiments.sim_stats import statistics_table

SPECTRUM_LOW_GRID_HZ: Final[tuple[float, ...]] = PAC_LOW_GRID_HZ
"""PAC high-pass corners the spectrum fit tries: the sensor fit's."""
SPECTRUM_BANDWIDTH_GRID_HZ: Final[tuple[float, ...]] = (2.0, 3.0, 4.0, 6.0, 8.0, 16.0)
"""Bandwidths of the force fluctuation (stage and friction) the spectrum fit tries."""


def calibrate_spectrum(
    real: Sequence[TrialStats], library: ObjectLibrary, materials: Sequence[str],
    per_material: int = FIT_PER_MATERIAL, seed: int = 0,
    sensor: FlatSlideSensor = flat_slide.FLAT_SLIDE_SENSOR,
) -> tuple[FlatSlideSensor, list[dict[str, float]]]:
    """The (high-pass corner, bandwidth) of the grids whose spectral rows are nearest the
    real medians of ``materials``, ((sim - real) / real IQR)² summed, at the fluctuation
    level that matches the PAC RMS median. Returns the constants and one row per point."""
    wanted = set(materials)
    real_fit = [t for t in real if t.label in wanted]
    target = statistics_table(real_fit, real_fit)
    rng = np.random.default_rng(seed)
    draws = [draw_flat_slide(library[m], rng) for m in materials for _ in range(per_material)]

    def simulate(cand: FlatSlideSensor) -> list[float]:
        return trial_medians(simulate_stats(draws, cand))

    rows, best, best_cost = [], sensor, float("inf")
    for low, bandwidth in itertools.product(SPECTRUM_LOW_GRID_HZ, SPECTRUM_BANDWIDTH_GRID_HZ):
        cand = sensor.replace(pac_band_hz=(low, sensor.pac_band_hz[1]),
                              drag_bandwidth_hz=bandwidth)
        scale = target[0]["real_median"] / max(simulate(cand)[0], 1e-6)
        cand = cand.replace(
            stage_fluctuation=clip_to_range("stage_fluctuation", cand.stage_fluctuation * scale),
            drag_fluctuation=clip_to_range("drag_fluctuation", cand.drag_fluctuation * scale))
        got = simulate(cand)
        z = median_z(got, target, SPECTRAL_ROWS)
        cost = float(sum(zi ** 2 for zi in z))
        rows.append({"pac_low_hz": low, "drag_bandwidth_hz": bandwidth,
                     "stage_fluctuation": cand.stage_fluctuation, "pac_rms": got[0],
                     **{TRIAL_STATISTICS[i][0]: got[i] for i in SPECTRAL_ROWS}, "cost": cost})
        print(f"PAC high-pass {low:g} Hz, bandwidth {bandwidth:g} Hz: stage "
              f"{cand.stage_fluctuation:.3f}, PAC RMS {got[0]:.1f}, "
              + ", ".join(f"{got[i]:.3g} ({zi:+.2f} IQR)" for i, zi in zip(SPECTRAL_ROWS, z,
                                                                          strict=True))
              + f", cost {cost:.3f}", file=sys.stderr)
        if cost < best_cost:
            best, best_cost = cand, cost
    return best, rows
