"""The simulator's flat-slide protocol against the real recordings, on held-out materials.

Run from the project root::

    python -m experiments.run sim-vs-real --out results      # or: make experiment NAME=sim-vs-real
    python -m experiments.sim_vs_real --fit                   # re-calibrate the sensor model
    python -m experiments.sim_vs_real --fit-vibration         # only the noise/vibration split
    python -m experiments.sim_vs_real --fit-vibration --experimental patch  # a tried model's
    python -m experiments.sim_vs_real --fit-contact           # only the fingertip's creep
    python -m experiments.sim_vs_real --fit-spectrum          # only the PAC spectrum's shape
    python -m experiments.sim_vs_real --experimental composite  # a tried model, not adopted
    python -m experiments.sim_vs_real --fit-trial-stage --experimental stiffness-session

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
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Final

import numpy as np
from biotac_driver_sim.flat_slide import draw_flat_slide, sense_flat_slide
from biotac_driver_sim.objects import materials_library
from tactile_common.recordings import RecordingError

from biotac_driver_sim import flat_slide
from experiments import compare_real
from experiments.compare_real import DEFAULT_DATA, real_trials
from experiments.results_io import write_json
from experiments.sim_calibration import (
    PATCH_VIBRATION_GAIN_GRID,
    calibrate,
    calibrate_contact,
    calibrate_spreads,
    calibrate_trial_stage,
    calibrate_vibration,
)
from experiments.sim_experimental import EXPERIMENTS, material_session
from experiments.sim_figures import learning_figure, statistics_figure, trace_figure
from experiments.sim_learning import LEARNING_REPS, learning_comparison
from experiments.sim_spectrum import calibrate_spectrum
from experiments.sim_stats import (
    NAME,
    split,
    statistics_table,
    vibration_stats,
    vibration_table,
    within_material_table,
)

DEFAULT_PER_MATERIAL: Final[int] = 50
"""Simulated flat-slide trials per material in the comparison: the real data's 50, so the
within-material spreads are estimated from as many trials on both sides."""


def run(
    out: Path, seed: int = 0, per_material: int = DEFAULT_PER_MATERIAL,
    data_dir: Path = DEFAULT_DATA, learning_reps: int = LEARNING_REPS,
    experimental: str = "none", session_seed: int | None = None,
) -> dict[str, Any]:
    """Compare the shipped flat-slide sensor (or the tried model ``experimental`` names,
    ``experiments.sim_experimental``, its recording sessions drawn at ``session_seed``, by
    default ``seed``) with the real held-out materials; write the JSON and figures into
    ``out``; returns the JSON dict."""
    sessions_at = seed if session_seed is None else session_seed
    sensor, options = EXPERIMENTS[experimental]
    t0 = time.perf_counter()
    library = materials_library()
    fit, held_out = split(library)
    real, real_raw, _ = real_trials(data_dir)
    keep = set(held_out)
    real_held = [t for t in real if t.label in keep]
    rng = np.random.default_rng(seed)
    sim, sim_raw = [], []
    for name in held_out:
        session = material_session(name, sessions_at, options)
        for _ in range(per_material):
            draw = draw_flat_slide(library[name], rng, experimental=options, session=session)
            trial = sense_flat_slide(draw, sensor=sensor)
            stats, frames = compare_real.trial_offsets(trial)
            sim.append(stats)
            sim_raw.append(frames[0])
    real_vib = [vibration_stats(t, real_raw[i]) for i, t in enumerate(real) if t.label in keep]
    sim_vib = [vibration_stats(t, frames) for t, frames in zip(sim, sim_raw, strict=True)]
    rows = (statistics_table(real_held, sim) + vibration_table(real_vib, sim_vib)
            + within_material_table(real_held, sim))
    out.mkdir(parents=True, exist_ok=True)
    figures = [
        trace_figure(out / f"{NAME}.png", real, real_raw, sim, sim_raw),
        statistics_figure(out / f"{NAME}-statistics.png", real_held, sim, real_vib, sim_vib),
    ]
    learning = (learning_comparison(out, seed, learning_reps, experimental,
                                    session_seed=sessions_at) if learning_reps else None)
    if learning is not None:
        figures.append(learning_figure(out / f"{NAME}-learning.png", learning))
    result: dict[str, Any] = {
        "name": NAME,
        "held_out_materials": list(held_out),
        "calibration_materials": list(fit),
        "real_trials": len(real_held),
        "sim_trials_per_material": per_material,
        "seed": seed,
        "session_seed": sessions_at,
        "protocol": {
            "contact_force_n": flat_slide.CONTACT_FORCE_N,
            "contact_force_spread": flat_slide.CONTACT_FORCE_SPREAD,
            "slide_speed_m_s": flat_slide.SLIDE_SPEED_M_S,
            "durations_s": list(flat_slide.DURATIONS_S),
            "finger": flat_slide.SLIDING_FINGER,
        },
        "sensor": dataclasses.asdict(sensor),
        "experimental": {"name": experimental, **dataclasses.asdict(options)},
        "statistics": rows,
        "inside_iqr": sum(r["inside_iqr"] for r in rows),
        "learning": learning,
        "figures": [p.name for p in figures],
        "seconds": time.perf_counter() - t0,
    }
    write_json(out, NAME, result)
    return result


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
    parser.add_argument("--session-seed", type=int, default=None,
                        help="draw a tried model's recording sessions at this seed, "
                             "everything else at --seed (default: --seed)")
    for flag, text in (
        ("--fit", "fit the sensor constants on the calibration half and print them"),
        ("--fit-vibration", "fit the texture-vibration gain and PAC noise (then the spreads; "
                            "with --experimental NAME that model's split alone) on the "
                            "calibration half"),
        ("--fit-spread", "fit only the touch-down force and relaxation spreads on the "
                         "calibration half"),
        ("--fit-contact", "fit only the fingertip's compliance and creep (with the PDC and "
                          "electrode gains) on the calibration half"),
        ("--fit-spectrum", "fit only the PAC high-pass corner and the force fluctuation's "
                           "bandwidth (its level kept at the PAC RMS) on the calibration half"),
        ("--fit-trial-stage", "fit only the stroke-to-stroke stage spread of "
                              "--experimental NAME on the calibration half"),
        ("--keep-shapes", "with --fit: keep the PAC corner, drag bandwidth and electrode "
                          "drop, re-fit the levels only"),
    ):
        parser.add_argument(flag, action="store_true", help=text)
    parser.add_argument("--experimental", choices=sorted(EXPERIMENTS), default="none",
                        help="simulate with a tried, not adopted model (default: the "
                             "shipped simulator)")
    parser.add_argument("--rounds", type=int, default=3, help="calibration rounds (--fit)")
    parser.add_argument("--learning-reps", type=int, default=LEARNING_REPS,
                        help="draws of the real-data learning protocol (0: skip it)")
    args = parser.parse_args(argv)
    if args.per_material < 2:
        parser.error("--per-material must be at least 2")
    try:
        if args.fit_contact or args.fit_spectrum:
            library = materials_library()
            fit, _ = split(library)
            real, real_raw, _ = real_trials(args.data)
            sensor = (calibrate_contact(real, real_raw, library, fit, seed=args.seed)[0]
                      if args.fit_contact
                      else calibrate_spectrum(real, library, fit, seed=args.seed)[0])
            print(repr(sensor))
            return 0
        if args.fit_trial_stage:
            fit, _ = split(materials_library())
            real, _, _ = real_trials(args.data)
            sensor, options = EXPERIMENTS[args.experimental]
            spread, _ = calibrate_trial_stage(real, fit, sensor, options, seed=args.seed,
                                              per_material=args.per_material)
            print(f"# {args.experimental}: trial_stage_spread {spread:g}")
            return 0
        if args.fit or args.fit_vibration or args.fit_spread:
            library = materials_library()
            fit, _ = split(library)
            real, real_raw, _ = real_trials(args.data)
            sensor, options = EXPERIMENTS[args.experimental]
            if args.fit_vibration and args.experimental != "none":
                sensor, _ = calibrate_vibration(
                    real, real_raw, library, fit, seed=args.seed, sensor=sensor,
                    gains=PATCH_VIBRATION_GAIN_GRID, experimental=options)
                print(f"# {args.experimental}: vibration gain {sensor.vibration_gain:g}, "
                      f"PAC noise {sensor.pac_noise_counts:.3g}")
                return 0
            sensor = flat_slide.FLAT_SLIDE_SENSOR
            if args.fit:
                sensor, cost = calibrate(real, library, fit, seed=args.seed,
                                         rounds=args.rounds, real_frames=real_raw,
                                         fit_shapes=not args.keep_shapes)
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
        result = run(args.out, args.seed, args.per_material, args.data, args.learning_reps,
                     args.experimental, args.session_seed)
    except (FileNotFoundError, RecordingError) as exc:
        print(f"{NAME}: {exc}", file=sys.stderr)
        return 2
    print_table(result["statistics"])
    if result["learning"]:
        learning = result["learning"]
        for name, gap in learning["largest_gap"].items():
            print(f"learning, {name}: real {_fmt(learning['curves']['real'][name])}")
            print(f"learning, {name}: sim  {_fmt(learning['curves']['sim'][name])}"
                  f"  (largest gap {gap:.3f}; its standard error at most "
                  f"{max(learning['gap_sem'][name]):.3f})")
        for name, r in result["learning"]["between_within_variance"].items():
            print(f"between/within-material variance, {name}: real {r['real']:.2f}, "
                  f"sim {r['sim']:.2f}")
    print(f"{result['inside_iqr']} of {len(result['statistics'])} simulated medians inside "
          f"the real IQR; wrote {args.out / (NAME + '.json')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
