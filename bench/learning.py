"""Learner benchmarks: the shared data and stream, the paper's transfer step, prior training.

Every contender runs on the same standardised simulated descriptors (`load`) and the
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

from bench.common import interleaved, profile, quantiles, ratio
from experiments.records import Record, num, pct

PRIOR_OBJECTS: tuple[str, ...] = (
    "red ball", "yellow ball", "rough ball", "orange", "apple", "colorful ball",
    "spongy ball", "pine-apple ball", "string ball", "mirror ball")
NEW_OBJECTS: tuple[str, ...] = (
    "soft sponge", "memory sponge", "toothbrush", "floor brush", "rough star", "soap",
    "spray", "coffee capsule", "paper box", "cream tube", "baby feeder", "metal ruler")


@dataclass(frozen=True)
class TrainTest:
    """Training and test descriptors with their labels."""

    X_train: NDArray[np.float64]
    y_train: NDArray[np.str_]
    X_test: NDArray[np.float64]
    y_test: NDArray[np.str_]


@dataclass(frozen=True)
class BenchData:
    """Prior and new-task splits (raw descriptors, not standardised)."""

    prior: TrainTest
    new: TrainTest
    names: tuple[str, ...]
    seconds_to_generate: float


def _split(objects: tuple[str, ...], n_train: int, n_test: int, seed: int) -> TrainTest:
    from experiments.datasets import simulated_descriptors

    X, labels, _ = simulated_descriptors(objects, n_train + n_test, seed)
    y = np.asarray(labels, dtype=np.str_)
    train = np.arange(X.shape[0]) % (n_train + n_test) < n_train
    return TrainTest(X[train], y[train], X[~train], y[~train])


def load(seed: int = 0) -> BenchData:
    """Simulated descriptors of the paper's 10 prior and 12 new objects, split as in its
    protocol (docs/method.md §7): priors 30 training and 20 test trials each, new objects 10
    and 20; the default descriptor (dimension 30); the same seed, the same data."""
    from texture_features.descriptors import DEFAULT_CONFIG, descriptor_names

    t0 = time.perf_counter()
    return BenchData(_split(PRIOR_OBJECTS, 30, 20, seed), _split(NEW_OBJECTS, 10, 20, seed + 1),
                     descriptor_names(DEFAULT_CONFIG), time.perf_counter() - t0)


PAPER_TRANSFER_MS = 360.0
GOAL_TRANSFER_MS = 5.0


@dataclass(frozen=True)
class Prepared:
    """Standardised data, the 10 prior LS-SVMs and the task stream (t = 1..10)."""

    data: BenchData
    bank: PriorBank
    Zp: NDArray[np.float64]
    Zp_test: NDArray[np.float64]
    stream: NDArray[np.int64]
    """Row indices into Zn in arrival order: t = 1 (one per class), then t = 2, ..."""
    Zn: NDArray[np.float64]
    Zn_test: NDArray[np.float64]
    classes: tuple[str, ...]
    labels: list[str]
    """The new training labels as str (what the learners are given)."""


def prepare(data: BenchData, seed: int = 0) -> Prepared:
    """Standardise on the prior training set, train the priors (LOO grid), build the stream."""
    std = Standardizer.fit(data.prior.X_train, labels=[str(v) for v in data.prior.y_train],
                           metric=LearnerConfig().metric)
    Zp = std.transform(data.prior.X_train)
    y = data.new.y_train
    classes = tuple(dict.fromkeys(str(v) for v in y))
    by_class = [np.flatnonzero(y == c) for c in classes]
    rng = np.random.default_rng(seed)
    stream = np.concatenate([rng.permutation([ix[t] for ix in by_class])
                             for t in range(min(len(ix) for ix in by_class))])
    return Prepared(data, PriorBank([LSSVMGridSearch().fit(Zp, data.prior.y_train).model_]),
                    Zp, std.transform(data.prior.X_test), stream.astype(np.int64),
                    std.transform(data.new.X_train), std.transform(data.new.X_test), classes,
                    [str(v) for v in y])


def describe(data: BenchData) -> dict[str, Any]:
    """The data's sizes, for the document."""
    return {"seconds_to_generate": data.seconds_to_generate, "descriptor_dim": len(data.names),
            **{f"{part}_{split}": int(getattr(getattr(data, part), f"X_{split}").shape[0])
               for part in ("prior", "new") for split in ("train", "test")}}


def make_sgd() -> Any:
    """scikit-learn's online linear classifier in its passive-aggressive form (the peer)."""
    from sklearn.linear_model import SGDClassifier

    return SGDClassifier(loss="hinge", penalty=None, learning_rate="pa1", eta0=1.0)


def _transfer_once(p: Prepared) -> dict[str, float]:
    """One transfer step: 12 first samples, Multi-KT, updates to t = 10; segment times (s)."""
    M = len(p.classes)
    c0, t0 = time.process_time(), time.perf_counter()
    h = HybridLearner(p.bank)
    for i in p.stream[:M]:
        h.learn_one(p.Zn[i], p.labels[i])
    t1 = time.perf_counter()
    h.lambdas()  # Multi-KT now (it would otherwise run inside the next update)
    t2 = time.perf_counter()
    for i in p.stream[M:]:
        h.learn_one(p.Zn[i], p.labels[i])
    h.lambdas()  # the refit of the whole task, which the last samples made due
    t3 = time.perf_counter()
    return {"total": t3 - t0, "first_samples": t1 - t0, "multikt": t2 - t1, "updates": t3 - t2,
            "cpu": time.process_time() - c0}


def transfer_step(p: Prepared, repeats: int) -> dict[str, Any]:
    """The paper's transfer step (Multi-KT for 12 classes with 10 priors, then t = 2..10).

    Library core (HybridLearner.learn_one) and the façade the node calls
    (TransferLearner.add_sample: standardisation, validation, prediction before update).
    """
    facade = TransferLearner(LearnerConfig())
    facade.train_priors(p.data.prior.X_train, [str(v) for v in p.data.prior.y_train])

    def via_facade() -> dict[str, float]:
        t0 = time.perf_counter()
        facade.reset_task("hybrid")
        for i in p.stream:
            facade.add_sample(p.data.new.X_train[i], p.labels[i])
        return {"total": time.perf_counter() - t0}

    res = interleaved({"core": lambda: _transfer_once(p), "facade": via_facade}, repeats)
    seg = {k: 1e3 * float(np.median([s[k] for s in res["core"]])) for k in res["core"][0]}
    lib, fac = (quantiles([s["total"] for s in res[k]], 1e3) for k in ("core", "facade"))
    speedup = ratio(PAPER_TRANSFER_MS, lib["median"])
    paper = f"vs the paper's {num(PAPER_TRANSFER_MS)} ms"
    return {
        "repeats": repeats, "samples": int(p.stream.shape[0]), "priors": p.bank.n_priors,
        "classes": len(p.classes), "core_segments_median_ms": seg,
        "table": [{"path": "library (HybridLearner.learn_one × 120)", "median": lib["median"],
                   "p10": lib["p10"], "p90": lib["p90"], paper: f"{num(speedup)}×"},
                  {"path": "library, process CPU time", "median": seg["cpu"], "p10": "",
                   "p90": "", paper: ""},
                  {"path": "façade (TransferLearner.add_sample × 120: standardise, predict, "
                   "learn)", "median": fac["median"], "p10": fac["p10"], "p90": fac["p90"],
                   paper: f"{num(ratio(PAPER_TRANSFER_MS, fac['median']))}×"}],
        "profile": profile(lambda: _transfer_once(p), 20, 12),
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

    Z, y, Zt, yt = p.Zp, p.data.prior.y_train, p.Zp_test, p.data.prior.y_test
    gammas = (median_heuristic_gamma(Z) * np.asarray(DEFAULT_GAMMA_FACTORS)).tolist()
    cs = np.asarray(DEFAULT_CS)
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

    def krr() -> Any:
        grid = {"gamma": gammas, "alpha": (1 / cs).tolist()}
        return GridSearchCV(KernelRidge(kernel="rbf"), grid, scoring=argmax_accuracy, cv=splits,
                            n_jobs=1, refit=True)

    labels = {"lssvm_loo": "LSSVMGridSearch, exact LOO (default)",
              "lssvm_kfold": "LSSVMGridSearch, stratified 5-fold",
              "sklearn_kernelridge_gridsearchcv": "KernelRidge in GridSearchCV, same 5 folds"}
    def lssvm(selection: Any) -> Callable[[], Any]:
        return lambda: LSSVMGridSearch(gammas=gammas, cs=cs.tolist(), selection=selection)

    times = interleaved({"lssvm_loo": fit(lssvm("loo"), y), "lssvm_kfold": fit(lssvm("kfold"), y),
                         "sklearn_kernelridge_gridsearchcv": fit(krr, Y)}, repeats)
    out: dict[str, Any] = {"samples": int(Z.shape[0]), "priors": len(classes), "repeats": repeats,
                           "grid": {"cs": cs.tolist(), "points": len(gammas) * cs.size}}
    for name, values in times.items():
        m = values[-1][1]
        if name.startswith("lssvm"):
            acc, chosen = float(np.mean(m.predict(Zt) == yt)), (m.gamma_, m.C_, m.score_)
        else:
            acc = float(np.mean(classes[np.argmax(m.predict(Zt), axis=1)] == yt))
            chosen = (m.best_params_["gamma"], 1.0 / m.best_params_["alpha"], m.best_score_)
        out[name] = {"seconds": quantiles([t for t, _ in values]), "test_accuracy": acc,
                     "chosen": chosen}
    peer = out["sklearn_kernelridge_gridsearchcv"]
    for x in (out[name] for name in labels):
        x["speedup"] = ratio(peer["seconds"]["median"], x["seconds"]["median"])
    out["table"] = [{"contender": label, "median s": x["seconds"]["median"],
                     "p90 s": x["seconds"]["p90"], "speed": f"{num(x['speedup'])}×",
                     "test accuracy": pct(x["test_accuracy"]),
                     "selection accuracy": pct(x["chosen"][2]), "γ chosen": x["chosen"][0],
                     "C chosen": x["chosen"][1]} for name, label in labels.items()
                    for x in [out[name]]]
    a = out["lssvm_loo"]
    out["records"] = [Record(
        "Prior training + (γ, C) search, 10 priors × 30", "faster, ≥ accuracy",
        f"{num(a['seconds']['median'])} s, test accuracy {pct(a['test_accuracy'])}",
        f"KernelRidge+GridSearchCV {num(peer['seconds']['median'])} s, "
        f"{pct(peer['test_accuracy'])}", f"{num(a['speedup'])}× faster",
        bool(a["speedup"] > 1.0 and a["test_accuracy"] >= peer["test_accuracy"])).row()]
    return out
