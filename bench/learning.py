"""Learner benchmarks: the shared data and stream, the paper's transfer step, prior training.

Every contender runs on the same standardised simulated descriptors (bench.data) and
the same sample stream, and contenders are interleaved repetition by repetition so a
busy machine slows them alike.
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
from bench.data import BenchData
from experiments.records import Record, num, pct

PAPER_TRANSFER_MS = 360.0
GOAL_TRANSFER_MS = 5.0


@dataclass(frozen=True)
class Prepared:
    """Standardised data, the 10 prior LS-SVMs and the task stream (t = 1..10)."""

    data: BenchData
    standardizer: Standardizer
    Zp: NDArray[np.float64]
    Zp_test: NDArray[np.float64]
    Zn: NDArray[np.float64]
    Zn_test: NDArray[np.float64]
    bank: PriorBank
    stream: NDArray[np.int64]
    """Row indices into Zn in arrival order: t = 1 (one per class), then t = 2, ..."""
    classes: tuple[str, ...]


def prepare(data: BenchData, seed: int = 0) -> Prepared:
    """Standardise on the prior training set, train the priors (LOO grid), build the stream."""
    std = Standardizer.fit(data.prior.X_train, labels=[str(v) for v in data.prior.y_train],
                           metric=LearnerConfig().metric)
    Zp = std.transform(data.prior.X_train)
    search = LSSVMGridSearch().fit(Zp, data.prior.y_train)
    bank = PriorBank([search.model_])
    y = data.new.y_train
    classes = tuple(dict.fromkeys(str(v) for v in y))
    by_class = [np.flatnonzero(y == c) for c in classes]
    rng = np.random.default_rng(seed)
    n_t = min(len(ix) for ix in by_class)
    stream = np.concatenate([rng.permutation([ix[t] for ix in by_class]) for t in range(n_t)])
    return Prepared(data, std, Zp, std.transform(data.prior.X_test),
                    std.transform(data.new.X_train), std.transform(data.new.X_test), bank,
                    stream.astype(np.int64), classes)


def describe(data: BenchData) -> dict[str, Any]:
    """The data's sizes, for the document."""
    return {"seconds_to_generate": data.seconds_to_generate, "descriptor_dim": len(data.names),
            **{f"{part}_{split}": int(getattr(getattr(data, part), f"X_{split}").shape[0])
               for part in ("prior", "new") for split in ("train", "test")}}


def make_sgd() -> Any:
    from sklearn.linear_model import SGDClassifier

    return SGDClassifier(loss="hinge", penalty=None, learning_rate="pa1", eta0=1.0)


# -- the paper's transfer step ------------------------------------------------------------
def _transfer_once(p: Prepared, labels: list[str]) -> dict[str, float]:
    """One transfer step: 12 first samples, Multi-KT, updates to t = 10; segment times (s)."""
    M = len(p.classes)
    c0 = time.process_time()
    t0 = time.perf_counter()
    h = HybridLearner(p.bank)
    for i in p.stream[:M]:
        h.learn_one(p.Zn[i], labels[i])
    t1 = time.perf_counter()
    h.lambdas()  # Multi-KT now (it would otherwise run inside the next update)
    t2 = time.perf_counter()
    for i in p.stream[M:]:
        h.learn_one(p.Zn[i], labels[i])
    h.lambdas()  # the refit of the whole task, which the last samples made due
    t3 = time.perf_counter()
    return {"total": t3 - t0, "first_samples": t1 - t0, "multikt": t2 - t1, "updates": t3 - t2,
            "cpu": time.process_time() - c0}


def transfer_step(p: Prepared, repeats: int) -> dict[str, Any]:
    """The paper's transfer step (Multi-KT for 12 classes with 10 priors, then t = 2..10).

    Library core (HybridLearner.learn_one) and the façade the node calls
    (TransferLearner.add_sample: standardisation, validation, prediction before update).
    """
    labels = [str(v) for v in p.data.new.y_train]
    raw = p.data.new.X_train
    facade = TransferLearner(LearnerConfig())
    facade.train_priors(p.data.prior.X_train, [str(v) for v in p.data.prior.y_train])

    def core() -> float:
        seg = _transfer_once(p, labels)
        segments.append(seg)
        return seg["total"]

    def via_facade() -> float:
        t0 = time.perf_counter()
        facade.reset_task("hybrid")
        for i in p.stream:
            facade.add_sample(raw[i], labels[i])
        return time.perf_counter() - t0

    segments: list[dict[str, float]] = []
    core()
    via_facade()
    segments.clear()
    res = interleaved({"core": core, "facade": via_facade}, repeats)
    seg = {k: 1e3 * float(np.median([s[k] for s in segments])) for k in segments[0]}
    lib, fac = (quantiles([1e3 * v for v in res[k]]) for k in ("core", "facade"))
    speedup = ratio(PAPER_TRANSFER_MS, lib["median"])
    paper = f"vs the paper's {num(PAPER_TRANSFER_MS)} ms"
    return {
        "repeats": repeats, "samples": int(p.stream.shape[0]), "priors": p.bank.n_priors,
        "classes": len(p.classes), "core_ms": lib, "core_segments_median_ms": seg,
        "facade_add_sample_ms": fac,
        "table": [{"path": "library (HybridLearner.learn_one × 120)", "median": lib["median"],
                   "p10": lib["p10"], "p90": lib["p90"], paper: f"{num(speedup)}×"},
                  {"path": "library, process CPU time", "median": seg["cpu"], "p10": "",
                   "p90": "", paper: ""},
                  {"path": "façade (TransferLearner.add_sample × 120: standardise, predict, "
                   "learn)", "median": fac["median"], "p10": fac["p10"], "p90": fac["p90"],
                   paper: f"{num(ratio(PAPER_TRANSFER_MS, fac['median']))}×"}],
        "profile": profile(lambda: _transfer_once(p, labels), 20, 12),
        "records": [Record(
            "Transfer step (Multi-KT, 12 classes, 10 priors, to t = 10)",
            f"≤ {num(GOAL_TRANSFER_MS)} ms",
            f"{num(lib['median'])} ms (library); {num(fac['median'])} ms via add_sample",
            f"paper: {num(PAPER_TRANSFER_MS)} ms (i7-4510U)", f"{num(speedup)}× faster",
            lib["median"] <= GOAL_TRANSFER_MS).row()],
    }


# -- prior training ------------------------------------------------------------------------
def prior_training(p: Prepared, repeats: int) -> dict[str, Any]:
    """LSSVMGridSearch (LOO and 5-fold) vs KernelRidge in GridSearchCV, same grid and data."""
    from sklearn.kernel_ridge import KernelRidge
    from sklearn.model_selection import GridSearchCV, StratifiedKFold

    Z, y = p.Zp, p.data.prior.y_train
    Zt, yt = p.Zp_test, p.data.prior.y_test
    gammas = median_heuristic_gamma(Z) * np.asarray(DEFAULT_GAMMA_FACTORS)
    cs = np.asarray(DEFAULT_CS)
    classes = np.unique(y)
    Y = np.where(y[:, None] == classes[None, :], 1.0, -1.0)
    splits = list(StratifiedKFold(5, shuffle=True, random_state=0).split(Z, y))

    def argmax_accuracy(est: Any, X: NDArray[np.float64], Yv: NDArray[np.float64]) -> float:
        return float(np.mean(np.argmax(est.predict(X), axis=1) == np.argmax(Yv, axis=1)))

    fitted: dict[str, Any] = {}

    def lssvm(selection: str) -> Callable[[], float]:
        def run() -> float:
            t0 = time.perf_counter()
            m = LSSVMGridSearch(gammas=gammas.tolist(), cs=cs.tolist(),
                                selection=selection).fit(Z, y)  # type: ignore[arg-type]
            dt = time.perf_counter() - t0
            fitted["lssvm_" + selection] = m
            return dt
        return run

    def krr() -> float:
        t0 = time.perf_counter()
        gs = GridSearchCV(KernelRidge(kernel="rbf"),
                          {"gamma": gammas.tolist(), "alpha": (1.0 / cs).tolist()},
                          scoring=argmax_accuracy, cv=splits, n_jobs=1, refit=True).fit(Z, Y)
        dt = time.perf_counter() - t0
        fitted["sklearn_kernelridge_gridsearchcv"] = gs
        return dt

    runs = {"lssvm_loo": lssvm("loo"), "lssvm_kfold": lssvm("kfold"),
            "sklearn_kernelridge_gridsearchcv": krr}
    for run in runs.values():
        run()
    times = interleaved(runs, repeats)
    out: dict[str, Any] = {"samples": int(Z.shape[0]), "priors": len(classes),
                           "grid": {"gammas": gammas.tolist(), "cs": cs.tolist(),
                                    "points": int(gammas.size * cs.size)},
                           "repeats": repeats}
    for name, values in times.items():
        m = fitted[name]
        if name.startswith("lssvm"):
            acc = float(np.mean(m.predict(Zt) == yt))
            chosen = {"gamma": m.gamma_, "C": m.C_, "selection_accuracy": m.score_}
        else:
            acc = float(np.mean(classes[np.argmax(m.predict(Zt), axis=1)] == yt))
            chosen = {"gamma": m.best_params_["gamma"], "C": 1.0 / m.best_params_["alpha"],
                      "selection_accuracy": float(m.best_score_)}
        out[name] = {"seconds": quantiles(values), "test_accuracy": acc, "chosen": chosen}
    peer = out["sklearn_kernelridge_gridsearchcv"]
    labels = {"lssvm_loo": "LSSVMGridSearch, exact LOO (default)",
              "lssvm_kfold": "LSSVMGridSearch, stratified 5-fold",
              "sklearn_kernelridge_gridsearchcv": "KernelRidge in GridSearchCV, same 5 folds"}
    for x in (out[name] for name in labels):
        x["speedup_vs_sklearn"] = ratio(peer["seconds"]["median"], x["seconds"]["median"])
        x["goal_met"] = bool(x["speedup_vs_sklearn"] > 1.0
                             and x["test_accuracy"] >= peer["test_accuracy"])
    out["table"] = [{"contender": label, "median s": x["seconds"]["median"],
                     "p90 s": x["seconds"]["p90"], "speed": f"{num(x['speedup_vs_sklearn'])}×",
                     "test accuracy": pct(x["test_accuracy"]),
                     "selection accuracy": pct(x["chosen"]["selection_accuracy"]),
                     "γ chosen": x["chosen"]["gamma"], "C chosen": x["chosen"]["C"]}
                    for name, label in labels.items() for x in [out[name]]]
    a = out["lssvm_loo"]
    out["records"] = [Record(
        "Prior training + (γ, C) search, 10 priors × 30", "faster, ≥ accuracy",
        f"{num(a['seconds']['median'])} s, test accuracy {pct(a['test_accuracy'])}",
        f"KernelRidge+GridSearchCV {num(peer['seconds']['median'])} s, "
        f"{pct(peer['test_accuracy'])}", f"{num(a['speedup_vs_sklearn'])}× faster",
        a["goal_met"]).row()]
    return out
