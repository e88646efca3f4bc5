"""The seven runs: fig3a, fig3b, fig3c, fig4 (simulator) and real, real-5priors,
real-negative (the real BioTac dataset), each producing one JSON-ready dict.

Every repetition draws its textures, splits and presentation order from
``SeedSequence([seed, dataset, rep])``, so a run is a pure function of its seed, and
the three real-data runs share their texture draws repetition by repetition.
"""

from __future__ import annotations

import copy
import json
import time
import zlib
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
from biotac_driver_sim.objects import new_objects, prior_objects
from numpy.typing import NDArray
from texture_features.descriptors import DEFAULT_CONFIG
from transfer_learner.learner import LearnerConfig
from transfer_learner.online import PA_OPTIONS

from experiments.datasets import DescriptorSet, real_set, simulated_set
from experiments.errors import ProtocolError
from experiments.methods import MethodSpec, default_methods, variants
from experiments.progress import ProgressBar
from experiments.protocol import Protocol, Split, draw_split, learning_curve, train_priors
from experiments.similarity import (
    cluster_confusion,
    dissimilar_to_priors,
    prior_confusion_mass,
)

PLAIN_METRIC_METHODS = ("hybrid_standard_metric", "no_transfer_standard_metric")
"""The default learners in the plain standardised space, beside a learned-metric default."""

FloatArray = NDArray[np.float64]
Dataset = Literal["simulator", "real"]

FIG4_OBJECTS: tuple[str, ...] = (
    "red ball", "yellow ball", "rough ball", "orange", "apple", "colorful ball",
    "spongy ball", "pine-apple ball", "string ball", "mirror ball",
    "soap", "memory sponge", "toothbrush", "floor brush", "rough star", "metal ruler",
    "spray", "paper box", "cream tube", "baby feeder",
)
"""The 20 objects of the paper's Fig. 4 (its 10 priors and 10 of its 12 new objects)."""

PAPER_DISSIMILAR: tuple[str, ...] = ("spray", "metal ruler", "pine-apple ball", "string ball")
"""The paper's dissimilar set; two of them are its own prior objects (see docs/results.md)."""

PAPER_NUMBERS: dict[str, str] = {
    "fig3a": "hybrid 0.97 at t = 1, 1.00 at t = 10 (10 priors, 12 new objects, robot data)",
    "fig3b": "hybrid 0.94 at t = 1, about 1.00 at t = 10 (5 random priors, 50 repetitions)",
    "fig3c": "hybrid about equal to no-transfer PA at every t (dissimilar new objects)",
    "fig4": "dissimilar: spray, metal ruler, pine-apple ball, string ball",
}

FIG4_DEFAULT_REPS = 20


@dataclass(frozen=True)
class CurveSpec:
    """One Fig. 3-style run: which data, how many priors, which variants, default reps."""

    name: str
    dataset: Dataset
    n_priors: int
    default_reps: int
    variant_names: tuple[str, ...]
    shuffle_prior_labels: bool = False
    description: str = ""


ALL_VARIANTS: tuple[str, ...] = (
    "paper", "paper_sigma_lambda", "paper_sigma_zeros_s0.1", "paper_crammer",
    "refit_each_sample", "refit_radius0.5", "batch_lssvm",
)
FEWER_PRIOR_VARIANTS: tuple[str, ...] = ("paper", "refit_each_sample", "batch_lssvm")
"""Variants of the runs with 5 of the 10 priors."""
GUARD_VARIANTS: tuple[str, ...] = (
    "paper", "paper_no_guard", "refit_each_sample", "default_no_guard", "batch_lssvm")
"""Variants of the runs whose priors should not help (dissimilar objects, shuffled labels)."""
CURVE_SPECS: dict[str, CurveSpec] = {
    s.name: s
    for s in (
        CurveSpec("fig3a", "simulator", 10, 50, ALL_VARIANTS,
                  description="simulator, the 10 prior objects, the 12 new objects"),
        CurveSpec("fig3b", "simulator", 5, 50, FEWER_PRIOR_VARIANTS,
                  description="simulator, 5 random priors of the 10, the 12 new objects"),
        CurveSpec("fig3c", "simulator", 10, 50, GUARD_VARIANTS,
                  description="simulator, the 10 priors, the new objects dissimilar to them "
                  "(chosen by fig4)"),
        CurveSpec("real", "real", 10, 50, ALL_VARIANTS,
                  description="real BioTac data, 10 random prior materials, the other 10 new"),
        CurveSpec("real-5priors", "real", 5, 50, FEWER_PRIOR_VARIANTS,
                  description="real data, 5 random priors of the 10, the other 10 new"),
        CurveSpec("real-negative", "real", 10, 50, GUARD_VARIANTS,
                  shuffle_prior_labels=True,
                  description="real data as `real`, priors trained on shuffled labels (noise)"),
    )
}
EXPERIMENTS: tuple[str, ...] = (
    "fig4", "fig3a", "fig3b", "fig3c", "real", "real-5priors", "real-negative"
)
DEFAULT_REPS: dict[str, int] = {
    **{k: v.default_reps for k, v in CURVE_SPECS.items()}, "fig4": FIG4_DEFAULT_REPS
}


@dataclass(frozen=True)
class RunContext:
    """What every run needs besides its name."""

    out: Path
    seed: int
    protocol: Protocol
    cache_dir: Path | None
    progress: bool = True
    learner: LearnerConfig = field(default_factory=LearnerConfig)


def rep_streams(seed: int, dataset: str, rep: int) -> list[np.random.Generator]:
    """Three independent generators of one repetition: textures, split, extra draws."""
    ss = np.random.SeedSequence([seed, zlib.crc32(dataset.encode()), rep])
    return [np.random.default_rng(c) for c in ss.spawn(3)]


def simulator_data(ctx: RunContext, objects: tuple[str, ...]) -> DescriptorSet:
    """A pool of simulated trials per object (pool size from the protocol, seed from the run)."""
    return simulated_set(objects, ctx.protocol.pool_size, ctx.seed, DEFAULT_CONFIG)


def real_data(ctx: RunContext) -> DescriptorSet:
    """The real dataset's descriptors (only the first trials per material for tiny protocols)."""
    limit = None if ctx.protocol.pool_size >= 50 else ctx.protocol.pool_size
    return real_set(DEFAULT_CONFIG, max_per_label=limit, cache_dir=ctx.cache_dir)


def _summary(curves: FloatArray) -> dict[str, list[float]]:
    return {
        "mean": [float(v) for v in curves.mean(axis=0)],
        "std": [float(v) for v in curves.std(axis=0)],
        "sem": [float(v) for v in curves.std(axis=0, ddof=1 if curves.shape[0] > 1 else 0)
                / np.sqrt(curves.shape[0])],
    }


def _goal(text: str, value: float, met: bool) -> dict[str, Any]:
    return {"goal": text, "value": round(float(value), 4), "met": bool(met)}


def _goals(name: str, hybrid: FloatArray, pa: FloatArray) -> list[dict[str, Any]]:
    """The accuracy goals (the paper's and the real-data targets) on the mean curves.

    The last t stands for t = 10.
    """
    h, p = hybrid.mean(axis=0), pa.mean(axis=0)
    diff = h - p
    out: list[dict[str, Any]] = []
    if name == "real":
        out += [_goal("hybrid >= 0.90 at t = 1", h[0], h[0] >= 0.90),
                _goal("hybrid >= 0.98 at t = 10", h[-1], h[-1] >= 0.98),
                _goal("hybrid never more than 1 point below no-transfer", diff.min(),
                      diff.min() >= -0.01)]
    elif name == "real-negative":
        out.append(_goal("hybrid never more than 1 point below no-transfer", diff.min(),
                         diff.min() >= -0.01))
    elif name == "fig3a":
        out += [_goal("hybrid >= 0.95 at t = 1", h[0], h[0] >= 0.95),
                _goal("hybrid >= 0.99 at t = 10", h[-1], h[-1] >= 0.99),
                _goal("hybrid clearly (>= 5 points) above no-transfer at t = 1", diff[0],
                      diff[0] >= 0.05)]
    elif name == "fig3c":
        worst = float(np.abs(diff).max())
        out += [_goal("hybrid within 2 points of no-transfer at every t (max |difference|)",
                      worst, worst <= 0.02),
                _goal("hybrid never more than 2 points below no-transfer", diff.min(),
                      diff.min() >= -0.02)]
    return out


def _learner_defaults(config: LearnerConfig) -> dict[str, Any]:
    return {"metric": config.metric, "selection": config.selection,
            "hybrid": asdict(config.hybrid), "pa": dict(PA_OPTIONS)}


def run_curves(
    spec: CurveSpec,
    ctx: RunContext,
    reps: int,
    data: DescriptorSet,
    choose: Callable[[list[np.random.Generator]], tuple[list[str], list[str]]],
    protocol_extra: dict[str, Any],
    extra_methods: tuple[MethodSpec, ...] = (),
) -> dict[str, Any]:
    """Run one Fig. 3-style experiment; returns the JSON dict (without ``seconds``).

    ``extra_methods`` are compared too and reported among the variants (used by the
    tuning run).
    """
    if reps < 1:
        raise ProtocolError(f"reps must be >= 1, got {reps}")
    config = ctx.learner
    methods: tuple[MethodSpec, ...] = (
        *default_methods(config), *variants(spec.variant_names), *extra_methods
    )
    if len({m.name for m in methods}) != len(methods):
        raise ProtocolError(f"method names repeat: {[m.name for m in methods]}")
    T = ctx.protocol.n_new_train
    curves = {m.name: np.zeros((reps, T)) for m in methods}
    cost = {m.name: 0.0 for m in methods}
    reference = np.zeros((reps, T)) if spec.shuffle_prior_labels else None
    # With a learned metric, the same two learners in the plain standardised space show
    # what the metric adds (and give a no-transfer baseline that takes nothing from priors).
    plain_config = replace(config, metric="standard") if config.metric != "standard" else None
    plain_curves = {name: np.zeros((reps, T)) for name in PLAIN_METRIC_METHODS}
    prior_acc = np.zeros(reps)
    gammas = np.zeros(reps)
    cs = np.zeros(reps)
    drawn: list[dict[str, list[str]]] = []
    with ProgressBar(spec.name, reps, enabled=ctx.progress) as bar:
        for r in range(reps):
            streams = rep_streams(ctx.seed, spec.dataset, r)
            priors, new = choose(streams)
            split: Split = draw_split(data, priors, new, ctx.protocol, streams[1])
            shuffle = copy.deepcopy(streams[2]) if spec.shuffle_prior_labels else None
            trained = train_priors(
                data, split, config, streams[2] if spec.shuffle_prior_labels else None
            )
            prior_acc[r], gammas[r], cs[r] = trained.test_accuracy, trained.gamma, trained.C
            drawn.append({"priors": list(priors), "new": list(new)})
            for m in methods:
                t0 = time.perf_counter()
                curves[m.name][r] = learning_curve(m.build(trained), data, split,
                                                   trained.standardizer)
                cost[m.name] += time.perf_counter() - t0
            if plain_config is not None:
                plain = train_priors(data, split, plain_config, shuffle)
                for name, m in zip(PLAIN_METRIC_METHODS, default_methods(plain_config),
                                   strict=True):
                    plain_curves[name][r] = learning_curve(m.build(plain), data, split,
                                                           plain.standardizer)
            if reference is not None:
                clean = train_priors(data, split, config)
                pa = default_methods(config)[1]
                reference[r] = learning_curve(pa.build(clean), data, split, clean.standardizer)
            bar.advance()
    result: dict[str, Any] = {
        "name": spec.name,
        "protocol": {
            "description": spec.description,
            "dataset": spec.dataset,
            "n_priors": spec.n_priors,
            "n_new": len(drawn[0]["new"]),
            **asdict(ctx.protocol),
            "reps": reps,
            "seed": ctx.seed,
            "shuffled_prior_labels": spec.shuffle_prior_labels,
            "order": "round t presents the t-th training trial of every new texture in a "
                     "random order; accuracy on all new test trials after each round",
            "descriptor": asdict(DEFAULT_CONFIG),
            "learner_defaults": _learner_defaults(config),
            **protocol_extra,
        },
        "t": ctx.protocol.t_values(),
        "hybrid": _summary(curves["hybrid"]),
        "no_transfer": _summary(curves["no_transfer"]),
        "prior_accuracy": float(prior_acc.mean()),
        "prior_accuracy_std": float(prior_acc.std()),
        "prior_hyperparameters": {"gamma": [float(g) for g in gammas],
                                  "C": [float(c) for c in cs]},
        "hybrid_minus_no_transfer": _summary(curves["hybrid"] - curves["no_transfer"]),
        "variants": {},
        "methods": {m.name: m.as_dict() for m in methods},
        "seconds_per_rep": {k: v / reps for k, v in cost.items()},
        "textures": drawn if spec.dataset == "real" else drawn[:1],
        "paper": PAPER_NUMBERS.get(spec.name, ""),
        "goals": _goals(spec.name, curves["hybrid"], curves["no_transfer"]),
    }
    for m in methods[2:]:
        result["variants"][m.name] = _summary(curves[m.name])
    if "batch_lssvm" in curves:
        # What transfer adds on top of the same batch learner without priors (paired).
        result["hybrid_minus_batch_lssvm"] = _summary(curves["hybrid"] - curves["batch_lssvm"])
    if plain_config is not None:
        for name, m in zip(PLAIN_METRIC_METHODS, default_methods(plain_config), strict=True):
            result["variants"][name] = _summary(plain_curves[name])
            result["methods"][name] = {
                **m.as_dict(),
                "description": f"{m.description}, in the plain standardised space "
                               "(metric 'standard': priors trained there too)"}
        result["hybrid_minus_hybrid_standard_metric"] = _summary(
            curves["hybrid"] - plain_curves["hybrid_standard_metric"])
    if reference is not None:
        result["variants"]["no_transfer_true_kernel"] = _summary(reference)
        result["methods"]["no_transfer_true_kernel"] = {
            "kind": "no_transfer_pa",
            "description": "no-transfer PA with the kernel of priors trained on the true "
                           "labels (shows what the noise priors' hyperparameters cost PA)",
            "options": dict(PA_OPTIONS),
        }
    return result


def sim_choose(n_priors: int, new: tuple[str, ...]) -> Callable[
    [list[np.random.Generator]], tuple[list[str], list[str]]
]:
    pool = list(prior_objects())

    def choose(streams: list[np.random.Generator]) -> tuple[list[str], list[str]]:
        if n_priors >= len(pool):
            return pool, list(new)
        pick = sorted(streams[0].choice(len(pool), n_priors, replace=False).tolist())
        return [pool[i] for i in pick], list(new)

    return choose


def real_choose(data: DescriptorSet, n_priors: int) -> Callable[
    [list[np.random.Generator]], tuple[list[str], list[str]]
]:
    materials = sorted(data.classes)
    half = len(materials) // 2

    def choose(streams: list[np.random.Generator]) -> tuple[list[str], list[str]]:
        perm = streams[0].permutation(len(materials))
        priors = [materials[i] for i in perm[:half]]
        new = [materials[i] for i in perm[half:]]
        if n_priors < half:
            pick = sorted(streams[2].choice(half, n_priors, replace=False).tolist())
            priors = [priors[i] for i in pick]
        return priors, new

    return choose


def fig4_result(ctx: RunContext, reps: int) -> dict[str, Any]:
    """EM clustering of the 20 Fig. 4 objects, repeated over random train/test draws."""
    if reps < 1:
        raise ProtocolError(f"reps must be >= 1, got {reps}")
    labels = list(FIG4_OBJECTS)
    priors = [c for c in labels if c in prior_objects()]
    new = [c for c in labels if c not in priors]
    data = simulator_data(ctx, FIG4_OBJECTS)
    n_tr, n_te = ctx.protocol.n_new_train, ctx.protocol.n_new_test
    L = len(labels)
    total = np.zeros((L, L), dtype=np.int64)
    first: list[list[int]] = []
    dissimilar_count = dict.fromkeys(new, 0)
    accuracy = np.zeros(reps)
    with ProgressBar("fig4", reps, enabled=ctx.progress) as bar:
        for r in range(reps):
            rng = rep_streams(ctx.seed, "fig4", r)[1]
            tr: list[int] = []
            te: list[int] = []
            for c in labels:
                idx = rng.permutation(data.indices(c))
                if idx.size < n_tr + n_te:
                    raise ProtocolError(f"{c!r} has {idx.size} trials, fig4 needs {n_tr + n_te}")
                tr.extend(idx[:n_tr].tolist())
                te.extend(idx[n_tr : n_tr + n_te].tolist())
            y_tr = np.repeat(np.arange(L, dtype=np.int64), n_tr)
            y_te = np.repeat(np.arange(L, dtype=np.int64), n_te)
            conf = cluster_confusion(data.X[tr], y_tr, data.X[te], y_te, L, ctx.seed + r)
            total += conf
            if r == 0:
                first = conf.tolist()
            accuracy[r] = float(np.trace(conf) / conf.sum())
            for c in dissimilar_to_priors(conf, labels, priors, new):
                dissimilar_count[c] += 1
            bar.advance()
    fraction = {c: dissimilar_count[c] / reps for c in new}
    mass = prior_confusion_mass(total, labels, priors, new)
    dissimilar = [c for c in new if fraction[c] >= 0.5]
    rule = ("new objects with no confusion (either direction) with any prior object in at "
            "least half of the repetitions")
    if len(dissimilar) < 2:
        ranked = sorted(new, key=lambda c: (-fraction[c], mass[c]))
        dissimilar = [c for c in new if c in ranked[:2]]
        rule += "; fewer than 2 qualified, so the 2 least confused new objects"
    return {
        "name": "fig4",
        "protocol": {
            "description": "EM (sklearn GaussianMixture, diagonal covariances, one component "
                           "per object) on the training trials of the 20 Fig. 4 objects; "
                           "components mapped to objects by the Hungarian assignment on the "
                           "training trials; confusion on held-out trials",
            "dataset": "simulator",
            "n_train_per_object": n_tr,
            "n_test_per_object": n_te,
            "pool_size": ctx.protocol.pool_size,
            "reps": reps,
            "seed": ctx.seed,
            "descriptor": asdict(DEFAULT_CONFIG),
        },
        "labels": labels,
        "priors": priors,
        "new": new,
        "confusion": first,
        "confusion_total": total.tolist(),
        "dissimilar": dissimilar,
        "dissimilar_fraction": fraction,
        "prior_confusion_total": mass,
        "rule": rule,
        "clustering_accuracy": {"mean": float(accuracy.mean()), "std": float(accuracy.std())},
        "paper_dissimilar": list(PAPER_DISSIMILAR),
        "paper": PAPER_NUMBERS["fig4"],
    }


def dissimilar_set(ctx: RunContext) -> tuple[list[str], str]:
    """fig4's dissimilar set: from ``<out>/fig4.json`` when it matches this run, else computed."""
    path = ctx.out / "fig4.json"
    if path.is_file():
        try:
            saved = json.loads(path.read_text())
            proto = saved["protocol"]
            if (proto["seed"] == ctx.seed and proto["pool_size"] == ctx.protocol.pool_size
                    and proto["n_train_per_object"] == ctx.protocol.n_new_train
                    and proto["n_test_per_object"] == ctx.protocol.n_new_test
                    and proto["descriptor"] == json.loads(json.dumps(asdict(DEFAULT_CONFIG)))):
                chosen = [str(c) for c in saved["dissimilar"]]
                if len(chosen) >= 2 and all(c in new_objects() for c in chosen):
                    return chosen, str(path)
        except (OSError, ValueError, KeyError, TypeError):
            pass
    result = fig4_result(ctx, FIG4_DEFAULT_REPS)
    return list(result["dissimilar"]), f"computed (fig4 protocol, {FIG4_DEFAULT_REPS} reps)"


def run_named(
    name: str,
    ctx: RunContext,
    reps: int | None = None,
    extra_methods: tuple[MethodSpec, ...] = (),
    variant_names: tuple[str, ...] | None = None,
) -> dict[str, Any]:
    """Run one of :data:`EXPERIMENTS`; returns its JSON dict, ``seconds`` included.

    ``variant_names`` replaces the run's own variant list (None keeps it).
    """
    t0 = time.perf_counter()
    n = DEFAULT_REPS[name] if reps is None else reps
    if name == "fig4":
        result = fig4_result(ctx, n)
    else:
        spec = CURVE_SPECS[name]
        if variant_names is not None:
            spec = replace(spec, variant_names=variant_names)
        extra: dict[str, Any] = {}
        if spec.dataset == "simulator":
            if name == "fig3c":
                new, source = dissimilar_set(ctx)
                extra = {"dissimilar_source": source}
            else:
                new = list(new_objects())
            data = simulator_data(ctx, (*prior_objects(), *new))
            choose = sim_choose(spec.n_priors, tuple(new))
            extra["prior_pool"] = list(prior_objects())
            extra["new_objects"] = list(new)
        else:
            data = real_data(ctx)
            choose = real_choose(data, spec.n_priors)
            extra["materials"] = sorted(data.classes)
        result = run_curves(spec, ctx, n, data, choose, extra, extra_methods)
    result["seconds"] = time.perf_counter() - t0
    return result
