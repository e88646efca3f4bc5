"""Fit the tilted stroke (the held indentation lost along the travel) on the calibration half.

Run from the project root::

    python -m experiments.sim_tilt [--per-material N] [--seed S]

``experiments.sim_pac_time`` found the real PDC falling as a ramp rather than a creep and
reaching 0 on the hard samples 4-6 s after touch-down, the stage band following it. This
grid (the surface's tilt x the fingertip's relaxed fraction, on the composite model) is
scored without labels on the calibration half: the per-second profiles of PDC and of PAC
RMS (8 s trials, each over its 0.3-1 s value; sum of squared differences from the real
ones). At each point the PDC gain and each electrode's fluid response are re-set by the
ratio of real to simulated medians and the stage level so the median PAC RMS is the real
one, all on the same draws.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Final

import numpy as np
from biotac_driver_sim.flat_slide import FlatSlideDraw, FlatSlideSensor, sense_flat_slide
from biotac_driver_sim.objects import materials_library
from tactile_common.recordings import RecordingError

from experiments import compare_real
from experiments.compare_real import DEFAULT_DATA, TrialStats
from experiments.sim_experimental import EXPERIMENTS
from experiments.sim_pac_time import (
    TimeCourse,
    profile_cost,
    real_courses,
    simulated_draws,
    time_course,
)
from experiments.sim_stats import electrode_medians, split

TILTS_MRAD: Final[tuple[float, ...]] = (0.0, 1.0, 1.5, 2.0, 3.0)
RELAXED_FRACTIONS: Final[tuple[float, ...]] = (0.05, 0.2, 0.35, 0.5)
BASE_MODEL: Final[str] = "composite"


def _sense(draws: Sequence[FlatSlideDraw], sensor: FlatSlideSensor
           ) -> tuple[list[TrialStats], list[TimeCourse]]:
    stats, courses = [], []
    for d in draws:
        s, (offsets, _) = compare_real.trial_offsets(sense_flat_slide(d, sensor=sensor))
        stats.append(s)
        courses.append(time_course(d.obj.name, offsets))
    return stats, courses


def fit_tilt(data: Path, per_material: int, seed: int,
             tilts: Sequence[float] = TILTS_MRAD,
             relaxed: Sequence[float] = RELAXED_FRACTIONS
             ) -> list[tuple[dict[str, float], FlatSlideSensor]]:
    """The grid (see the module's docstring): each point's row and re-set sensor, best
    first."""
    names = split(materials_library())[0]
    real = real_courses(data, set(names))
    real_stats = [t for t in compare_real.real_trials(data)[0] if t.label in set(names)]
    real_pdc = float(np.median([t.pdc_delta for t in real_stats]))
    real_ele = electrode_medians(real_stats)
    target = float(np.median([c.rms for c in real]))
    sensor, options = EXPERIMENTS[BASE_MODEL]
    draws = simulated_draws(names, per_material, seed, options)
    rows = []
    for tilt, frac in itertools.product(tilts, relaxed):
        opts = dataclasses.replace(options, indentation_tilt_mrad=tilt)
        tilted = [dataclasses.replace(d, experimental=opts) for d in draws]
        cand = sensor.replace(relaxed_fraction=frac)
        for _ in range(3):
            stats, courses = _sense(tilted, cand)
            fluid = np.asarray(cand.electrode_fluid_counts_per_n) * np.clip(
                real_ele / np.maximum(electrode_medians(stats), 1.0), 0.3, 3.0)
            cand = cand.replace(
                pdc_gain=float(np.clip(cand.pdc_gain * real_pdc / max(float(np.median(
                    [t.pdc_delta for t in stats])), 1e-3), 0.1, 3.0)),
                electrode_fluid_counts_per_n=tuple(float(v) for v in fluid),
                stage_fluctuation=float(np.clip(cand.stage_fluctuation * target / float(
                    np.median([c.rms for c in courses])), 0.0, 1.0)))
        stats, courses = _sense(tilted, cand)
        pdc_error, pac_error = (profile_cost(courses, real, key) for key in ("pdc", "pac"))
        rows.append(({"tilt_mrad": tilt, "relaxed_fraction": frac,
                     "pdc_gain": cand.pdc_gain, "stage_fluctuation": cand.stage_fluctuation,
                     "pdc_error": pdc_error, "pac_error": pac_error,
                     "cost": pdc_error + pac_error}, cand))
    return sorted(rows, key=lambda r: r[0]["cost"])


def main(argv: Sequence[str] | None = None) -> int:
    """Print the grid's rows, best first."""
    parser = argparse.ArgumentParser(prog="python -m experiments.sim_tilt",
                                     description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA, help="real dataset folder")
    parser.add_argument("--per-material", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tilts", type=float, nargs="+", default=list(TILTS_MRAD))
    parser.add_argument("--relaxed", type=float, nargs="+", default=list(RELAXED_FRACTIONS))
    args = parser.parse_args(argv)
    try:
        rows = fit_tilt(args.data, args.per_material, args.seed, args.tilts, args.relaxed)
    except (FileNotFoundError, RecordingError) as exc:
        print(f"sim_tilt: {exc}", file=sys.stderr)
        return 2
    for r, _ in rows:
        print(" ".join(f"{k} {v:.4g}" for k, v in r.items()))
    fluid = rows[0][1].electrode_fluid_counts_per_n
    print("best point's electrode fluid responses: " + ", ".join(f"{v:.3g}" for v in fluid))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
