"""Is the real data's between-material contact variance a recording-session effect?

Run from the project root::

    python -m experiments.sim_sessions [--cache DIR] [--out DIR] [--experimental NAME]

Measured on the real recordings (read in place): when each material's block of trials was
recorded, whether per-trial markers of the rig's state (the offsets at touch-down, the
thermal channels, the press over 0.3-1 s) step between blocks, whether the contact
descriptors' block means follow the recording time (slow drift), the day or the press of
the block, and how much of their within-block variance a linear trend over the block
explains, and how each follows the trial's own press within its block (the pooled slope
on the log press and its R²: the simulator's PAC cues do not follow it, the real ones
do). Then the spread of a per-block press is calibrated on the calibration half's
blocks only: the real spread across blocks of the log press, over what the simulated
materials already give without a block effect, divided by the simulated press's response
to its touch-down force. No per-material value is used. ``--experimental NAME`` draws
the simulated trials with a tried model (``experiments.sim_experimental``; its session
press, the quantity calibrated, left out).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Final

import numpy as np
from biotac_driver_sim.flat_slide import draw_flat_slide, sense_flat_slide
from biotac_driver_sim.objects import materials_library
from numpy.typing import NDArray
from tactile_common.layout import ELECTRODES, PDC, TAC, TDC
from tactile_common.recordings import NpzRecording, RecordingError
from texture_features.descriptors import DEFAULT_CONFIG

from experiments import compare_real
from experiments.compare_real import DEFAULT_DATA
from experiments.datasets import real_set
from experiments.results_io import write_json
from experiments.sim_experimental import EXPERIMENTS
from experiments.sim_stats import RELAXATION_START_FRAMES, group_spread, pac_flatness, split

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int_]
NAME: Final[str] = "sim-sessions"
PRESS: Final[str] = "log PDC 0.3-1 s (the press)"
CONTACT_CUES: Final[tuple[str, ...]] = (
    "pdc_log_activity", "pdc_mobility", "pdc_complexity", "pdc_median_minus_p5",
    "pdc_p95_minus_p5", "pdc_end_minus_start", "electrode_log_activity",
    "electrode_mobility", "electrode_complexity",
)
"""The descriptors whose between/within ratio the simulator misses most (the contact)."""
PAC_CUES: Final[tuple[str, ...]] = (
    "pac_log_activity", "pac_mobility", "pac_complexity",
    "pac_band03_24.14_32.39hz_log_power", "pac_band07_78.18_104.9hz_log_power",
    "pac_band10_188.7_253.2hz_log_power", "pac_band13_455.7_611.2hz_log_power",
    "pac_band15_820_1100hz_log_power",
)
"""The PAC descriptors (level, shape, a low, middle and high band) whose dependence on the
press the simulator and the rig are compared on."""
SENSITIVITY_STEP: Final[float] = 0.2
"""Log press step by which the simulated press's response is measured."""


def log_press(frames: FloatArray) -> float:
    """Log of the mean PDC offset 0.3-1 s after touch-down: the press the rig set."""
    return math.log(max(float(frames[slice(*RELAXATION_START_FRAMES), PDC].mean()), 1.0))


def markers(frames: FloatArray) -> dict[str, float]:
    """Per-trial markers of the rig's state at touch-down and of the block's press."""
    return {
        "PDC at touch-down (first frame)": float(frames[0, PDC]),
        "electrode mean at touch-down": float(frames[0, ELECTRODES].mean()),
        "TDC over the first 0.1 s": float(frames[:10, TDC].mean()),
        "TAC over the first 50 ms": float(frames[:5, TAC].mean()),
        PRESS: log_press(frames),
    }


def block_spread(values: FloatArray, blocks: IntArray) -> tuple[float, float]:
    """(variance of the block means, mean within-block variance) of one per-trial value."""
    between, within = group_spread(values, blocks)
    return float(between), float(within)


def block_variance(values: FloatArray, blocks: IntArray) -> float:
    """Variance of the blocks' true means: that of the block means less what the
    within-block spread alone puts into them (within / n per block)."""
    between, within = block_spread(values, blocks)
    n = float(np.mean(np.unique(blocks, return_counts=True)[1]))
    return between - within / n


def trend_share(values: FloatArray, blocks: IntArray, order: IntArray) -> float:
    """Share of the within-block variance a linear trend over each block's recording order
    explains (about 1/n for none)."""
    res = tot = 0.0
    for b in np.unique(blocks):
        x, o = values[blocks == b], order[blocks == b]
        res += float(np.sum((x - np.polyval(np.polyfit(o, x, 1), o)) ** 2))
        tot += float(np.sum((x - x.mean()) ** 2))
    return 1.0 - res / tot


def within_block_fit(values: FloatArray, press: FloatArray,
                     blocks: IntArray) -> tuple[float, float]:
    """(slope, R²) of ``values`` on ``press`` within blocks: both less their block means,
    one slope pooled over all blocks, so a step between blocks does not enter."""
    v, p = values.astype(np.float64), press.astype(np.float64)
    for b in np.unique(blocks):
        m = blocks == b
        v[m] -= v[m].mean()
        p[m] -= p[m].mean()
    slope = float(v @ p / (p @ p))
    return slope, float(1.0 - np.sum((v - slope * p) ** 2) / np.sum(v ** 2))


def r_squared(y: FloatArray, *columns: FloatArray) -> float:
    """Share of the variance of ``y`` a least-squares fit on ``columns`` explains."""
    a = np.column_stack([np.ones(len(y)), *columns])
    fit = a @ np.linalg.lstsq(a, y, rcond=None)[0]
    return float(1.0 - np.sum((y - fit) ** 2) / np.sum((y - y.mean()) ** 2))


def press_spread(real_block_variance: float, sim_block_variance: float,
                 response: float) -> float:
    """Log spread of a per-block press factor that adds the real blocks' press variance
    the simulated materials lack, given the simulated log press's ``response`` per unit
    log press factor (0 when the simulation already spreads as much)."""
    return math.sqrt(max(real_block_variance - sim_block_variance, 0.0)) / response


def simulated_press(names: Sequence[str], per_material: int, seed: int,
                    factor: float = 1.0, experimental: str = "none"
                    ) -> tuple[FloatArray, IntArray]:
    """Log press of ``per_material`` simulated trials of each of ``names`` (one block
    each), every touch-down force times ``factor`` (the same random numbers for any), with
    the shipped simulator or the tried model ``experimental`` (no session press)."""
    sensor, options = EXPERIMENTS[experimental]
    library = materials_library()
    rng = np.random.default_rng(seed)
    values, blocks = [], []
    for b, name in enumerate(names):
        for _ in range(per_material):
            draw = draw_flat_slide(library[name], rng, experimental=options)
            if factor != 1.0:
                draw = dataclasses.replace(draw, force0_n=draw.force0_n * factor)
            trial = sense_flat_slide(draw, sensor=sensor)
            values.append(log_press(compare_real.trial_offsets(trial)[1][0]))
            blocks.append(b)
    return np.asarray(values), np.asarray(blocks)


def press_response(names: Sequence[str], per_material: int, seed: int,
                   experimental: str = "none") -> float:
    """Mean change of the simulated log press per unit log touch-down force (the same
    trials at the nominal force and ``SENSITIVITY_STEP`` above it)."""
    low, _ = simulated_press(names, per_material, seed, 1.0, experimental)
    high, _ = simulated_press(names, per_material, seed, math.exp(SENSITIVITY_STEP),
                              experimental)
    return float(np.mean(high - low)) / SENSITIVITY_STEP


def block_rows(cols: dict[str, FloatArray], blocks: IntArray, order: IntArray,
               regressors: dict[str, FloatArray],
               press: FloatArray) -> list[dict[str, float | str]]:
    """Per column: between/within ratio, trend share, the within-block slope and R² on the
    trial's ``press`` and the R² of its block means on each of ``regressors`` (one value
    per block, in the order of ``np.unique(blocks)``)."""
    rows: list[dict[str, float | str]] = []
    for name, v in cols.items():
        between, within = block_spread(v, blocks)
        means = np.array([v[blocks == b].mean() for b in np.unique(blocks)])
        slope, r2 = within_block_fit(v, press, blocks)
        row: dict[str, float | str] = {"name": name, "between_within": between / within,
                                       "trend_share": trend_share(v, blocks, order),
                                       "within_press_slope": slope, "within_press_r2": r2}
        row.update({k: r_squared(means, x) for k, x in regressors.items()})
        rows.append(row)
    return rows


def analyse(data: Path, cache: Path | None, per_material: int, seed: int,
            experimental: str = "none") -> dict[str, Any]:
    """The block analysis of the real recordings and the press spread calibrated on the
    calibration half (see the module's docstring)."""
    recording = NpzRecording.load(data / "biotac_slide_20_50.npz")
    frames = recording.frames.astype(np.float64)
    offsets, material = recording.offsets, recording.material.astype(int)
    names = list(recording.material_names)
    start = recording.timestamp[offsets[:-1]]
    end = recording.timestamp[offsets[1:] - 1]
    ids = np.unique(material)
    order = np.zeros(len(material), dtype=int)
    for b in ids:
        idx = np.flatnonzero(material == b)
        order[idx[np.argsort(start[idx])]] = np.arange(idx.size)
    first = np.array([start[material == b].min() for b in ids])
    last = np.array([end[material == b].max() for b in ids])
    in_time = np.argsort(first)
    days = (first // 86400 - first.min() // 86400).astype(int)
    gaps = first[in_time][1:] - last[in_time][:-1]
    per_trial = [markers(frames[offsets[i]:offsets[i + 1]]) for i in range(len(material))]
    cols = {k: np.array([m[k] for m in per_trial]) for k in per_trial[0]}
    stats = compare_real.real_trials(data)[0]
    cols["log PAC RMS"] = np.log([t.pac_rms for t in stats])
    cols["PAC spectral flatness 100-1100 Hz"] = np.array([pac_flatness(t) for t in stats])
    real = real_set(DEFAULT_CONFIG, path=data / "biotac_slide_20_50.npz", cache_dir=cache)
    cols.update({k: real.X[:, real.names.index(k)] for k in CONTACT_CUES + PAC_CUES})
    library = materials_library()
    regressors = {
        "time": (first - first.min()) / 3600.0,
        "day": np.eye(days.max() + 1)[days][:, 1:],
        "compliance": np.log([library[names[b - 1]].compliance_mm_per_n for b in ids]),
        "press": np.array([cols[PRESS][material == b].mean() for b in ids]),
    }
    fit, _ = split(library)
    odd = np.isin(material, [names.index(m) + 1 for m in fit])
    real_var = block_variance(cols[PRESS][odd], material[odd])
    sim_var = block_variance(*simulated_press(fit, per_material, seed, 1.0, experimental))
    response = press_response(fit, per_material, seed, experimental)
    return {
        "recording_order": [int(ids[i]) for i in in_time],
        "block_minutes": [float(np.min(last - first) / 60), float(np.max(last - first) / 60)],
        "gap_minutes": [float(gaps.min() / 60), float(gaps.max() / 60)],
        "day_of_block": [int(d) + 1 for d in days],
        "rows": block_rows(cols, material, order, regressors, cols[PRESS]),
        "calibration_half": {
            "real_block_variance_log_press": real_var,
            "sim_block_variance_log_press": sim_var,
            "press_response": response,
            "press_spread": press_spread(real_var, sim_var, response),
            "per_material": per_material, "seed": seed, "experimental": experimental,
        },
    }


def report(result: dict[str, Any]) -> str:
    """The analysis as printed: block times, the per-column table, the calibration."""
    lo, hi = result["block_minutes"]
    g0, g1 = result["gap_minutes"]
    lines = [
        "recording order: " + " ".join(str(b) for b in result["recording_order"]),
        f"block lengths {lo:.0f}-{hi:.0f} min; gaps between blocks {g0:.0f} min to "
        f"{g1 / 60:.1f} h; day of each block {result['day_of_block']}",
        "| per trial | between/within | trend share | within-block slope on the press "
        "| within-block R² | R² time | R² day | R² compliance | R² press |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        lines.append(f"| {r['name']} | {r['between_within']:.2f} | {r['trend_share']:.2f} | "
                     f"{r['within_press_slope']:+.3g} | {r['within_press_r2']:.2f} | "
                     f"{r['time']:.2f} | {r['day']:.2f} | {r['compliance']:.2f} | "
                     f"{r['press']:.2f} |")
    c = result["calibration_half"]
    lines.append(
        f"calibration half: real between-block variance of the log press "
        f"{c['real_block_variance_log_press']:.4f}, simulated without a block effect "
        f"{c['sim_block_variance_log_press']:.4f}; press response {c['press_response']:.3f};"
        f" press spread {c['press_spread']:.3f}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Print the block analysis (and write it as JSON with ``--out``)."""
    parser = argparse.ArgumentParser(prog="python -m experiments.sim_sessions",
                                     description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA, help="real dataset folder")
    parser.add_argument("--cache", type=Path, default=None, help="descriptor cache folder")
    parser.add_argument("--out", type=Path, default=None, help="folder for sim-sessions.json")
    parser.add_argument("--per-material", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--experimental", choices=sorted(EXPERIMENTS), default="none",
                        help="simulate the calibration half with a tried, not adopted model")
    args = parser.parse_args(argv)
    try:
        result = analyse(args.data, args.cache, args.per_material, args.seed,
                         args.experimental)
    except (RecordingError, FileNotFoundError) as exc:
        print(f"{NAME}: {exc}", file=sys.stderr)
        return 2
    print(report(result))
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        print(f"wrote {write_json(args.out, NAME, result)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
