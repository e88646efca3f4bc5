"""Online learning benchmarks on bench.learning's data and stream: one update against
SGDClassifier.partial_fit, add_sample's cost as the task grows (against refitting
scikit-learn's SVC and the earlier batch Multi-KT), and classify's cost.
"""

# ruff: noqa: RUF001 -- the records are typeset (multiplication sign, dashes, Greek)

from __future__ import annotations

import warnings
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
from transfer_learner.hybrid import FACTOR_BYTES_PER_N2, HybridConfig, HybridLearner
from transfer_learner.online import KernelPA

from bench.common import contest, ratio, timed_each
from bench.learning import Prepared
from experiments.paper_hybrid import BatchMultiKT
from experiments.records import Record, num, pct

GOAL_UPDATE_SPEEDUP = 50.0
GOAL_VS_SVC_REFIT = 10.0
"""add_sample at the paper's task size against refitting scikit-learn's SVC on all samples."""
GOAL_WORST_MS_AT_1000 = 15.0
"""Worst add_sample (predict, then learn) of 100 once the task holds 1000 samples."""
WINDOW = 100
"""add_sample calls timed once the task holds n samples."""
PAPER_ROWS = {"exact": "exact online Multi-KT (HybridLearner, shipped)",
              "batch_refit": "Multi-KT re-solved on all samples (the earlier default)",
              "svc_refit": "scikit-learn SVC refit on all samples"}
"""The contenders of add_sample over the paper's task, by their table label."""
Step = tuple[Any, Callable[[int], object]]
"""A learner and one update of it with sample i."""


def online_updates(p: Prepared, repeats: int) -> dict[str, Any]:
    """Per-update time of hybrid and kernel-PA steps vs SGDClassifier.partial_fit, each
    repetition replaying the stream from scratch (t = 1 untimed); the test accuracy is the
    last repetition's learners'."""
    from sklearn.linear_model import SGDClassifier

    M, Z = len(p.classes), p.znew.X

    def hybrid() -> Step:
        h = HybridLearner(p.bank)

        def step(i: int) -> None:
            h.learn_one(Z[i], p.labels[i])
            h.ensure_fit()  # the exact model of all samples so far, not only the system
        return h, step

    def pa() -> Step:
        learner = KernelPA(p.bank.groups[0].kernel, Z.shape[1])
        return learner, lambda i: learner.learn_one(Z[i], p.labels[i])

    def sgd() -> Step:  # scikit-learn's online linear classifier in its passive-aggressive form
        clf = SGDClassifier(loss="hinge", penalty=None, learning_rate="pa1", eta0=1.0)
        return clf, lambda i: clf.partial_fit(Z[i : i + 1], [p.labels[i]],
                                              classes=np.asarray(p.classes))

    def replay(make: Callable[[], Step]) -> tuple[list[float], Any]:
        learner, step = make()
        for i in range(M):
            step(i)
        return timed_each(step, range(M, len(p.labels))), learner

    steps = {"hybrid": ("HybridLearner.learn_one + ensure_fit (exact Multi-KT)", hybrid),
             "no_transfer_pa": ("KernelPA.learn_one (RBF)", pa),
             "sklearn_sgd_partial_fit": ("SGDClassifier(hinge, pa1).partial_fit", sgd)}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res, pooled = contest({k: partial(replay, make) for k, (_, make) in steps.items()},
                              repeats, 1e6, lambda r: r[0])
    us = {k: 1e6 * float(np.median([np.median(t) for t, _ in v])) for k, v in res.items()}
    speed = {k: ratio(us["sklearn_sgd_partial_fit"], v) for k, v in us.items()}
    rows = []
    for key, (label, _) in steps.items():
        predicted = np.asarray(res[key][-1][1].predict(p.znew.X_test))
        rows.append({"update": label, "median of repeat medians (µs)": us[key],
                     **{c: pooled[key][c] for c in ("p10", "p90", "p99")},
                     "speed vs partial_fit": f"{num(speed[key])}×",
                     "test accuracy after t = 10": pct(np.mean(predicted == p.new.y_test))})
    return {"updates_per_repeat": len(p.labels) - M, "repeats": repeats,
            "classes": M, "descriptor_dim": int(Z.shape[1]), "table": rows, "records": [Record(
                label, f"≥ {num(GOAL_UPDATE_SPEEDUP)}× faster than SGDClassifier.partial_fit",
                f"{num(us[key])} µs", f"partial_fit {num(us['sklearn_sgd_partial_fit'])} µs",
                f"{num(speed[key])}× faster", speed[key] >= GOAL_UPDATE_SPEEDUP).row()
                for key, label in (("hybrid", "Online update, hybrid"),
                                   ("no_transfer_pa", "Online update, no-transfer PA"))]}


def _padded(h: HybridLearner, n: int, rng: np.random.Generator) -> HybridLearner:
    """The learner with its sample store padded to n rows of random coefficients: classify
    reads only the samples and coefficients, so its cost at n is measured without learning
    n samples (O(n³) in all)."""
    big = HybridLearner(h.priors, h.config)
    big.partial_fit(h.samples[:1], list(h.sample_labels[:1]))
    for lab in h.classes[1:]:
        big._open_class(lab)
    big._grow_rows(n)
    big._X[:n] = np.tile(h.samples, (-(-n // h.n_samples), 1))[:n]
    big._xsq[:n] = np.einsum("ij,ij->i", big._X[:n], big._X[:n])
    big._A[:n, : h.n_classes] = rng.standard_normal((n, h.n_classes)) * 1e-3
    big._n, big._stale = n, False
    return big


def task_growth(p: Prepared, repeats: int, sizes: tuple[int, ...] = (100, 300, 1000)
                ) -> dict[str, Any]:
    """add_sample's cost (predict, then learn) over the paper's task against refitting, then
    once the task holds n (``sizes``); classify's cost at n = 100 to 10,000. Past the
    stream, the samples are the stream again, jittered.
    """
    from sklearn.svm import SVC

    rng, cfg, big, m = np.random.default_rng(0), HybridConfig(), max(sizes), len(p.labels)
    batch = partial(BatchMultiKT, p.bank, cfg.multikt, cfg.C)
    idx = np.resize(np.arange(m), big + 21 + WINDOW)
    X, labels = p.znew.X[idx], [p.labels[i] for i in idx]
    X[m:] += 0.05 * rng.standard_normal((len(idx) - m, X.shape[1]))

    def ms(learner: Any, start: int, stop: int, predict: bool = True) -> list[float]:
        """ms of each learn_one of samples start..stop-1, with add_sample's prediction."""
        return [1e3 * t for t in timed_each(lambda i: learner.learn_one(
            X[i], labels[i], return_prediction=predict), range(start, stop))]

    def held(learner: Any, n: int) -> Any:
        learner.partial_fit(X[:n], labels[:n])
        return learner

    def svc_refit() -> list[float]:
        fit: list[Any] = []  # the last fit, once two classes were seen

        def step(i: int) -> None:
            if fit:
                fit[0].predict(X[i : i + 1])
            if len(set(labels[: i + 1])) > 1:
                fit[:] = [SVC(kernel="rbf").fit(X[: i + 1], labels[: i + 1])]
        return [1e3 * t for t in timed_each(step, range(m))]

    _, q = contest({"exact": lambda: ms(HybridLearner(p.bank), 0, m),
                    "batch_refit": lambda: ms(batch(), 0, m), "svc_refit": svc_refit}, repeats)
    med = {k: v["median"] for k, v in q.items()}
    rows, worst, batch_ms = [], float("nan"), float("nan")
    for n in sizes:
        h = held(HybridLearner(p.bank), n)
        add = ms(h, n, n + 1 + WINDOW)[1:]  # the first untimed
        learn_only = ms(h, n + 1 + WINDOW, n + 21 + WINDOW, False)
        worst, batch_ms = max(add), float(np.median(ms(held(batch(), n), n, n + 3)))
        rows.append({"n": str(n), "median": float(np.median(add)), "mean": float(np.mean(add)),
                     "worst of 100": worst,
                     "system update only (median)": float(np.median(learn_only)),
                     "batch re-solve (earlier default)": batch_ms,
                     "factor (MB)": FACTOR_BYTES_PER_N2 * n * n / 1e6})
    classify = [{"n": str(n), "classify (ms)": 1e3 * float(np.median(timed_each(
        _padded(h, n, rng).decision_function, [X[:1]] * 50)))} for n in (100, 1000, 10_000)]
    speedup = ratio(med["svc_refit"], med["exact"])
    return {"window": WINDOW, "table": rows, "classify": classify,
            "paper": {"samples": m, "repeats": repeats, "table": [
                {"add_sample (predict, then learn)": label,
                 **{c: q[k][c] for c in ("median", "p90", "p99")}}
                for k, label in PAPER_ROWS.items()]},
            "records": [
        Record(f"add_sample at the paper's task size (n = 1..{m}, {len(p.classes)} classes)",
               f"≥ {num(GOAL_VS_SVC_REFIT)}× faster than an SVC refit",
               f"{num(med['exact'])} ms median", f"SVC refit {num(med['svc_refit'])} ms, batch "
               f"Multi-KT {num(med['batch_refit'])} ms", f"{num(speedup)}× faster",
               speedup >= GOAL_VS_SVC_REFIT).row(),
        Record(f"add_sample at n = {big} task samples, worst of {WINDOW}",
               f"≤ {num(GOAL_WORST_MS_AT_1000)} ms", f"{num(worst)} ms",
               f"batch re-solve {num(batch_ms)} ms", "", worst <= GOAL_WORST_MS_AT_1000).row()]}
