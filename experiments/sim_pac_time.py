"""What makes the real PAC fall late in a trial: the stage's motion or the force?

Run from the project root::

    python -m experiments.sim_pac_time [--half calibration] [--experimental NAME]

Label-free, on the real recordings (read in place) or on simulated trials of a tried
model (``experiments.sim_experimental``): per trial, over 0.25 s windows, the RMS of
PAC's stage band (6-100 Hz, where the rig's own vibration is), of its texture band
(455-1100 Hz) and the mean PDC, each over its value at 0.3-1 s after touch-down. A stage
that slows before the end of the record would make the fall start at one time from
touch-down on every material and move the texture band with it; a stage vibration passed
on by the contact makes the stage band follow the force (PDC), and the lag that best
explains one by the other says how. The per-material lines are for reading only (the
material names come with the trials, nothing is fitted on them).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
from biotac_driver_sim.flat_slide import FlatSlideDraw, draw_flat_slide, sense_flat_slide
from biotac_driver_sim.flat_slide_experimental import FlatSlideExperimental
from biotac_driver_sim.objects import materials_library
from numpy.typing import NDArray
from scipy import optimize, signal
from tactile_common.layout import FRAME_RATE_HZ, N_PAC, PAC, PAC_RATE_HZ, PDC
from tactile_common.recordings import NpzRecording, RecordingError

from experiments import compare_real
from experiments.compare_real import DEFAULT_DATA
from experiments.sim_experimental import EXPERIMENTS, material_session
from experiments.sim_stats import HIGH_BAND_HZ, RELAXATION_START_FRAMES, split

FloatArray = NDArray[np.float64]
STAGE_BAND_HZ: Final[tuple[float, float]] = (6.0, 100.0)
"""PAC's band of the rig's own vibration (the PAC high-pass corner to the texture's)."""
WINDOW_FRAMES: Final[int] = 25
"""0.25 s windows."""
SKIP_WINDOWS: Final[int] = 4
"""The first second (touch-down and the stage's acceleration) is left out of the fits."""
FALL_LEVEL: Final[float] = 0.7
"""The stage band has fallen once its 1 s running mean is below this share of 0.3-1 s."""
LAGS_S: Final[tuple[float, ...]] = (0.0, 0.25, 0.5, 1.0, 1.5, 2.0)
PDC_BINS: Final[tuple[float, ...]] = (0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0)
"""Edges of the PDC-over-0.3-1 s bins the stage band's median is read in."""
_STAGE_SOS: Final[FloatArray] = signal.butter(4, STAGE_BAND_HZ, btype="bandpass",
                                              fs=PAC_RATE_HZ, output="sos")
_HIGH_SOS: Final[FloatArray] = signal.butter(4, HIGH_BAND_HZ, btype="bandpass",
                                             fs=PAC_RATE_HZ, output="sos")


@dataclass(frozen=True)
class TimeCourse:
    """One trial's windows, each over its 0.3-1 s value."""

    label: str
    rms: float  # PAC RMS over the whole trial (counts), as ``compare_real``'s
    pac: FloatArray  # PAC RMS
    stage: FloatArray  # 6-100 Hz PAC RMS
    texture: FloatArray  # 455-1100 Hz PAC RMS
    pdc: FloatArray  # mean PDC offset
    duration_s: float


def time_course(label: str, frames: FloatArray) -> TimeCourse:
    """The windows of one trial's offset frames ``(n, 44)``."""
    pac = frames[:, PAC].ravel()
    pac = pac - pac.mean()
    n = frames.shape[0] // WINDOW_FRAMES
    a, b = RELAXATION_START_FRAMES

    def ratio(x: FloatArray) -> FloatArray:
        w = x[: n * WINDOW_FRAMES * N_PAC].reshape(n, -1).std(axis=1)
        return np.asarray(w / max(float(x[a * N_PAC:b * N_PAC].std()), 1e-9))

    pdc = frames[: n * WINDOW_FRAMES, PDC].reshape(n, -1).mean(axis=1)
    return TimeCourse(label, float(pac.std()), ratio(pac),
                      ratio(signal.sosfiltfilt(_STAGE_SOS, pac)),
                      ratio(signal.sosfiltfilt(_HIGH_SOS, pac)),
                      pdc / max(float(frames[a:b, PDC].mean()), 1.0),
                      frames.shape[0] / FRAME_RATE_HZ)


def per_second(courses: Sequence[TimeCourse], key: str) -> list[float]:
    """Medians over trials of ``key`` per second from 1 s (whole seconds before the last)
    and over the last second (8 s trials: 1-2, ..., 6-7 s and the last)."""
    per = 1000 // (10 * WINDOW_FRAMES)
    values = [getattr(c, key) for c in courses]
    seconds = round(min(c.duration_s for c in courses)) - 1
    out = [float(np.median([v[k * per:(k + 1) * per].mean() for v in values]))
           for k in range(1, seconds)]
    return [*out, float(np.median([v[-per:].mean() for v in values]))]


def fall_time(course: TimeCourse) -> float:
    """Seconds after touch-down at which the stage band's 1 s running mean first falls
    below :data:`FALL_LEVEL` after the first second (NaN: it never does)."""
    run = np.convolve(course.stage, np.ones(SKIP_WINDOWS) / SKIP_WINDOWS, "valid")
    late = np.flatnonzero((np.arange(run.size) >= SKIP_WINDOWS) & (run < FALL_LEVEL))
    return (float(late[0] + SKIP_WINDOWS / 2) * WINDOW_FRAMES / FRAME_RATE_HZ
            if late.size else math.nan)


def lagged_pairs(courses: Sequence[TimeCourse], lag_s: float) -> tuple[FloatArray, FloatArray]:
    """(PDC ratio ``lag_s`` earlier, stage-band ratio) of every window after the first
    second, pooled over the trials."""
    lag = round(lag_s * FRAME_RATE_HZ / WINDOW_FRAMES)
    xs, ys = [], []
    for c in courses:
        k = np.arange(SKIP_WINDOWS + lag, c.stage.size)
        xs.append(c.pdc[k - lag])
        ys.append(c.stage[k])
    return np.concatenate(xs), np.concatenate(ys)


def binned_r2(x: FloatArray, y: FloatArray, edges: Sequence[float] = PDC_BINS) -> float:
    """Share of the variance of log ``y`` that its median in each bin of ``x`` explains
    (how well ``x`` alone, through any monotone or not curve, tells ``y``)."""
    ly = np.log(np.maximum(y, 1e-3))
    b = np.digitize(x, edges)
    fit = np.zeros_like(ly)
    for k in np.unique(b):
        fit[b == k] = np.median(ly[b == k])
    return float(1.0 - np.sum((ly - fit) ** 2) / np.sum((ly - ly.mean()) ** 2))


def binned_medians(x: FloatArray, y: FloatArray,
                   edges: Sequence[float] = PDC_BINS) -> list[float]:
    """Median of ``y`` in each bin of ``x`` (below the first edge, ..., above the last)."""
    b = np.digitize(x, edges)
    return [float(np.median(y[b == k])) if np.any(b == k) else math.nan
            for k in range(len(edges) + 1)]


def ramp_better(course: TimeCourse) -> bool | None:
    """Whether the PDC ratio after the first second is fitted better (least squares) by a
    straight ramp to 0 and a floor, ``max(a - b·t, 0) + c``, than by a relaxation to a
    floor, ``a·e^(-t/τ) + c`` (three parameters each); None if a fit fails."""
    t: FloatArray = ((np.arange(course.pdc.size, dtype=np.float64) + 0.5)
                     * (WINDOW_FRAMES / FRAME_RATE_HZ))[SKIP_WINDOWS:]
    y: FloatArray = course.pdc[SKIP_WINDOWS:]

    def creep(x: FloatArray, a: float, tau: float, c: float) -> FloatArray:
        return np.asarray(a * np.exp(-x / tau) + c)

    def ramp(x: FloatArray, a: float, b: float, c: float) -> FloatArray:
        return np.asarray(np.maximum(a - b * x, 0.0) + c)

    try:
        pc = optimize.curve_fit(creep, t, y, p0=[1.0, 2.0, 0.0],
                                bounds=([0.0, 0.1, -0.1], [5.0, 50.0, 2.0]))[0]
        pr = optimize.curve_fit(ramp, t, y, p0=[1.0, 0.15, 0.0],
                                bounds=([0.0, 0.0, -0.1], [5.0, 5.0, 2.0]))[0]
    except (RuntimeError, ValueError):
        return None
    return bool(np.sum((y - ramp(t, *pr)) ** 2) < np.sum((y - creep(t, *pc)) ** 2))


def real_courses(data: Path, names: set[str] | None) -> list[TimeCourse]:
    """The real trials' time courses (of the materials in ``names``; all if None)."""
    rec = NpzRecording.load(data / "biotac_slide_20_50.npz")
    frames = rec.frames.astype(np.float64)
    labels = [str(rec.material_names[m - 1]) for m in rec.material]
    return [time_course(labels[i], frames[rec.offsets[i]:rec.offsets[i + 1]])
            for i in range(len(labels)) if names is None or labels[i] in names]


def simulated_draws(names: Sequence[str], per_material: int, seed: int,
                    options: FlatSlideExperimental) -> list[FlatSlideDraw]:
    """``per_material`` drawn trials of each of ``names`` with ``options`` (each
    material in its recording session, as the comparison draws them)."""
    library = materials_library()
    rng = np.random.default_rng(seed)
    return [draw_flat_slide(library[n], rng, experimental=options,
                            session=material_session(n, seed, options))
            for n in names for _ in range(per_material)]


def simulated_courses(names: Sequence[str], per_material: int, seed: int,
                      experimental: str) -> list[TimeCourse]:
    """Time courses of simulated trials of the tried model ``experimental``."""
    sensor, options = EXPERIMENTS[experimental]
    return [time_course(d.obj.name, compare_real.trial_offsets(
        sense_flat_slide(d, sensor=sensor))[1][0])
        for d in simulated_draws(names, per_material, seed, options)]


FIT_LAGS_S: Final[tuple[float, ...]] = (0.0, 0.5, 1.0, 1.5, 2.0, 3.0)
FIT_HALVES_N: Final[tuple[float, ...]] = (0.02, 0.03, 0.05)
FIT_MODEL: Final[str] = "composite"
"""The tried model the lag is fitted on (its F_half, level and exponent the start)."""


def profile_cost(sim: Sequence[TimeCourse], real: Sequence[TimeCourse],
                 key: str = "pac") -> float:
    """Sum of squared differences of the 8 s trials' per-second ``key`` profiles (PAC RMS by
    default)."""
    def profile(courses: Sequence[TimeCourse]) -> FloatArray:
        return np.array(per_second([c for c in courses if round(c.duration_s) == 8], key))
    return float(np.sum((profile(sim) - profile(real)) ** 2))


def fit_stage_lag(data: Path, per_material: int, seed: int,
                  lags: Sequence[float] = FIT_LAGS_S, halves: Sequence[float] = FIT_HALVES_N,
                  model: str = FIT_MODEL) -> list[dict[str, float]]:
    """Grid over the lag and F_half on the calibration half, no labels: at each point the
    stage level is re-set so the median PAC RMS is the real one, and the point is scored
    by :func:`profile_cost`; the same draws for every point. Best first."""
    names = split(materials_library())[0]
    real = real_courses(data, set(names))
    target = float(np.median([c.rms for c in real]))
    sensor, options = EXPERIMENTS[model]
    draws = simulated_draws(names, per_material, seed, options)
    rows = []
    for half in halves:
        for lag in lags:
            opts = dataclasses.replace(options, stage_half_n=half, stage_lag_s=lag)
            level = sensor.stage_fluctuation
            for _ in range(3):
                cand = sensor.replace(stage_fluctuation=level)
                sim = [time_course(d.obj.name, compare_real.trial_offsets(sense_flat_slide(
                    dataclasses.replace(d, experimental=opts), sensor=cand))[1][0])
                    for d in draws]
                level *= target / float(np.median([c.rms for c in sim]))
            rows.append({"stage_half_n": half, "stage_lag_s": lag,
                         "stage_fluctuation": float(cand.stage_fluctuation),
                         "pac_rms_median": float(np.median([c.rms for c in sim])),
                         "cost": profile_cost(sim, real),
                         "lag1_r2": binned_r2(*lagged_pairs(sim, 1.0))})
    return sorted(rows, key=lambda r: r["cost"])


def report(courses: Sequence[TimeCourse]) -> str:
    """Per-second profiles by trial length, lag fits, the PDC bins, per-material falls."""
    lines = []
    for dur in sorted({round(c.duration_s) for c in courses}):
        group = [c for c in courses if round(c.duration_s) == dur]
        lines.append(f"{dur} s trials ({len(group)}), per second from 1 s, last second last:")
        for key in ("pac", "stage", "texture", "pdc"):
            lines.append(f"  {key:8s}" + " ".join(f"{v:.2f}" for v in per_second(group, key)))
    lines.append("R² of log stage band on the PDC ratio (binned) at lag " + ", ".join(
        f"{lag:g} s {binned_r2(*lagged_pairs(courses, lag)):.3f}" for lag in LAGS_S))
    x, y = lagged_pairs(courses, 0.0)
    labels = [f"<{PDC_BINS[0]}"] + [f">={e}" for e in PDC_BINS]
    lines.append("stage band by PDC ratio " + " ".join(
        f"{b}:{m:.2f}" for b, m in zip(labels, binned_medians(x, y), strict=True)))
    ramps = [r for r in (ramp_better(c) for c in courses) if r is not None]
    lines.append(f"PDC after 1 s fitted better by a ramp to 0 than by a relaxation: "
                 f"{sum(ramps)} of {len(ramps)} trials")
    lines.append("material | fall time median [IQR] s (never) | last second stage / PDC")
    for name in dict.fromkeys(c.label for c in courses):
        group = [c for c in courses if c.label == name]
        falls = np.array([fall_time(c) for c in group])
        q = (np.nanpercentile(falls, [50, 25, 75]) if np.isfinite(falls).any()
             else [math.nan] * 3)
        lines.append(f"  {name}: {q[0]:.2f} [{q[1]:.2f}, {q[2]:.2f}] "
                     f"({int(np.isnan(falls).sum())}) | "
                     f"{per_second(group, 'stage')[-1]:.2f} / {per_second(group, 'pdc')[-1]:.2f}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Print the time-course analysis of the real trials or of a simulated model."""
    parser = argparse.ArgumentParser(prog="python -m experiments.sim_pac_time",
                                     description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA, help="real dataset folder")
    parser.add_argument("--half", choices=("all", "calibration"), default="all")
    parser.add_argument("--experimental", choices=sorted(EXPERIMENTS), default=None,
                        help="simulate this tried model instead of reading the real trials")
    parser.add_argument("--per-material", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--fit", action="store_true",
                        help="fit the contact-coupled stage's lag on the calibration half")
    parser.add_argument("--fit-model", choices=sorted(EXPERIMENTS), default=FIT_MODEL)
    parser.add_argument("--lags", type=float, nargs="+", default=list(FIT_LAGS_S))
    parser.add_argument("--halves", type=float, nargs="+", default=list(FIT_HALVES_N))
    args = parser.parse_args(argv)
    if args.fit:
        for r in fit_stage_lag(args.data, args.per_material, args.seed, args.lags,
                               args.halves, args.fit_model):
            print(" ".join(f"{k} {v:.4g}" for k, v in r.items()))
        return 0
    library = materials_library()
    names = split(library)[0] if args.half == "calibration" else library.names()
    if args.experimental is not None:
        courses = simulated_courses(names, args.per_material, args.seed, args.experimental)
    else:
        try:
            courses = real_courses(args.data, set(names))
        except (RecordingError, FileNotFoundError) as exc:
            print(f"sim-pac-time: {exc}", file=sys.stderr)
            return 2
    print(report(courses))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
