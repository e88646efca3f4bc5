"""Why the simulated PAC cues tell the materials apart more than the real ones: which side.

Run from the project root::

    python -m experiments.sim_texture [--data DIR] [--cache DIR] [--per-material 50] [--seed 0]
                                      [--model NAME]
    python -m experiments.sim_texture --learning session [--seed 0] [--out DIR]
    python -m experiments.sim_texture --parts [--per-material 50] [--seed 0]
    python -m experiments.sim_texture --physics [--model NAME] [--per-material 20] [--seed 0]
    python -m experiments.sim_texture --fit-stiffness [--exponent 0.333] [--levels L ...]
                                      [--patch] [--vibration-gain G --pac-noise N]

A descriptor's between/within ratio (``experiments.sim_learning.between_within_ratios``)
can be too high because the material means are too far apart or because one material's
trials vary too little. Both are log powers (or Hz and a pure number for the Hjorth
mobility and complexity), so real and simulated spreads compare directly. For each PAC
log band and the PAC Hjorth numbers this prints the SD of the 20 material means
("between"), the mean over the materials of the SD of their trials ("within"), and the
ratio, on the real recordings (read in place) and on simulated flat-slide trials of every
material (the shipped simulator, ``--per-material`` each); the simulated within-material
SD again with the touch-down force's spread at 0 and with the stage speed's spread at 0
as well (what is left: which patch of the sample the trial reads, the slide direction,
the stage's fluctuation and the noise). Then the 18-141 Hz bands' between-material
variance split into the level (a material's mean over those bands) and the shape (the
bands about it), each material's level (its mean log power over those bands) real and
simulated, also with the texture pickup at its floor (``vibration_gain`` 0.05: what the
stage and the noise give), the rank correlation of the level with the library's RMS
surface height, and the share of the real level's variance that the block's press (log
PDC over 0.3-1 s, ``experiments.sim_sessions``) explains. No fit, no labels beyond the
material of each trial. ``--learning NAME`` instead runs the learning comparison of that
model with every descriptor and with the 18-141 Hz bands left out of the real and the
simulated descriptors alike; ``--parts`` the level of the materials furthest above the
real one as shipped and without each part of their surface (components, roughness,
stick-slip); ``--physics`` what the real level follows
(``experiments.sim_texture_physics``); ``--fit-stiffness`` fits the stage level with the
stage passed on through the contact's stiffness (the calibration half, no labels).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np
from biotac_driver_sim.objects import ObjectLibrary, ObjectSpec, materials_library
from numpy.typing import NDArray
from scipy import stats
from tactile_common.recordings import NpzRecording, RecordingError
from texture_features.descriptors import DEFAULT_CONFIG
from texture_features.errors import SourceFormatError

from experiments import sim_texture_physics as stp
from experiments.compare_real import DEFAULT_DATA
from experiments.datasets import DescriptorSet, real_set
from experiments.errors import DatasetMissingError
from experiments.sim_experimental import EXPERIMENTS
from experiments.sim_learning import LEARNING_REPS, learning_comparison, simulated_materials_set
from experiments.sim_sessions import log_press, r_squared
from experiments.sim_stats import group_spread

FloatArray = NDArray[np.float64]
NAME: Final[str] = "sim-texture"
HJORTH: Final[tuple[str, ...]] = ("pac_log_activity", "pac_mobility", "pac_complexity")
MID_BANDS_HZ: Final[tuple[float, float]] = (18.0, 141.0)
"""The bands whose simulated between/within ratio is 2-4 times the real one."""
ROUGH_MATERIALS: Final[tuple[str, ...]] = (
    "Carpet net", "Cork", "Cotton", "Bath towel", "Leather fake")
"""The materials whose simulated 18-141 Hz level is furthest above the real one."""
TEXTURE_FLOOR_GAIN: Final[float] = 0.05
"""The texture pickup's gain at the floor of its physical range (nothing of the texture)."""


def pac_band_names(names: Sequence[str]) -> list[str]:
    """The descriptor's PAC log-band names, in frequency order."""
    return [n for n in names if n.startswith("pac_band")]


def band_edges_hz(name: str) -> tuple[float, float]:
    """(low, high) of a band name such as ``pac_band02_18_24.14hz_log_power``."""
    low, high = name.split("_")[2:4]
    return float(low), float(high.removesuffix("hz"))


def mid_band_names(names: Sequence[str]) -> list[str]:
    """The PAC bands inside :data:`MID_BANDS_HZ`."""
    return [n for n in pac_band_names(names)
            if band_edges_hz(n)[0] >= MID_BANDS_HZ[0] - 1e-6
            and band_edges_hz(n)[1] <= MID_BANDS_HZ[1] + 1e-6]


@dataclass(frozen=True)
class Spread:
    """One descriptor's spread across and within the materials."""

    between_sd: float
    """SD of the material means."""
    within_sd: float
    """Mean over the materials of the SD of their trials."""
    ratio: float
    """Variance of the material means over the mean within-material variance."""


def spreads(values: FloatArray, labels: Sequence[str]) -> list[Spread]:
    """:class:`Spread` of each column of ``values`` (axis 0: the trials)."""
    groups = np.asarray(labels)
    between, within = group_spread(values, groups)
    within_sd = np.mean([values[groups == g].std(axis=0, ddof=1) for g in np.unique(groups)],
                        axis=0)
    return [Spread(float(math.sqrt(b)), float(s), float(b / w) if w > 0 else math.nan)
            for b, s, w in zip(between, within_sd, within, strict=True)]


def material_means(values: FloatArray, labels: Sequence[str], order: Sequence[str]
                   ) -> FloatArray:
    """(materials, columns) means of each material's trials, in ``order``."""
    groups = np.asarray(labels)
    return np.array([values[groups == m].mean(axis=0) for m in order])


def level_and_shape(means: FloatArray) -> tuple[FloatArray, float, float]:
    """(each material's level about the mean of all, level variance, shape variance) of
    per-material band means (materials, bands): the level is a material's mean over the
    bands; the two variances (across materials, the shape's averaged over the bands) add
    up to the mean between-material variance of the bands."""
    centred = means - means.mean(axis=0)
    level = centred.mean(axis=1)
    shape = centred - level[:, None]
    return (level, float(np.var(level, ddof=1)),
            float(np.mean(np.var(shape, axis=0, ddof=1))))


def rms_height_um(library: ObjectLibrary, name: str) -> float:
    """The library surface's RMS height: its random roughness and its sinusoidal
    components (amplitude ``a`` adds ``a²/2``)."""
    s = library[name].surface
    return math.sqrt(s.roughness_um ** 2 + sum(c.amplitude_um ** 2 / 2 for c in s.components))


def block_press(path: Path, order: Sequence[str]) -> FloatArray:
    """Each real material's mean log press over its block of trials, in ``order``."""
    recording = NpzRecording.load(path)
    frames = recording.frames
    press = np.array([log_press(frames[a:b].astype(np.float64))
                      for a, b in zip(recording.offsets[:-1], recording.offsets[1:],
                                      strict=True)])
    names = np.asarray(recording.material_names)[recording.material.astype(int) - 1]
    return np.array([press[names == m].mean() for m in order])


def analyse(data: Path, cache: Path | None, per_material: int, seed: int,
            experimental: str = "none") -> dict[str, Any]:
    """The spreads, the level/shape split and the per-material levels (module docstring)
    of the shipped simulator or the tried model ``experimental``."""
    library = materials_library()
    order = library.names()
    path = data / "biotac_slide_20_50.npz"
    real = real_set(DEFAULT_CONFIG, path=path, cache_dir=cache)
    press = block_press(path, order)
    sensor = EXPERIMENTS[experimental][0]
    sets: dict[str, DescriptorSet] = {
        "sim": simulated_materials_set(library, per_material, seed, experimental),
        "sim_force0": simulated_materials_set(library, per_material, seed, experimental,
                                              force_spread=0.0),
        "sim_force0_speed0": simulated_materials_set(library, per_material, seed,
                                                     experimental, force_spread=0.0,
                                                     speed_spread=0.0),
        "sim_texture_floor": simulated_materials_set(
            library, per_material, seed, experimental,
            sensor=sensor.replace(vibration_gain=TEXTURE_FLOOR_GAIN)),
    }
    names = list(HJORTH) + pac_band_names(real.names)
    cols = [real.names.index(n) for n in names]
    table = {label: spreads(d.X[:, cols], d.labels)
             for label, d in (("real", real), *sets.items())}
    mid = [real.names.index(n) for n in mid_band_names(real.names)]
    height = np.log([rms_height_um(library, m) for m in order])
    split_rows: dict[str, dict[str, Any]] = {}
    real_level = np.zeros(len(order))
    for label, d in (("real", real), ("sim", sets["sim"]),
                     ("sim_texture_floor", sets["sim_texture_floor"])):
        means = material_means(d.X[:, mid], d.labels, order)
        level, level_var, shape_var = level_and_shape(means)
        if label == "real":
            real_level = level
        split_rows[label] = {
            "level": dict(zip(order, map(float, means.mean(axis=1)), strict=True)),
            "level_var": level_var, "shape_var": shape_var,
            "spearman_height": float(stats.spearmanr(level, height).statistic),
        }
    split_rows["real"]["r2_block_press"] = r_squared(real_level, press)
    return {
        "name": NAME, "seed": seed, "sim_trials_per_material": per_material,
        "descriptors": names,
        "spreads": {label: [vars(s) for s in rows] for label, rows in table.items()},
        "mid_bands": mid_band_names(real.names), "mid_band_split": split_rows,
        "rms_height_um": {m: rms_height_um(library, m) for m in order},
    }


def report(result: dict[str, Any]) -> str:
    """The printed tables."""
    sp = result["spreads"]
    lines = ["| descriptor | real between SD | real within SD | real ratio | sim between SD "
             "| sim within SD | sim ratio | sim within, force spread 0 | and speed spread 0 "
             "| sim within, texture at floor |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for i, name in enumerate(result["descriptors"]):
        r, s = sp["real"][i], sp["sim"][i]
        lines.append(
            f"| {name} | {r['between_sd']:.3g} | {r['within_sd']:.3g} | {r['ratio']:.1f} | "
            f"{s['between_sd']:.3g} | {s['within_sd']:.3g} | {s['ratio']:.1f} | "
            f"{sp['sim_force0'][i]['within_sd']:.3g} | "
            f"{sp['sim_force0_speed0'][i]['within_sd']:.3g} | "
            f"{sp['sim_texture_floor'][i]['within_sd']:.3g} |")
    split = result["mid_band_split"]
    lo, hi = MID_BANDS_HZ
    for label in ("real", "sim", "sim_texture_floor"):
        s = split[label]
        press = (f", R² on the block's log press {s['r2_block_press']:.2f}"
                 if label == "real" else "")
        lines.append(f"{label}: {lo:g}-{hi:g} Hz bands' between-material variance: level "
                     f"{s['level_var']:.3f}, shape {s['shape_var']:.3f}; the level's Spearman "
                     f"on the library's log RMS height {s['spearman_height']:+.2f}{press}")
    lines += [f"| material | RMS height (um) | {lo:g}-{hi:g} Hz level real | sim | sim, "
              "texture at floor | sim - real, each about its mean of 20 |",
              "|---|---|---|---|---|---|"]
    mean = {k: float(np.mean(list(split[k]["level"].values()))) for k in ("real", "sim")}
    for m, h in result["rms_height_um"].items():
        r, s = split["real"]["level"][m], split["sim"]["level"][m]
        lines.append(f"| {m} | {h:.3g} | {r:.2f} | {s:.2f} | "
                     f"{split['sim_texture_floor']['level'][m]:.2f} | "
                     f"{(s - mean['sim']) - (r - mean['real']):+.2f} |")
    return "\n".join(lines)


def without_part(obj: ObjectSpec, part: str) -> ObjectSpec:
    """``obj`` without one part of its surface physics: its sinusoidal ``components``,
    its random ``roughness`` or its ``stick_slip``; ``shipped`` is ``obj`` itself."""
    surface, friction = obj.surface, obj.friction
    changes: dict[str, dict[str, Any]] = {
        "shipped": {},
        "components": {"surface": dataclasses.replace(surface, components=())},
        "roughness": {"surface": dataclasses.replace(surface, roughness_um=0.0)},
        "stick_slip": {"friction": dataclasses.replace(friction, stick_slip=0.0)},
    }
    return dataclasses.replace(obj, **changes[part])


PARTS: Final[tuple[str, ...]] = ("shipped", "components", "roughness", "stick_slip")


def part_levels(names: Sequence[str], per_material: int, seed: int
                ) -> dict[str, dict[str, float]]:
    """Each material's simulated 18-141 Hz level as shipped and without each part of
    its surface (:func:`without_part`; the same seed, so the same draws before the
    texture)."""
    library = materials_library()
    out: dict[str, dict[str, float]] = {}
    for part in PARTS:
        lib = ObjectLibrary([without_part(library[m], part) for m in names],
                            protocol=library.protocol)
        data = simulated_materials_set(lib, per_material, seed)
        mid = [data.names.index(n) for n in mid_band_names(data.names)]
        means = material_means(data.X[:, mid], data.labels, list(names)).mean(axis=1)
        out[part] = dict(zip(names, map(float, means), strict=True))
    return out


def parts_report(levels: dict[str, dict[str, float]]) -> str:
    """One row per material: its level as shipped and without each part."""
    lines = ["| material | " + " | ".join(
        p if p == "shipped" else f"without {p}" for p in PARTS) + " |",
        "|---|" + "---|" * len(PARTS)]
    for m in levels["shipped"]:
        lines.append(f"| {m} | " + " | ".join(f"{levels[p][m]:.2f}" for p in PARTS) + " |")
    return "\n".join(lines)


def learning_without_mid_bands(out: Path, seed: int, reps: int, experimental: str
                               ) -> dict[str, Any]:
    """The learning comparison (``experiments.sim_learning``) with every descriptor and
    with the 18-141 Hz bands left out on both sides: do those bands make the simulated
    materials easier?"""
    from texture_features.descriptors import descriptor_names

    mid = mid_band_names(descriptor_names(DEFAULT_CONFIG))
    return {label: learning_comparison(out, seed, reps, experimental, drop)
            for label, drop in (("all descriptors", ()), ("without 18-141 Hz", mid))}


def learning_report(result: dict[str, Any]) -> str:
    """The t = 1 accuracies and the largest gaps of each method, with and without."""
    lines = ["| descriptors | method | real t = 1 | sim t = 1 | largest gap |",
             "|---|---|---|---|---|"]
    for label, run in result.items():
        for name, gap in run["largest_gap"].items():
            lines.append(f"| {label} | {name} | {run['curves']['real'][name][0]:.3f} | "
                         f"{run['curves']['sim'][name][0]:.3f} | {gap:.3f} |")
    return "\n".join(lines)


def physics(data: Path, per_material: int, seed: int, experimental: str = "none") -> str:
    """The ``--physics`` tables: real trials against ``per_material`` simulated ones of the
    tried model ``experimental``."""
    library = materials_library()
    order = library.names()
    real = stp.real_trial_bands(data / "biotac_slide_20_50.npz")
    sim = stp.simulated_trial_bands(order, per_material, seed, experimental)
    return stp.physics_report(stp.summary(real, library, order),
                              stp.summary(sim, library, order))


def main(argv: Sequence[str] | None = None) -> int:
    """Print the measurement; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m experiments.sim_texture",
                                     description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA, help="real dataset folder")
    parser.add_argument("--cache", type=Path, default=None, help="descriptor cache folder")
    parser.add_argument("--per-material", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--learning", choices=sorted(EXPERIMENTS), default=None,
                        help="instead: the learning gaps of this model (none: the shipped "
                             "simulator) with and without the 18-141 Hz bands")
    parser.add_argument("--learning-reps", type=int, default=LEARNING_REPS)
    parser.add_argument("--parts", action="store_true",
                        help="instead: the 18-141 Hz level of the rough materials as shipped "
                             "and without each part of their surface")
    parser.add_argument("--physics", action="store_true",
                        help="instead: the 18-141 Hz level against the materials' physical "
                             "fields, the trial's time course and the smooth samples' spectra")
    parser.add_argument("--model", choices=sorted(EXPERIMENTS), default="none",
                        help="the simulated model of the spreads and of --physics (none: "
                             "the shipped one)")
    parser.add_argument("--fit-stiffness", action="store_true",
                        help="instead: fit the stage level of the stiffness-coupled stage")
    parser.add_argument("--levels", type=float, nargs="+", default=list(stp.FIT_STAGE_LEVELS),
                        help="with --fit-stiffness: the stage levels tried")
    parser.add_argument("--exponent", type=float, default=stp.STIFFNESS_EXPONENT,
                        help="with --fit-stiffness: the stage's exponent on the force (Hertz 1/3)")
    parser.add_argument("--patch", action="store_true",
                        help="with --fit-stiffness: the fine roughness averaged over the "
                             "contact patch too")
    parser.add_argument("--through", action="store_true",
                        help="with --fit-stiffness: the stage passed on through the sample")
    parser.add_argument("--vibration-gain", type=float, default=None,
                        help="with --fit-stiffness: the texture pickup's gain (default: shipped)")
    parser.add_argument("--pac-noise", type=float, default=None,
                        help="with --fit-stiffness: the PAC noise, counts (default: shipped)")
    parser.add_argument("--fit-session-stage", action="store_true",
                        help="fit the session stage factor's spread of --model on the "
                             "calibration half")
    parser.add_argument("--out", type=Path, default=Path("results"),
                        help="with --learning: folder of the real descriptors' cache")
    args = parser.parse_args(argv)
    if args.per_material < 2:
        parser.error("--per-material must be at least 2")
    try:
        if args.parts:
            print(parts_report(part_levels(ROUGH_MATERIALS, args.per_material, args.seed)))
            return 0
        if args.fit_stiffness:
            for row in stp.fit_stage_level(args.data / "biotac_slide_20_50.npz",
                                           args.per_material, args.seed,
                                           args.exponent, args.levels, args.patch,
                                           args.vibration_gain, args.pac_noise,
                                           args.through):
                print(" ".join(f"{k} {v:.4g}" for k, v in row.items()))
            return 0
        if args.fit_session_stage:
            fit = stp.fit_session_stage(args.data / "biotac_slide_20_50.npz",
                                        args.per_material, args.seed, args.model)
            print(" ".join(f"{k} {v:.4g}" for k, v in fit.items()))
            return 0
        if args.physics:
            print(physics(args.data, args.per_material, args.seed, args.model))
            return 0
        if args.learning is not None:
            print(learning_report(learning_without_mid_bands(
                args.out, args.seed, args.learning_reps, args.learning)))
            return 0
        result = analyse(args.data, args.cache, args.per_material, args.seed, args.model)
    except (RecordingError, SourceFormatError, FileNotFoundError, DatasetMissingError) as exc:
        print(f"{NAME}: {exc}", file=sys.stderr)
        return 2
    print(report(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
