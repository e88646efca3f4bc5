"""Learner benchmarks: the shared data and stream, the paper's transfer step, prior training.

Every contender runs on the same standardised simulated descriptors (`prepare`) and the
same sample stream, and contenders are interleaved repetition by repetition so a busy
machine slows them alike.
"""

# ruff: noqa: RUF001 -- the records are typeset (multiplication sign, Greek)

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from transfer_learner.kernels import median_heuristic_gamma
from transfer_learner.learner import LearnerConfig, TransferLearner
from transfer_learner.lssvm import DEFAULT_CS, DEFAULT_GAMMA_FACTORS, LSSVMGridSearch
from transfer_learner.online import HybridLearner
from transfer_learner.priors import PriorBank
from transfer_learner.standardize import Standardizer

from bench.common import interleaved, quantiles, ratio
from experiments.records import Record, num, pct

PRIOR_OBJECTS: tuple[str, ...] = (
    "red ball", "yellow ball", "rough ball", "orange", "apple", "colorful ball",
    "spongy ball", "pine-apple ball", "string ball", "mirror ball")
NEW_OBJECTS: tuple[str, ...] = (
    "soft sponge", "memory sponge", "toothbrush", "floor brush", "rough star", "soap",
    "spray", "coffee capsule", "paper box", "cream tube", "baby feeder", "metal ruler")
PAPER_TRANSFER_MS = 360.0
GOAL_TRANSFER_MS = 5.0


@dataclass(frozen=True)
class Split:
    """Training and test descriptors with their labels."""

    X: NDArray[np.float64]
    y: NDArray[np.str_]
    X_test: NDArray[np.float64]
    y_test: NDArray[np.str_]


@dataclass(frozen=True)
class Prepared:
    """The data of every learner benchmark, the 10 prior LS-SVMs and the task stream."""

    names: tuple[str, ...]
    prior: Split
    new: Split
    """Raw descriptors (what the façade and the nodes are given)."""
    zprior: Split
    znew: Split
    """Standardised on the prior training set (what the library's learners are given)."""
    bank: PriorBank
    stream: NDArray[np.int64]
    """Rows of the new training set in arrival order: t = 1 (one per class), then t = 2, ..."""
    classes: tuple[str, ...]
    labels: list[str]
    seconds_to_generate: float


def _split(objects: tuple[str, ...], n_train: int, n_test: int, seed: int) -> Split:
    from experiments.datasets import simulated_descriptors

    X, labels, _ = simulated_descriptors(objects, n_train + n_test, seed)
    y = np.asarray(labels, dtype=np.str_)
    train = np.arange(X.shape[0]) % (n_train + n_test) < n_train
    return Split(X[train], y[train], X[~train], y[~train])


def prepare(seed: int = 0) -> Prepared:
    """Simulated descriptors of the paper's 10 prior and 12 new objects, split as in its
    protocol (docs/method.md §7): priors 30 training and 20 test trials each, new objects 10
    and 20; the default descriptor (dimension 30). Standardised on the prior training set,
    the priors trained (LOO grid), the stream drawn; the same seed, the same data."""
    from texture_features.descriptors import DEFAULT_CONFIG, descriptor_names

    t0 = time.perf_counter()
    prior, new = _split(PRIOR_OBJECTS, 30, 20, seed), _split(NEW_OBJECTS, 10, 20, seed + 1)
    seconds = time.perf_counter() - t0
    std = Standardizer.fit(prior.X, labels=[str(v) for v in prior.y],
                           metric=LearnerConfig().metric)
    zprior, znew = (Split(std.transform(s.X), s.y, std.transform(s.X_test), s.y_test)
                    for s in (prior, new))
    classes = tuple(dict.fromkeys(str(v) for v in new.y))
    by_class = [np.flatnonzero(new.y == c) for c in classes]
    rng = np.random.default_rng(seed)
    stream = np.concatenate([rng.permutation([ix[t] for ix in by_class])
                             for t in range(min(len(ix) for ix in by_class))])
    return Prepared(descriptor_names(DEFAULT_CONFIG), prior, new, zprior, znew,
                    PriorBank([LSSVMGridSearch().fit(zprior.X, prior.y).model_]),
                    stream.astype(np.int64), classes, [str(v) for v in new.y], seconds)


def describe(p: Prepared) -> dict[str, Any]:
    """The data's sizes, for the document."""
    return {"seconds_to_generate": p.seconds_to_generate, "descriptor_dim": len(p.names),
            **{f"{part}_{split}": int(a.shape[0])
               for part, s in (("prior", p.prior), ("new", p.new))
               for split, a in (("train", s.X), ("test", s.X_test))}}


def transfer_step(p: Prepared, repeats: int) -> dict[str, Any]:
    """The paper's transfer step (Multi-KT for 12 classes with 10 priors, then t = 2..10).

    Library core (HybridLearner.learn_one, timed by segment) and the façade the node calls
    (TransferLearner.add_sample: standardisation, validation, prediction before update).
    """
    M, Z = len(p.classes), p.znew.X
    facade = TransferLearner(LearnerConfig())
    facade.train_priors(p.prior.X, [str(v) for v in p.prior.y])

    def core() -> dict[str, float]:
        c0, t0 = time.process_time(), time.perf_counter()
        h = HybridLearner(p.bank)
        for i in p.stream[:M]:
            h.learn_one(Z[i], p.labels[i])
        t1 = time.perf_counter()
        h.lambdas()  # Multi-KT now (it would otherwise run inside the next update)
        t2 = time.perf_counter()
        for i in p.stream[M:]:
            h.learn_one(Z[i], p.labels[i])
        h.lambdas()  # the refit of the whole task, which the last samples made due
        t3 = time.perf_counter()
        return {"total": t3 - t0, "first_samples": t1 - t0, "multikt": t2 - t1,
                "updates": t3 - t2, "cpu": time.process_time() - c0}

    def via_facade() -> dict[str, float]:
        t0 = time.perf_counter()
        facade.reset_task("hybrid")
        for i in p.stream:
            facade.add_sample(p.new.X[i], p.labels[i])
        return {"total": time.perf_counter() - t0}

    res = interleaved({"core": core, "facade": via_facade}, repeats)
    seg = {k: 1e3 * float(np.median([s[k] for s in res["core"]])) for k in res["core"][0]}
    lib, fac = (quantiles([s["total"] for s in res[k]], 1e3) for k in ("core", "facade"))
    speedup, paper = ratio(PAPER_TRANSFER_MS, lib["median"]), "vs the paper's 360 ms"
    return {
        "repeats": repeats, "samples": int(p.stream.shape[0]), "priors": p.bank.n_priors,
        "classes": M, "core_segments_median_ms": seg,
        "table": [{"path": "library (HybridLearner.learn_one × 120)", "median": lib["median"],
                   "p10": lib["p10"], "p90": lib["p90"], paper: f"{num(speedup)}×"},
                  {"path": "library, process CPU time", "median": seg["cpu"], "p10": "",
                   "p90": "", paper: ""},
                  {"path": "façade (TransferLearner.add_sample × 120: standardise, predict, "
                   "learn)", "median": fac["median"], "p10": fac["p10"], "p90": fac["p90"],
                   paper: f"{num(ratio(PAPER_TRANSFER_MS, fac['median']))}×"}],
        "records": [Record(
            "Transfer step (Multi-KT, 12 classes, 10 priors, to t = 10)",
            f"≤ {num(GOAL_TRANSFER_MS)} ms",
            f"{num(lib['median'])} ms (library); {num(fac['median'])} ms via add_sample",
            f"paper: {num(PAPER_TRANSFER_MS)} ms (i7-4510U)", f"{num(speedup)}× faster",
            lib["median"] <= GOAL_TRANSFER_MS).row()],
    }


def prior_training(p: Prepared, repeats: int) -> dict[str, Any]:
    """LSSVMGridSearch (LOO and 5-fold) vs KernelRidge in GridSearchCV, same grid and data."""
    from sklearn.kernel_ridge import KernelRidge
    from sklearn.model_selection import GridSearchCV, StratifiedKFold

    Z, y, Zt, yt = p.zprior.X, p.prior.y, p.zprior.X_test, p.prior.y_test
    gammas = (median_heuristic_gamma(Z) * np.asarray(DEFAULT_GAMMA_FACTORS)).tolist()
    cs = list(DEFAULT_CS)
    classes = np.unique(y)
    Y = np.where(y[:, None] == classes[None, :], 1.0, -1.0)
    splits = list(StratifiedKFold(5, shuffle=True, random_state=0).split(Z, y))

    def argmax_accuracy(est: Any, X: NDArray[np.float64], Yv: NDArray[np.float64]) -> float:
        return float(np.mean(np.argmax(est.predict(X), axis=1) == np.argmax(Yv, axis=1)))

    def fit(make: Callable[[], Any], target: NDArray[Any]) -> Callable[[], tuple[float, Any]]:
        def run() -> tuple[float, Any]:
            t0 = time.perf_counter()
            model = make().fit(Z, target)
            return time.perf_counter() - t0, model
        return run

    krr = GridSearchCV(KernelRidge(kernel="rbf"), {"gamma": gammas, "alpha": [1 / c for c in cs]},
                       scoring=argmax_accuracy, cv=splits, n_jobs=1, refit=True)
    contenders = {  # name: (label, fit)
        "lssvm_loo": ("LSSVMGridSearch, exact LOO (default)", fit(lambda: LSSVMGridSearch(
            gammas=gammas, cs=cs, selection="loo"), y)),
        "lssvm_kfold": ("LSSVMGridSearch, stratified 5-fold", fit(lambda: LSSVMGridSearch(
            gammas=gammas, cs=cs, selection="kfold"), y)),
        "sklearn_kernelridge_gridsearchcv": ("KernelRidge in GridSearchCV, same 5 folds",
                                             fit(lambda: krr, Y))}
    times = interleaved({k: run for k, (_, run) in contenders.items()}, repeats)
    out: dict[str, Any] = {"samples": int(Z.shape[0]), "priors": len(classes), "repeats": repeats,
                           "grid": {"cs": cs, "points": len(gammas) * len(cs)}, "table": []}
    peer_s = float(np.median([t for t, _ in times["sklearn_kernelridge_gridsearchcv"]]))
    for name, (label, _) in contenders.items():
        m = times[name][-1][1]
        if name.startswith("lssvm"):
            acc, chosen = float(np.mean(m.predict(Zt) == yt)), (m.gamma_, m.C_, m.score_)
        else:
            acc = float(np.mean(classes[np.argmax(m.predict(Zt), axis=1)] == yt))
            chosen = (m.best_params_["gamma"], 1.0 / m.best_params_["alpha"], m.best_score_)
        x = out[name] = {"seconds": quantiles([t for t, _ in times[name]]), "test_accuracy": acc,
                         "chosen": chosen}
        x["speedup"] = ratio(peer_s, x["seconds"]["median"])
        out["table"].append({"contender": label, "median s": x["seconds"]["median"],
                             "p90 s": x["seconds"]["p90"], "speed": f"{num(x['speedup'])}×",
                             "test accuracy": pct(acc), "selection accuracy": pct(chosen[2]),
                             "γ chosen": chosen[0], "C chosen": chosen[1]})
    a, peer = out["lssvm_loo"], out["sklearn_kernelridge_gridsearchcv"]
    out["records"] = [Record(
        "Prior training + (γ, C) search, 10 priors × 30", "faster, ≥ accuracy",
        f"{num(a['seconds']['median'])} s, test accuracy {pct(a['test_accuracy'])}",
        f"KernelRidge+GridSearchCV {num(peer_s)} s, {pct(peer['test_accuracy'])}",
        f"{num(a['speedup'])}× faster",
        bool(a["speedup"] > 1.0 and a["test_accuracy"] >= peer["test_accuracy"])).row()]
    return out
