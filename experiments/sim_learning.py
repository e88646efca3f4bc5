"""The real-data learning protocol on the real descriptors and on the simulated materials.

10 random prior materials, the other 10 new, the same draws for both data sets and the
learner's defaults: the curves of ``sim-vs-real-learning`` (``docs/simulator.md``).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any, Final

import numpy as np
from biotac_driver_sim.flat_slide import (
    CONTACT_FORCE_SPREAD,
    SPEED_SPREAD,
    FlatSlideSensor,
    draw_flat_slide,
    sense_flat_slide,
)
from biotac_driver_sim.objects import ObjectLibrary, materials_library
from texture_features.descriptors import DEFAULT_CONFIG, descriptor_names
from texture_features.trial import TrialWindow
from threadpoolctl import threadpool_limits

from experiments import compare_real
from experiments.datasets import DescriptorSet
from experiments.errors import ProtocolError
from experiments.protocol import Protocol
from experiments.sim_experimental import EXPERIMENTS, material_session
from experiments.sim_stats import NAME, group_spread
from experiments.suite import CURVE_SPECS, RunContext, real_choose, real_data, run_curves

LEARNING_VARIANTS: Final[tuple[str, ...]] = ("paper",)
LEARNING_REPS: Final[int] = 50
"""Draws of the real-data protocol in the comparison: the real run's own 50 (with 20, the
standard error of no transfer's mean alone is 3.5 points at t = 1, its spread over draws
15 points, so a 5-point gap could not be told from the draws)."""


def simulated_materials_set(
    library: ObjectLibrary, per_material: int, seed: int, experimental: str = "none", *,
    force_spread: float = CONTACT_FORCE_SPREAD, speed_spread: float = SPEED_SPREAD,
    sensor: FlatSlideSensor | None = None, session_seed: int | None = None,
) -> DescriptorSet:
    """Descriptors of simulated flat-slide trials of every material, processed like the
    real data (the touching finger's ``|x - rest|``, one finger per window); with an
    ``experimental`` model its options, each material's trials one recording session
    (drawn at ``session_seed``, by default ``seed``); ``force_spread`` and ``speed_spread``
    as in ``draw_flat_slide``; ``sensor`` in place of the model's constants."""
    model_sensor, options = EXPERIMENTS[experimental]
    sensor = sensor if sensor is not None else model_sensor
    rows, labels = [], []
    for name in library.names():
        rng = np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(name.encode()), 11]))
        session = material_session(name, seed if session_seed is None else session_seed,
                                   options)
        for i in range(per_material):
            draw = draw_flat_slide(library[name], rng, force_spread=force_spread,
                                   speed_spread=speed_spread, experimental=options,
                                   session=session)
            trial = sense_flat_slide(draw, sensor=sensor)
            offsets = compare_real.trial_offsets(trial)[1][0]
            window = TrialWindow(window=offsets[:, None, :], trial_id=i, label=name,
                                 fingers=trial.sliding_fingers, source="simulator")
            rows.append(window.descriptor(DEFAULT_CONFIG))
            labels.append(name)
    return DescriptorSet(np.vstack(rows), tuple(labels), descriptor_names(DEFAULT_CONFIG),
                         "simulator")


def between_within_ratios(data: DescriptorSet) -> dict[str, float]:
    """Per descriptor, the variance of the material means over the mean within-material
    variance: how far that cue alone tells the materials apart (the ratio does not change
    when a descriptor is standardised)."""
    between, within = group_spread(data.X, np.asarray(data.labels))
    return {name: float(b / w) if w > 0 else math.nan
            for name, b, w in zip(data.names, between, within, strict=True)}


def without(data: DescriptorSet, drop: Sequence[str]) -> DescriptorSet:
    """``data`` without the descriptors named in ``drop`` (each must be one of them)."""
    unknown = sorted(set(drop) - set(data.names))
    if unknown:
        raise ProtocolError(f"{data.source}: no descriptors named {unknown}")
    keep = [i for i, n in enumerate(data.names) if n not in set(drop)]
    return DescriptorSet(data.X[:, keep], data.labels, tuple(data.names[i] for i in keep),
                         data.source)


def learning_comparison(out: Path, seed: int, reps: int = LEARNING_REPS,
                        experimental: str = "none", drop: Sequence[str] = (),
                        session_seed: int | None = None) -> dict[str, Any]:
    """The real-data protocol (10 random prior materials, the other 10 new; the same draws)
    on the real descriptors and on simulated flat-slide trials of the same 20 materials
    (the shipped simulator, or the tried model ``experimental`` names, its recording
    sessions drawn at ``session_seed``), both without the descriptors named in ``drop``."""
    spec = replace(CURVE_SPECS["real"], name=f"{NAME}-learning",
                   variant_names=LEARNING_VARIANTS)
    ctx = RunContext(out=out, seed=seed, protocol=Protocol(), cache_dir=out / "cache",
                     progress=False)
    real = without(real_data(ctx), drop)
    sim = without(simulated_materials_set(materials_library(), ctx.protocol.pool_size, seed,
                                          experimental, session_seed=session_seed), drop)
    curves, sems = {}, {}
    for label, data in (("real", real), ("sim", sim)):
        with threadpool_limits(limits=1):  # as experiments.run: small products, few cores
            result = run_curves(spec, ctx, reps, data, real_choose(data, spec.n_priors), {})
        summaries = {name: result[name] for name in ("hybrid", "no_transfer")}
        summaries.update(result["variants"])
        curves[label] = {name: v["mean"] for name, v in summaries.items()}
        sems[label] = {name: v["sem"] for name, v in summaries.items()}
    gaps = {
        name: float(np.max(np.abs(np.subtract(curves["sim"][name], curves["real"][name]))))
        for name in curves["real"]
    }
    gap_sem = {name: gap_standard_error(sems["real"][name], sems["sim"][name])
               for name in curves["real"]}
    ratios = {label: between_within_ratios(data) for label, data in (("real", real),
                                                                      ("sim", sim))}
    between_within = {name: {"real": ratios["real"][name], "sim": ratios["sim"][name]}
                      for name in real.names if math.isfinite(ratios["real"][name])
                      and math.isfinite(ratios["sim"][name])}
    return {"reps": reps, "curves": curves, "largest_gap": gaps, "gap_sem": gap_sem,
            "between_within_variance": between_within}


def gap_standard_error(real_sem: Sequence[float], sim_sem: Sequence[float]) -> list[float]:
    """Per t, the standard error of the simulated mean minus the real one: the two runs'
    standard errors over their draws added in quadrature (the same draws of materials, but
    independent trials, so no pairing is claimed)."""
    if len(real_sem) != len(sim_sem):
        raise ProtocolError(f"curves of {len(real_sem)} and {len(sim_sem)} points")
    return [float(math.hypot(r, s)) for r, s in zip(real_sem, sim_sem, strict=True)]
