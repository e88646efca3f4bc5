"""Online learning benchmarks: one update against SGDClassifier.partial_fit, and
add_sample's cost as a task grows.

Same data and stream as the other learner benchmarks (bench.learning.Prepared);
contenders interleaved repetition by repetition.
"""

# ruff: noqa: RUF001 -- the records are typeset (multiplication sign, dashes, Greek)

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from transfer_learner.learner import LearnerConfig
from transfer_learner.online import HybridLearner, KernelPA

from bench.common import interleaved, quantiles, ratio
from bench.learning import Prepared, make_sgd
from experiments.records import Record, num, pct

GOAL_UPDATE_SPEEDUP = 50.0


# -- online updates ---------------------------------------------------------------------
def online_updates(p: Prepared, repeats: int) -> dict[str, Any]:
    """Per-update time of hybrid and kernel-PA steps vs SGDClassifier.partial_fit.

    Each repetition replays the stream from scratch; the first sample of every class
    (t = 1, including Multi-KT for the hybrid) is learned untimed, then each of the
    following updates (t = 2..10, known classes) is timed on its own.
    """
    M = len(p.classes)
    labels = [str(v) for v in p.data.new.y_train]
    first, rest = p.stream[:M], p.stream[M:]
    kernel = p.bank.groups[0].kernel
    all_classes = np.asarray(p.classes)

    def _run(name: str, make: Callable[[], Any], step: Callable[[Any, int], None],
             init: Callable[[Any], None] | None = None) -> Callable[[], float]:
        def once() -> float:
            learner = make()
            for i in first:
                step(learner, int(i))
            if init is not None:
                init(learner)
            times = np.empty(rest.shape[0])
            for j, i in enumerate(rest):
                t0 = time.perf_counter()
                step(learner, int(i))
                times[j] = time.perf_counter() - t0
            per_rep.setdefault(name, []).extend(times.tolist())
            return float(np.median(times))
        return once

    per_rep: dict[str, list[float]] = {}

    def hybrid_step(h: HybridLearner, i: int) -> None:
        h.learn_one(p.Zn[i], labels[i])

    def pa_step(pa: KernelPA, i: int) -> None:
        pa.learn_one(p.Zn[i], labels[i])

    def sgd_step(clf: Any, i: int) -> None:
        clf.partial_fit(p.Zn[i : i + 1], [labels[i]], classes=all_classes)

    def make_hybrid() -> HybridLearner:
        return HybridLearner(p.bank)

    def make_pa() -> KernelPA:
        return KernelPA(kernel, p.Zn.shape[1])

    runs = {
        "hybrid": _run("hybrid", make_hybrid, hybrid_step, lambda h: h.lambdas()),
        "no_transfer_pa": _run("no_transfer_pa", make_pa, pa_step),
        "sklearn_sgd_partial_fit": _run("sklearn_sgd_partial_fit", make_sgd, sgd_step),
    }
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for run in runs.values():  # warm-up: imports, first-call caches
            run()
        per_rep.clear()
        medians = interleaved(runs, repeats)
    pooled = per_rep
    out: dict[str, Any] = {"updates_per_repeat": int(rest.shape[0]), "repeats": repeats,
                           "classes": M, "descriptor_dim": int(p.Zn.shape[1])}
    for name in runs:
        out[name] = {"median_of_repeat_medians_us": 1e6 * float(np.median(medians[name])),
                     "pooled_us": {k: 1e6 * v if k != "n" else v
                                   for k, v in quantiles(pooled[name]).items()}}
    sgd = out["sklearn_sgd_partial_fit"]["median_of_repeat_medians_us"]
    for name in ("hybrid", "no_transfer_pa"):
        out[name]["speedup_vs_sgd"] = ratio(sgd, out[name]["median_of_repeat_medians_us"])
        out[name]["goal_met"] = out[name]["speedup_vs_sgd"] >= GOAL_UPDATE_SPEEDUP
    out["accuracy_after_t10"] = _final_accuracy(p)
    out["records"] = [Record(
        label, f"≥ {num(GOAL_UPDATE_SPEEDUP)}× faster than SGDClassifier.partial_fit",
        f"{num(out[key]['median_of_repeat_medians_us'])} µs", f"partial_fit {num(sgd)} µs",
        f"{num(out[key]['speedup_vs_sgd'])}× faster", out[key]["goal_met"]).row()
        for key, label in (("hybrid", "Online update, hybrid"),
                           ("no_transfer_pa", "Online update, no-transfer PA"))]
    out["table"] = [
        {"update": label, "median of repeat medians (µs)": x["median_of_repeat_medians_us"],
         "p10": x["pooled_us"]["p10"], "p90": x["pooled_us"]["p90"],
         "p99": x["pooled_us"]["p99"],
         "speed vs partial_fit": f"{num(x.get('speedup_vs_sgd', 1.0))}×",
         "test accuracy after t = 10": pct(out["accuracy_after_t10"][key])}
        for key, label in (("hybrid", "HybridLearner.learn_one (PA step on x′ = (φ, σ))"),
                           ("no_transfer_pa", "KernelPA.learn_one (RBF)"),
                           ("sklearn_sgd_partial_fit", "SGDClassifier(hinge, pa1).partial_fit"))
        for x in [out[key]]]
    return out


def _final_accuracy(p: Prepared) -> dict[str, float]:
    """Test accuracy after the whole stream: the contenders learn, not just run."""
    labels = [str(v) for v in p.data.new.y_train]
    truth = p.data.new.y_test
    h = HybridLearner(p.bank)
    pa = KernelPA(p.bank.groups[0].kernel, p.Zn.shape[1])
    sgd = make_sgd()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for i in p.stream:
            h.learn_one(p.Zn[i], labels[i])
            pa.learn_one(p.Zn[i], labels[i])
            sgd.partial_fit(p.Zn[i : i + 1], [labels[i]], classes=np.asarray(p.classes))
    return {
        "hybrid": float(np.mean(np.asarray(h.predict(p.Zn_test)) == truth)),
        "no_transfer_pa": float(np.mean(np.asarray(pa.predict(p.Zn_test)) == truth)),
        "sklearn_sgd_partial_fit": float(np.mean(sgd.predict(p.Zn_test) == truth)),
    }


# -- long tasks: the refit default's cost as the task grows -----------------------------
def _grown_stream(p: Prepared, n: int, rng: np.random.Generator) -> tuple[NDArray[np.float64],
                                                                         list[str]]:
    """n task samples: the new training samples cycled with small jitter (timing only)."""
    idx = np.resize(p.stream, n)
    labels = [str(p.data.new.y_train[i]) for i in idx]
    return p.Zn[idx] + 0.05 * rng.standard_normal((n, p.Zn.shape[1])), labels


def task_growth(p: Prepared, sizes: tuple[int, ...] = (100, 300, 1000)) -> dict[str, Any]:
    """Per-sample cost of predict-then-learn (what add_sample does) once the task holds n.

    Contenders: the façade's hybrid (refit mode, refit_max_samples 300), the same without
    the cap (a refit at every sample), and the paper's PA-step hybrid. Each learner first
    holds n samples and learns one more (untimed), then learns the next ``window``
    samples, each timed: the mean is the amortised cost, the max the worst request.
    """
    rng = np.random.default_rng(0)
    capped = LearnerConfig().hybrid
    configs = {"refit_capped": capped, "refit_every_sample": replace(capped,
                                                                     refit_max_samples=None),
               "pa_steps": replace(capped, refit_each_sample=False)}
    out: dict[str, Any] = {"sizes": list(sizes), "cap": capped.refit_max_samples,
                           "growth": capped.refit_growth, "results": {}}
    for n in sizes:
        window = max(10, int(np.ceil(n * capped.refit_growth)) + 1)
        X, labels = _grown_stream(p, n + 1 + window, rng)
        row: dict[str, Any] = {}
        for name, cfg in configs.items():
            h = HybridLearner(p.bank, cfg)
            h.partial_fit(X[:n], labels[:n])
            # One untimed step first: a refit is lazy, so sample i's refit runs in call i + 1.
            h.learn_one(X[n], labels[n], return_prediction=True)
            w = window if name != "refit_every_sample" or n <= 300 else 3
            times = []
            for i in range(n + 1, n + 1 + w):
                t0 = time.perf_counter()
                h.learn_one(X[i], labels[i], return_prediction=True)
                times.append(time.perf_counter() - t0)
            row[name] = {"samples_timed": w, "mean_ms": 1e3 * float(np.mean(times)),
                         "median_ms": 1e3 * float(np.median(times)),
                         "max_ms": 1e3 * float(np.max(times))}
        out["results"][str(n)] = row
    names = {"refit_capped": f"refit, capped at {out['cap']} (default)",
             "refit_every_sample": "refit at every sample (no cap)",
             "pa_steps": "the paper's PA-I steps"}
    out["table"] = [{"n": str(n), "learner": label, "mean": x["mean_ms"], "median": x["median_ms"],
                     "max": x["max_ms"], "samples timed": str(x["samples_timed"])}
                    for n in sizes for key, label in names.items()
                    for x in [out["results"][str(n)][key]]]
    big = out["results"][str(max(sizes))]
    cap, every = big["refit_capped"], big["refit_every_sample"]
    out["records"] = [Record(
        f"add_sample at n = {max(sizes)} task samples (refit default)", "–",
        f"{num(cap['mean_ms'])} ms mean, {num(cap['max_ms'])} ms worst "
        f"(refit_max_samples {out['cap']})",
        f"refit at every sample: {num(every['median_ms'])} ms",
        f"{num(every['median_ms'] / cap['mean_ms'])}× less on average").row()]
    return out
