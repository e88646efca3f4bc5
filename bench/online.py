"""Online learning benchmarks: one update against SGDClassifier.partial_fit and against
refitting (scikit-learn's SVC, the earlier batch Multi-KT), add_sample's cost as the task
grows, the exact learner's drift from a fresh solve, and classify's cost.

Same data and stream as the other learner benchmarks (bench.learning.Prepared);
contenders interleaved repetition by repetition.
"""

# ruff: noqa: RUF001 -- the records are typeset (multiplication sign, dashes, Greek)

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray
from transfer_learner.hybrid import FACTOR_BYTES_PER_N2, HybridLearner
from transfer_learner.multikt import SharedSystem, fit_multikt
from transfer_learner.online import KernelPA

from bench.common import interleaved, quantiles, ratio
from bench.learning import Prepared, make_sgd
from experiments.paper_hybrid import BatchMultiKT
from experiments.records import Record, num, pct

GOAL_UPDATE_SPEEDUP = 50.0
GOAL_VS_SVC_REFIT = 10.0
"""add_sample at the paper's task size against refitting scikit-learn's SVC on all samples."""
GOAL_WORST_MS_AT_1000 = 15.0
"""Worst add_sample (predict, then learn) of 100 once the task holds 1000 samples."""
DRIFT_UPDATES = 1000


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
        h.ensure_fit()  # the exact model of all samples so far, not only the system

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
    out["vs_refit"] = _vs_refit(p, max(3, repeats // 3))
    out["records"] = out["vs_refit"].pop("records")
    out["records"] += [Record(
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
        for key, label in (("hybrid", "HybridLearner.learn_one + ensure_fit (exact Multi-KT)"),
                           ("no_transfer_pa", "KernelPA.learn_one (RBF)"),
                           ("sklearn_sgd_partial_fit", "SGDClassifier(hinge, pa1).partial_fit"))
        for x in [out[key]]]
    return out


def _svc_step(state: dict[str, Any], x: NDArray[np.float64], label: str) -> None:
    """Predict with the SVC of the samples so far, then refit it on all of them."""
    from sklearn.svm import SVC

    X, y = state.setdefault("X", []), state.setdefault("y", [])
    if state.get("clf") is not None:
        state["clf"].predict(x[None, :])
    X.append(x)
    y.append(label)
    state["clf"] = SVC(kernel="rbf").fit(np.asarray(X), y) if len(set(y)) > 1 else None


def _vs_refit(p: Prepared, repeats: int) -> dict[str, Any]:
    """Predict-then-learn (what add_sample does) over the paper-sized stream, per call.

    The exact learner (its refit of the previous sample's λ search included, since the
    prediction reads the model), the earlier default (Multi-KT re-solved from scratch on all
    samples, no class weights: the batch solve it equals) and scikit-learn's SVC refit on
    all samples so far, interleaved; medians over all calls of all repetitions.
    """
    labels = [str(v) for v in p.data.new.y_train]
    times: dict[str, list[float]] = {}
    exact_cfg = HybridLearner(p.bank).config

    def run(name: str, make: Callable[[], Any], step: Callable[[Any, int], None]
            ) -> Callable[[], float]:
        def once() -> float:
            learner = make()
            own = times.setdefault(name, [])
            for i in p.stream:
                t0 = time.perf_counter()
                step(learner, int(i))
                own.append(time.perf_counter() - t0)
            return float(np.median(own))
        return once

    def learn(h: Any, i: int) -> None:
        h.learn_one(p.Zn[i], labels[i], return_prediction=True)

    runs = {
        "exact": run("exact", lambda: HybridLearner(p.bank), learn),
        "batch_refit": run("batch_refit",
                           lambda: BatchMultiKT(p.bank, exact_cfg.multikt, exact_cfg.C), learn),
        "svc_refit": run("svc_refit", dict, lambda st, i: _svc_step(st, p.Zn[i], labels[i])),
    }
    for r in runs.values():
        r()  # warm-up
    times.clear()
    interleaved(runs, repeats)
    med = {k: 1e3 * float(np.median(v)) for k, v in times.items()}
    q = {k: {kk: 1e3 * vv for kk, vv in quantiles(v).items() if kk != "n"}
         for k, v in times.items()}
    speedup = ratio(med["svc_refit"], med["exact"])
    n = int(p.stream.shape[0])
    return {
        "samples": n, "repeats": repeats, "median_ms": med,
        "speedup_vs_svc_refit": speedup, "speedup_vs_batch_refit": ratio(med["batch_refit"],
                                                                         med["exact"]),
        "table": [{"add_sample (predict, then learn)": label, "median": q[k]["median"],
                   "p90": q[k]["p90"], "p99": q[k]["p99"]}
                  for k, label in (("exact", "exact online Multi-KT (HybridLearner, shipped)"),
                                   ("batch_refit", "Multi-KT re-solved on all samples "
                                    "(the earlier default)"),
                                   ("svc_refit", "scikit-learn SVC refit on all samples"))],
        "records": [Record(
            f"add_sample at the paper's task size (n = 1..{n}, {len(p.classes)} classes)",
            f"≥ {num(GOAL_VS_SVC_REFIT)}× faster than an SVC refit",
            f"{num(med['exact'])} ms median", f"SVC refit {num(med['svc_refit'])} ms, batch "
            f"Multi-KT {num(med['batch_refit'])} ms", f"{num(speedup)}× faster",
            speedup >= GOAL_VS_SVC_REFIT).row()],
    }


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


# -- long tasks: add_sample, drift and classify as the task grows ------------------------
def _grown_stream(p: Prepared, n: int, rng: np.random.Generator) -> tuple[NDArray[np.float64],
                                                                         list[str]]:
    """n task samples: the new training samples cycled with small jitter (timing only)."""
    idx = np.resize(p.stream, n)
    labels = [str(p.data.new.y_train[i]) for i in idx]
    return p.Zn[idx] + 0.05 * rng.standard_normal((n, p.Zn.shape[1])), labels


def _drift(h: HybridLearner) -> dict[str, float]:
    """Largest relative difference of the learner's system and model to a fresh solve."""
    n, M = h.n_samples, h.n_classes
    X = h.samples
    Minv = np.asarray(np.linalg.inv(h.kernel(X) + np.eye(n) / h.C), dtype=np.float64)
    Y = -np.ones((n, M))
    Y[np.arange(n), h._y[:n]] = 1.0
    P = h._P[:n]
    fresh = SharedSystem.from_inverse(Minv, Y, P)
    mine = h.system()
    rel = {k: float(np.max(np.abs(getattr(mine, k) - getattr(fresh, k))))
           / max(float(np.max(np.abs(getattr(fresh, k)))), 1e-300)
           for k in ("v", "MinvY", "MinvP", "diag")}
    mk = h.config.multikt
    sol = fit_multikt(h.kernel(X), Y, P, h.C, mk, h.priors.eligible(mk.min_prior_auc,
                                                                   mk.min_prior_z))
    h.ensure_fit()
    rel["alpha"] = float(np.max(np.abs(h._A[:n, :M] - sol.alpha))) / float(
        np.max(np.abs(sol.alpha)))
    rel["lambda"] = float(np.max(np.abs(h._lam[:M] - sol.lambda_dense(h.priors.n_priors))))
    return rel


def _classify_ms(h: HybridLearner, x: NDArray[np.float64], repeats: int = 50) -> float:
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        h.decision_function(x[None, :])
        ts.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(ts))


def _padded(h: HybridLearner, n: int, rng: np.random.Generator) -> HybridLearner:
    """The learner with its sample store padded to n rows of random coefficients: classify
    reads only the samples and coefficients, so its cost at n is measured without learning
    n samples (O(n³) in all)."""
    big = HybridLearner(h.priors, h.config)
    big.partial_fit(h.samples[:1], list(h.sample_labels[:1]))
    for lab in h.classes[1:]:
        big._open_class(lab)
    big._grow_rows(n)
    k = h.n_samples
    reps = -(-n // k)
    big._X[:n] = np.tile(h.samples, (reps, 1))[:n]
    big._xsq[:n] = np.einsum("ij,ij->i", big._X[:n], big._X[:n])
    big._A[:n, : h.n_classes] = rng.standard_normal((n, h.n_classes)) * 1e-3
    big._n = n
    big._stale = False
    return big


def task_growth(p: Prepared, sizes: tuple[int, ...] = (100, 300, 1000)) -> dict[str, Any]:
    """Per-sample cost of predict-then-learn (what add_sample does) once the task holds n,
    the drift after DRIFT_UPDATES updates, and classify's cost at n = 100, 1000, 10,000.

    The exact learner first holds n samples and learns one more (untimed), then the next
    100, each timed (mean, median, worst); the batch re-solve it replaces is timed on a few.
    """
    rng = np.random.default_rng(0)
    window = 100
    out: dict[str, Any] = {"sizes": list(sizes), "window": window, "results": {}}
    big = max(sizes)
    X, labels = _grown_stream(p, max(big, DRIFT_UPDATES) + 1 + window, rng)
    rows = []
    for n in sizes:
        h = HybridLearner(p.bank)
        h.partial_fit(X[:n], labels[:n])
        h.learn_one(X[n], labels[n], return_prediction=True)
        times, learn_only = [], []
        for i in range(n + 1, n + 1 + window):
            t0 = time.perf_counter()
            h.learn_one(X[i], labels[i], return_prediction=True)
            times.append(time.perf_counter() - t0)
        for i in range(n + 1 + window, n + 1 + window + 20):
            t0 = time.perf_counter()
            h.learn_one(X[i % X.shape[0]], labels[i % X.shape[0]])
            learn_only.append(time.perf_counter() - t0)
        batch = BatchMultiKT(p.bank, h.config.multikt, h.config.C)
        batch.partial_fit(X[:n], labels[:n])
        b_times = []
        for i in range(n, n + 3):
            t0 = time.perf_counter()
            batch.learn_one(X[i], labels[i], return_prediction=True)
            b_times.append(time.perf_counter() - t0)
        res = {"mean_ms": 1e3 * float(np.mean(times)), "median_ms": 1e3 * float(np.median(times)),
               "max_ms": 1e3 * float(np.max(times)),
               "learn_only_median_ms": 1e3 * float(np.median(learn_only)),
               "batch_refit_median_ms": 1e3 * float(np.median(b_times)),
               "factor_mb": FACTOR_BYTES_PER_N2 * n * n / 1e6, "refactors": h.refactors}
        out["results"][str(n)] = res
        rows.append({"n": str(n), "median": res["median_ms"], "mean": res["mean_ms"],
                     "worst of 100": res["max_ms"],
                     "system update only (median)": res["learn_only_median_ms"],
                     "batch re-solve (earlier default)": res["batch_refit_median_ms"],
                     "factor (MB)": res["factor_mb"]})
    out["table"] = rows
    h = HybridLearner(p.bank)
    h.partial_fit(X[:DRIFT_UPDATES], labels[:DRIFT_UPDATES])
    out["drift"] = {"updates": DRIFT_UPDATES, **_drift(h), "refactors": h.refactors}
    out["classify"] = [{"n": str(n), "classify (ms)": _classify_ms(_padded(h, n, rng), X[0])}
                       for n in (100, 1000, 10_000)]
    worst = out["results"][str(big)]["max_ms"] if str(big) in out["results"] else float("nan")
    drift = max(v for k, v in out["drift"].items() if k not in ("updates", "refactors"))
    out["records"] = [
        Record(f"add_sample at n = {big} task samples, worst of {window}",
               f"≤ {num(GOAL_WORST_MS_AT_1000)} ms", f"{num(worst)} ms",
               f"batch re-solve {num(out['results'][str(big)]['batch_refit_median_ms'])} ms",
               "", worst <= GOAL_WORST_MS_AT_1000).row(),
        Record(f"Drift from a fresh solve after {DRIFT_UPDATES} updates", "≤ 1e-8 relative",
               f"{drift:.1e}", f"re-factors: {out['drift']['refactors']}", "",
               drift <= 1e-8).row(),
    ]
    return out
