"""Open-set recognition: does the learner say "unknown" for a texture outside its task?

``real-open-set`` uses the real-data protocol of the ``real`` run repetition by repetition
(the same prior/new materials, the same train/test trials and order, the same priors); the
task is then taught only 7 of the 10 new materials, drawn per repetition, and the test
trials of the other, never-taught materials are the unknowns. ``sim-open-set`` does the
same on the simulator (the 10 prior objects, 8 of the 12 new objects taught, 4 held out):
``HELD_OUT`` of the new textures, rounded, in both runs. After each round t the unknown
score of every test trial is compared between taught and never-taught textures:

- AUROC (never-taught = positive, a low score = unknown);
- detection at 5 %: the share of never-taught trials flagged at the threshold that flags
  5 % of the taught materials' test trials (the rate a per-t oracle threshold reaches);
- at the library's default threshold (``LearnerConfig().unknown_threshold``): the share of
  taught trials flagged unknown, of never-taught trials flagged, and the closed-set
  accuracy on the taught materials with the unknown option on (correct and not flagged).

Several scores are compared (``SCORES``); the library's is :func:`transfer_learner.novelty.
familiarity`. Run: ``python -m experiments.run real-open-set|sim-open-set [--reps N]
[--seed S] [--out DIR]``; writes ``<out>/<name>.json`` and ``<out>/<name>.png`` (ROC curves
at t = 1, 3, 10).
"""

from __future__ import annotations

import sys
import time
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from biotac_driver_sim.objects import new_objects, prior_objects
from numpy.typing import NDArray
from sklearn.metrics import roc_auc_score, roc_curve
from threadpoolctl import threadpool_limits
from transfer_learner.learner import LearnerConfig
from transfer_learner.novelty import unknown_score
from transfer_learner.online_base import OnlineLearner

from experiments.datasets import DescriptorSet
from experiments.errors import ExperimentError, ProtocolError
from experiments.methods import default_methods
from experiments.progress import ProgressBar
from experiments.protocol import Protocol, draw_split, train_priors
from experiments.results_io import write_json
from experiments.suite import (
    RunContext,
    real_choose,
    real_data,
    rep_streams,
    sim_choose,
    simulator_data,
)

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
Chooser = Callable[[list[np.random.Generator]], tuple[list[str], list[str]]]

NAMES: tuple[str, ...] = ("real-open-set", "sim-open-set")
DEFAULT_REPS = 50
ROC_T: tuple[int, ...] = (1, 3, 10)
FPR_GRID = np.linspace(0.0, 1.0, 101)
FALSE_UNKNOWN = 0.05
HELD_OUT = 0.3
"""Share of the new textures the task is never taught (rounded, at least one)."""


def _library(learner: OnlineLearner, Z: FloatArray, F: FloatArray) -> FloatArray:
    return unknown_score(F)


def _margin(learner: OnlineLearner, Z: FloatArray, F: FloatArray) -> FloatArray:
    if F.shape[1] < 2:
        return F[:, 0]
    part = np.sort(F, axis=1)
    return part[:, -1] - part[:, -2]


def _familiarity(learner: OnlineLearner, Z: FloatArray, F: FloatArray) -> FloatArray:
    """``max_i k(x, x_i)`` over the task samples: closeness in the learner's kernel space."""
    out: FloatArray = learner.kernel(Z, learner.samples).max(axis=1)
    return out


def _class_familiarity(learner: OnlineLearner, Z: FloatArray, F: FloatArray) -> FloatArray:
    """Familiarity to the winning class's samples only."""
    K = learner.kernel(Z, learner.samples)
    own = np.asarray([learner.classes.index(c) for c in learner.sample_labels])
    win = F.argmax(axis=1)
    K[own[None, :] != win[:, None]] = 0.0
    out: FloatArray = K.max(axis=1)
    return out


SCORES: dict[str, tuple[str, Callable[[OnlineLearner, FloatArray, FloatArray], FloatArray]]] = {
    "top": ("the winning class's decision value max_c f_c(x) "
            "(transfer_learner.novelty.unknown_score, the library's)", _library),
    "margin": ("top-1 minus top-2 decision value", _margin),
    "familiarity": ("kernel-space familiarity max_i k(x, x_i) over the task samples",
                    _familiarity),
    "class_familiarity": ("max k(x, x_i) over the samples of the winning class",
                          _class_familiarity),
}
"""Unknown scores compared: each is low for unknown descriptors."""
LIBRARY_SCORE = "top"
SWEEP = np.round(np.arange(-1.0, 1.0001, 0.05), 2)
"""Thresholds of the library score whose false-unknown and detection rates are reported."""
RULE = ("the largest threshold of the sweep whose false-unknown rate on the taught "
        "textures, averaged over t = 1..10 and the repetitions, is at most 5 %")
"""How the library's default threshold was chosen (on seed 1 of real-open-set)."""


def rule_threshold(thresholds: FloatArray, false_unknown_over_t: FloatArray) -> float:
    """:data:`RULE` applied to a sweep (the lowest threshold if none qualifies)."""
    ok = np.flatnonzero(false_unknown_over_t <= FALSE_UNKNOWN)
    return float(thresholds[ok[-1]] if ok.size else thresholds[0])


def _summary(a: FloatArray) -> dict[str, list[float]]:
    ddof = 1 if a.shape[0] > 1 else 0
    return {"mean": [float(v) for v in np.nanmean(a, axis=0)],
            "std": [float(v) for v in np.nanstd(a, axis=0)],
            "sem": [float(v) for v in np.nanstd(a, axis=0, ddof=ddof) / np.sqrt(a.shape[0])]}


def detection_at(known: FloatArray, unseen: FloatArray, false_unknown: float) -> float:
    """Share of unseen scores below the threshold that flags ``false_unknown`` of known."""
    threshold = float(np.quantile(known, false_unknown))
    return float(np.mean(unseen < threshold))


def auroc(known: FloatArray, unseen: FloatArray) -> float:
    """AUROC of "unseen" against "known" with low familiarity meaning unseen."""
    y = np.r_[np.zeros(known.size), np.ones(unseen.size)]
    return float(roc_auc_score(y, -np.r_[known, unseen]))


def _chooser(name: str, ctx: RunContext) -> tuple[DescriptorSet, Chooser, str, dict[str, Any]]:
    if name == "real-open-set":
        data = real_data(ctx)
        return data, real_choose(data, 10), "real", {"materials": sorted(data.classes)}
    new = list(new_objects())
    data = simulator_data(ctx, (*prior_objects(), *new))
    return (data, sim_choose(10, tuple(new)), "simulator",
            {"prior_pool": list(prior_objects()), "new_objects": new})


def run_open_set(name: str, ctx: RunContext, reps: int, n_unseen: int | None = None,
                 ) -> dict[str, Any]:
    """One open-set run (module docstring); returns the JSON dict."""
    if name not in NAMES:
        raise ExperimentError(f"unknown open-set run {name!r}; choose from {NAMES}")
    if reps < 1:
        raise ProtocolError(f"reps must be >= 1, got {reps}")
    t0 = time.perf_counter()
    data, choose, dataset, extra = _chooser(name, ctx)
    config = ctx.learner
    threshold = config.unknown_threshold
    T = ctx.protocol.n_new_train
    auc = {s: np.full((reps, T), np.nan) for s in SCORES}
    det = {s: np.full((reps, T), np.nan) for s in SCORES}
    cut = {s: np.full((reps, T), np.nan) for s in SCORES}
    q05 = np.zeros((reps, T))
    false_unknown = np.zeros((reps, T))
    detected = np.zeros((reps, T))
    open_acc = np.zeros((reps, T))
    closed_acc = np.zeros((reps, T))
    tprs = {t: np.zeros((reps, FPR_GRID.size)) for t in ROC_T if t <= T}
    sweep_fu = np.zeros((reps, T, SWEEP.size))
    sweep_det = np.zeros((reps, T, SWEEP.size))
    drawn: list[dict[str, list[str]]] = []
    with ProgressBar(name, reps, enabled=ctx.progress) as bar:
        for r in range(reps):
            streams = rep_streams(ctx.seed, dataset, r)
            priors, new = choose(streams)
            split = draw_split(data, priors, new, ctx.protocol, streams[1])
            trained = train_priors(data, split, config)
            held = n_unseen if n_unseen is not None else max(1, round(HELD_OUT * len(new)))
            pick = np.random.default_rng(
                np.random.SeedSequence([ctx.seed, zlib.crc32(name.encode()), r]))
            out_idx = set(pick.choice(len(new), held, replace=False).tolist())
            unseen = [c for i, c in enumerate(new) if i in out_idx]
            seen = [c for c in new if c not in unseen]
            if len(seen) < 2:
                raise ProtocolError(f"{len(seen)} taught textures; need at least 2")
            drawn.append({"priors": list(priors), "seen": seen, "unseen": unseen})
            learner = default_methods(config)[0].build(trained)
            Z = trained.standardizer.transform(data.X[split.new_test])
            truth = np.asarray(split.new_test_labels)
            is_unseen: BoolArray = np.isin(truth, unseen)
            for t, rnd in enumerate(split.rounds):
                taught = [(row, lab) for row, lab in rnd if lab in seen]
                rows = np.asarray([row for row, _ in taught], dtype=np.int64)
                learner.partial_fit(trained.standardizer.transform(data.X[rows]),
                                    [lab for _, lab in taught])
                F = learner.decision_function(Z)
                for s, (_, fn) in SCORES.items():
                    v = fn(learner, Z, F)
                    auc[s][r, t] = auroc(v[~is_unseen], v[is_unseen])
                    det[s][r, t] = detection_at(v[~is_unseen], v[is_unseen], FALSE_UNKNOWN)
                    cut[s][r, t] = float(np.quantile(v[~is_unseen], FALSE_UNKNOWN))
                fam = unknown_score(F)
                q05[r, t] = float(np.quantile(fam[~is_unseen], FALSE_UNKNOWN))
                below = fam[:, None] < SWEEP[None, :]
                sweep_fu[r, t] = below[~is_unseen].mean(axis=0)
                sweep_det[r, t] = below[is_unseen].mean(axis=0)
                flagged = fam < threshold
                false_unknown[r, t] = float(np.mean(flagged[~is_unseen]))
                detected[r, t] = float(np.mean(flagged[is_unseen]))
                pred = np.asarray(learner.classes)[F.argmax(axis=1)]
                right = (pred == truth)[~is_unseen]
                closed_acc[r, t] = float(np.mean(right))
                open_acc[r, t] = float(np.mean(right & ~flagged[~is_unseen]))
                if t + 1 in tprs:
                    y = is_unseen.astype(np.int64)
                    fpr, tpr, _ = roc_curve(y, -fam)
                    tprs[t + 1][r] = np.interp(FPR_GRID, fpr, tpr)
            bar.advance()
    lib = LIBRARY_SCORE
    goals = []
    if T >= 10:
        goals.append({"goal": "AUROC >= 0.95 at t = 10", "value": round(
            float(np.mean(auc[lib][:, 9])), 4), "met": bool(np.mean(auc[lib][:, 9]) >= 0.95)})
    if T >= 3:
        goals.append({"goal": "AUROC >= 0.90 at t = 3", "value": round(
            float(np.mean(auc[lib][:, 2])), 4), "met": bool(np.mean(auc[lib][:, 2]) >= 0.90)})
    return {
        "name": name,
        "protocol": {
            "description": f"{dataset} data as the {'real' if dataset == 'real' else 'fig3a'} "
                           "run (same priors, splits and order per repetition); the task is "
                           "taught the seen new textures only, the test trials of the "
                           "unseen ones are the unknowns",
            "dataset": dataset, "n_priors": len(drawn[0]["priors"]),
            "n_seen": len(drawn[0]["seen"]), "n_unseen": len(drawn[0]["unseen"]),
            "reps": reps, "seed": ctx.seed, "false_unknown_rate": FALSE_UNKNOWN,
            "learner": "the library's default task learner (LearnerConfig().hybrid)",
            **{k: v for k, v in vars(ctx.protocol).items()}, **extra,
        },
        "t": ctx.protocol.t_values(),
        "score": lib,
        "score_description": SCORES[lib][0],
        "auroc": _summary(auc[lib]),
        "detect_at_5": _summary(det[lib]),
        "default_threshold": threshold,
        "threshold_at_5": _summary(q05),
        "threshold_sweep": {
            "threshold": [float(v) for v in SWEEP],
            "false_unknown": sweep_fu.mean(axis=0).round(4).tolist(),
            "detected": sweep_det.mean(axis=0).round(4).tolist(),
            "false_unknown_over_t": sweep_fu.mean(axis=(0, 1)).round(4).tolist(),
            "detected_over_t": sweep_det.mean(axis=(0, 1)).round(4).tolist(),
            "rule": RULE,
            "rule_threshold": rule_threshold(SWEEP, sweep_fu.mean(axis=(0, 1))),
        },
        "at_default_threshold": {
            "false_unknown": _summary(false_unknown),
            "detected": _summary(detected),
            "seen_accuracy_unknown_on": _summary(open_acc),
            "seen_accuracy_closed_set": _summary(closed_acc),
        },
        "scores": {s: {"description": d, "auroc": _summary(auc[s]),
                       "detect_at_5": _summary(det[s]), "threshold_at_5": _summary(cut[s])}
                   for s, (d, _) in SCORES.items()},
        "roc": {str(t): {"fpr": [float(v) for v in FPR_GRID],
                         "tpr": [float(v) for v in tp.mean(axis=0)]} for t, tp in tprs.items()},
        "textures": drawn,
        "goals": goals,
        "seconds": time.perf_counter() - t0,
    }


def roc_figure(result: dict[str, Any], path: Path) -> Path:
    """Mean ROC curves (unseen detected against taught flagged) at t = 1, 3, 10."""
    fig, ax = plt.subplots(figsize=(5.2, 4.6), dpi=110)
    colors = ["tab:red", "tab:orange", "tab:blue"]
    t_list = list(result["t"])
    for (t, roc), color in zip(result["roc"].items(), colors, strict=False):
        a = result["auroc"]["mean"][t_list.index(int(t))]
        ax.plot(roc["fpr"], roc["tpr"], color=color, lw=2, label=f"t = {t} (AUROC {a:.3f})")
        at = result["at_default_threshold"]
        i = t_list.index(int(t))
        ax.plot(at["false_unknown"]["mean"][i], at["detected"]["mean"][i], "o", color=color,
                ms=6, mec="black")
    ax.axvline(FALSE_UNKNOWN, color="gray", ls=":", lw=1)
    ax.plot([0, 1], [0, 1], color="gray", lw=0.8)
    p = result["protocol"]
    ax.set_xlabel("taught textures flagged unknown (false-unknown rate)")
    ax.set_ylabel("never-taught textures flagged unknown")
    ax.set_title(f"{result['name']}: {p['n_seen']} taught, {p['n_unseen']} unseen, "
                 f"{p['reps']} reps, seed {p['seed']}; dots: default threshold "
                 f"{result['default_threshold']:g}", fontsize=8)
    ax.legend(loc="lower right")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.01)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def write(result: dict[str, Any], out: Path) -> tuple[Path, Path]:
    """``<out>/<name>.json`` (atomically) and its ROC figure."""
    out.mkdir(parents=True, exist_ok=True)
    js = write_json(out, result["name"], result)
    return js, roc_figure(result, out / f"{result['name']}.png")


def run(name: str, out: Path, seed: int = 0, reps: int | None = None,
        protocol: Protocol | None = None, cache: bool = True, progress: bool = True,
        ) -> dict[str, Any]:
    """Run and write one open-set run; returns its result."""
    ctx = RunContext(out=out, seed=seed, protocol=protocol or Protocol(),
                     cache_dir=out / "cache" if cache else None, progress=progress,
                     learner=LearnerConfig())
    with threadpool_limits(limits=1):
        result = run_open_set(name, ctx, DEFAULT_REPS if reps is None else reps)
    js, png = write(result, out)
    if progress:
        print(f"{name}: {result['seconds']:.1f} s -> {js}, {png}", file=sys.stderr)
    return result

