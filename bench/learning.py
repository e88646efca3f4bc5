"""Learner benchmarks: the data and stream every contender runs on (`prepare`), the paper's
transfer step, prior training, prior selection with 10 to 100,000 prior models (time,
memory, accuracy vs exhaustive); contenders interleaved so a busy machine slows them alike.
"""

# ruff: noqa: RUF001 -- the records are typeset (multiplication sign, minus, Greek)

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import partial
from typing import Any

import numpy as np
from biotac_driver_sim.objects import new_objects, prior_objects
from numpy.typing import NDArray
from transfer_learner.kernels import median_heuristic_gamma
from transfer_learner.learner import LearnerConfig, TransferLearner
from transfer_learner.lssvm import LSSVMGridSearch, LSSVMModel
from transfer_learner.online import HybridLearner
from transfer_learner.priors import PriorBank
from transfer_learner.results import PreparedPriors

from bench.common import contest, ratio, rss_mb, timed
from experiments.datasets import simulated_set
from experiments.protocol import Protocol, draw_split
from experiments.records import Record, num, pct
from transfer_learner import lssvm

PAPER_TRANSFER_MS = 360.0
GOAL_TRANSFER_MS = 5.0
SIZES: tuple[int, ...] = (10, 100, 1_000, 10_000, 100_000)
GOAL_SECONDS_100K = 1.0
EXHAUSTIVE_BUDGET_S = 20.0
"""Exhaustive selection at a size is skipped once the previous size took longer than this."""


@dataclass(frozen=True)
class TrainTest:
    """Training and test descriptors with their labels."""

    X: NDArray[np.float64]
    y: NDArray[np.str_]
    X_test: NDArray[np.float64]
    y_test: NDArray[np.str_]


@dataclass(frozen=True)
class Prepared:
    """The data of every learner benchmark: raw descriptors (what the façade and the nodes
    are given), standardised ones (``znew``, what the library's learners are given), the 10
    prior LS-SVMs as the façade prepared them; the new training set in arrival order."""

    names: tuple[str, ...]
    prior: TrainTest
    new: TrainTest
    znew: TrainTest
    priors: PreparedPriors
    bank: PriorBank
    classes: tuple[str, ...]
    labels: list[str]
    seconds_to_generate: float


def prepare(seed: int = 0) -> Prepared:
    """The paper's protocol (docs/method.md §7) on simulated descriptors of its 10 prior and
    12 new objects, drawn as the experiments draw it (`experiments.protocol`), the priors
    trained by the façade; the new training set is in arrival order (t = 1, one per class,
    then t = 2, ...); the same seed, the same data."""
    protocol, priors, new = Protocol(), prior_objects(), new_objects()
    seconds, data = timed(lambda: simulated_set(priors + new, protocol.pool_size, seed))
    split = draw_split(data, priors, new, protocol, np.random.default_rng(seed))
    trained = TransferLearner(LearnerConfig()).prepare_priors(
        data.X[split.prior_train], list(split.prior_train_labels), names=data.names)
    rows, labels = zip(*(row for at_t in split.rounds for row in at_t), strict=True)

    def part(train: Any, train_labels: Any, test: Any, test_labels: Any) -> TrainTest:
        return TrainTest(data.X[np.asarray(train)], np.asarray(train_labels, np.str_),
                         data.X[test], np.asarray(test_labels, np.str_))

    prior = part(split.prior_train, split.prior_train_labels, split.prior_test,
                 split.prior_test_labels)
    new_set = part(rows, labels, split.new_test, split.new_test_labels)
    z = trained.standardizer.transform
    znew = TrainTest(z(new_set.X), new_set.y, z(new_set.X_test), new_set.y_test)
    return Prepared(data.names, prior, new_set, znew, trained,
                    PriorBank([trained.model]), split.new, list(labels), seconds)


def describe(p: Prepared) -> dict[str, Any]:
    """The data's sizes, for the document."""
    return {"seconds_to_generate": p.seconds_to_generate, "descriptor_dim": len(p.names),
            **{f"{part}_{split}": len(y) for part, s in (("prior", p.prior), ("new", p.new))
               for split, y in (("train", s.y), ("test", s.y_test))}}


def transfer_step(p: Prepared, repeats: int) -> dict[str, Any]:
    """The paper's transfer step (Multi-KT for 12 classes with 10 priors, then t = 2..10):
    the library (HybridLearner.learn_one, timed by segment) and the façade the node calls
    (TransferLearner.add_sample: standardisation, validation, prediction before update)."""
    M, Z = len(p.classes), p.znew.X
    facade = TransferLearner(LearnerConfig())
    facade.commit_priors(p.priors)

    def core() -> dict[str, float]:
        c0, t0 = time.process_time(), time.perf_counter()
        h = HybridLearner(p.bank)
        for i in range(M):
            h.learn_one(Z[i], p.labels[i])
        t1 = time.perf_counter()
        h.lambdas()  # Multi-KT now (it would otherwise run inside the next update)
        t2 = time.perf_counter()
        for i in range(M, len(p.labels)):
            h.learn_one(Z[i], p.labels[i])
        h.lambdas()  # the refit of the whole task, which the last samples made due
        t3 = time.perf_counter()
        return {"total": t3 - t0, "first_samples": t1 - t0, "multikt": t2 - t1,
                "updates": t3 - t2, "cpu": time.process_time() - c0}

    def via_facade() -> dict[str, float]:
        facade.reset_task("hybrid")
        return {"total": timed(lambda: [facade.add_sample(p.new.X[i], p.labels[i])
                                        for i in range(len(p.labels))])[0]}

    res, q = contest({"core": core, "facade": via_facade}, repeats, 1e3, lambda r: r["total"])
    seg = {k: 1e3 * float(np.median([s[k] for s in res["core"]])) for k in res["core"][0]}
    lib, fac = q["core"], q["facade"]
    speedup = ratio(PAPER_TRANSFER_MS, lib["median"])
    rows = [("library (HybridLearner.learn_one × 120)", lib),
            ("library, process CPU time", {"median": seg["cpu"]}),
            ("façade (TransferLearner.add_sample × 120: standardise, predict, learn)", fac)]
    return {
        "repeats": repeats, "samples": len(p.labels), "priors": p.bank.n_priors,
        "classes": M, "core_segments_median_ms": seg,
        "table": [{"path": path, "median": x["median"], "p10": x.get("p10", ""),
                   "p90": x.get("p90", ""), "vs the paper's 360 ms":
                   f"{num(ratio(PAPER_TRANSFER_MS, x['median']))}×" if "p10" in x else ""}
                  for path, x in rows],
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

    Z, Zt = (p.priors.standardizer.transform(x) for x in (p.prior.X, p.prior.X_test))
    y, yt = p.prior.y, p.prior.y_test
    gammas = (median_heuristic_gamma(Z) * np.asarray(lssvm.DEFAULT_GAMMA_FACTORS)).tolist()
    cs = list(lssvm.DEFAULT_CS)
    classes = np.unique(y)
    Y = np.where(y[:, None] == classes[None, :], 1.0, -1.0)
    splits = list(StratifiedKFold(5, shuffle=True, random_state=0).split(Z, y))

    def argmax_accuracy(est: Any, X: NDArray[np.float64], Yv: NDArray[np.float64]) -> float:
        return float(np.mean(np.argmax(est.predict(X), axis=1) == np.argmax(Yv, axis=1)))

    krr = GridSearchCV(KernelRidge(kernel="rbf"), {"gamma": gammas, "alpha": [1 / c for c in cs]},
                       scoring=argmax_accuracy, cv=splits, n_jobs=1, refit=True)
    contenders: dict[str, tuple[str, Callable[[], Any]]] = {  # name: (label, the timed fit)
        "lssvm_loo": ("LSSVMGridSearch, exact LOO (default)", lambda: LSSVMGridSearch(
            gammas=gammas, cs=cs, selection="loo").fit(Z, y)),
        "lssvm_kfold": ("LSSVMGridSearch, stratified 5-fold", lambda: LSSVMGridSearch(
            gammas=gammas, cs=cs, selection="kfold").fit(Z, y)),
        "sklearn_kernelridge_gridsearchcv": ("KernelRidge in GridSearchCV, same 5 folds",
                                             lambda: krr.fit(Z, Y))}
    times, q = contest({k: partial(timed, fit) for k, (_, fit) in contenders.items()}, repeats,
                       values=lambda r: r[0])
    peer, rows, acc = "sklearn_kernelridge_gridsearchcv", [], {}
    for name, (label, _) in contenders.items():
        m = times[name][-1][1]
        if name.startswith("lssvm"):
            predicted, chosen = m.predict(Zt), (m.gamma_, m.C_, m.score_)
        else:
            predicted = classes[np.argmax(m.predict(Zt), axis=1)]
            chosen = (m.best_params_["gamma"], 1.0 / m.best_params_["alpha"], m.best_score_)
        acc[name] = float(np.mean(predicted == yt))
        rows.append({"contender": label, "median s": q[name]["median"], "p90 s": q[name]["p90"],
                     "speed": f"{num(ratio(q[peer]['median'], q[name]['median']))}×",
                     "test accuracy": pct(acc[name]), "selection accuracy": pct(chosen[2]),
                     "γ chosen": chosen[0], "C chosen": chosen[1]})
    mine, theirs = q["lssvm_loo"]["median"], q[peer]["median"]
    return {"samples": int(Z.shape[0]), "priors": len(classes), "repeats": repeats,
            "grid": {"cs": cs, "points": len(gammas) * len(cs)}, "table": rows, "records": [Record(
                "Prior training + (γ, C) search, 10 priors × 30", "faster, ≥ accuracy",
                f"{num(mine)} s, test accuracy {pct(acc['lssvm_loo'])}",
                f"KernelRidge+GridSearchCV {num(theirs)} s, {pct(acc[peer])}",
                f"{num(ratio(theirs, mine))}× faster",
                mine < theirs and acc["lssvm_loo"] >= acc[peer]).row()]}


def synthesise(p: Prepared, n_priors: int, seed: int = 0, block: int = 10_000) -> LSSVMModel:
    """One LS-SVM group of ``n_priors`` priors: the 10 real ones, then random label problems
    on the same support, kernel and C (so one eigendecomposition solves them all), each with
    its exact LOO AUC so the library's reliability filter applies as to trained priors.
    """
    real = p.bank.groups[0]
    classes = np.unique(p.prior.y)
    onehot = p.prior.y[:, None] == classes[None, :]
    rng = np.random.default_rng(seed)
    system = lssvm.EigenSystem(real.kernel(real.support))
    n, K = real.support.shape[0], n_priors
    alpha, bias, auc, z = np.empty((n, K)), np.empty(K), np.empty(K), np.empty(K)
    names = [str(c) for c in classes][:K]
    for start in range(0, K, block):
        m = min(block, K - start)
        Y = np.empty((n, m))
        for j, g in enumerate(range(start, start + m)):
            if g < len(classes):
                Y[:, j] = np.where(onehot[:, g], 1.0, -1.0)
                continue
            members = rng.choice(len(classes), size=int(rng.integers(1, 4)), replace=False)
            Y[:, j] = np.where(onehot[:, members].any(axis=1), 1.0, -1.0)
            Y[rng.random(n) < rng.uniform(0.0, 0.3), j] *= -1.0
            names.append(f"synthetic-{g:06d}")
        sl = slice(start, start + m)
        alpha[:, sl], bias[sl], h = system.solve(real.C, Y)
        auc[sl], z[sl] = lssvm.loo_auc(lssvm.loo_outputs(Y, alpha[:, sl], h), Y)
    return LSSVMModel(real.kernel, real.C, real.support, alpha, bias, tuple(names), auc, z)


def prior_scale(p: Prepared, timing_repeats: int, task_draws: int,
                sizes: tuple[int, ...] = SIZES) -> dict[str, Any]:
    """Selection (the shipped hybrid's Multi-KT on the first sample of each new class) time
    and memory per bank size; accuracy at t = 1, top-k vs exhaustive, over ``task_draws``
    choices of those samples."""
    rss0, (synth_s, big), rss_big = rss_mb(), timed(lambda: synthesise(p, max(sizes))), rss_mb()
    rng, y, base = np.random.default_rng(1), p.new.y, LearnerConfig().hybrid
    streams = [rng.permutation([int(rng.choice(np.flatnonzero(y == c))) for c in p.classes])
               for _ in range(task_draws)]

    def select(bank: PriorBank, stream: NDArray[np.int64], top_k: int | None
               ) -> tuple[float, float]:
        """(seconds, test accuracy right after) of the selection on ``stream``."""
        t0 = time.perf_counter()
        h = HybridLearner(bank, replace(base, multikt=replace(base.multikt, top_k=top_k)))
        for i in stream:
            h.learn_one(p.znew.X[i], p.labels[i])
        h.lambdas()
        return time.perf_counter() - t0, float(np.mean(np.asarray(h.predict(p.znew.X_test))
                                                       == p.new.y_test))

    rows: list[dict[str, Any]] = []
    gaps: list[float] = []
    exhaustive_ms = 0.0
    for k in sizes:
        g = LSSVMModel(  # the first k priors of the big group (array views, no copies)
            big.kernel, big.C, big.support, big.alpha[:, :k], big.bias[:k], big.classes[:k],
            None if big.loo_auc is None else big.loo_auc[:k],
            None if big.loo_auc_z is None else big.loo_auc_z[:k])
        bank = PriorBank([g])
        ok = bank.eligible(base.multikt.min_prior_auc, base.multikt.min_prior_z)
        floor, times = [], []
        for _ in range(timing_repeats):
            floor.append(timed(partial(bank.decision_function, p.znew.X[streams[0]]))[0])
            times.append(select(bank, streams[0], 50)[0])
        select_ms, floor_ms = 1e3 * float(np.median(times)), 1e3 * float(np.median(floor))
        top = float(np.mean([select(bank, s, 50)[1] for s in streams]))
        full: float | None = None  # exhaustive, while the last size run took less than the budget
        if exhaustive_ms < 1e3 * EXHAUSTIVE_BUDGET_S:
            seconds, accuracies = zip(*[select(bank, s, None) for s in streams], strict=True)
            exhaustive_ms, full = 1e3 * float(np.median(seconds)), float(np.mean(accuracies))
            gaps.append(top - full)
        bank_mb = (g.alpha.nbytes + g.support.nbytes + g.bias.nbytes) / 2**20
        rows.append({"priors": f"{k:,}", "eligible": f"{k if ok is None else int(ok.sum()):,}",
                     "bank MB": bank_mb, "select ms (top-50)": select_ms,
                     "floor: evaluate all ms": floor_ms,
                     "over floor": f"{num(ratio(select_ms, floor_ms))}×",
                     "exhaustive ms": "not run" if full is None else exhaustive_ms,
                     "accuracy top-50": pct(top), "accuracy exhaustive": pct(full)})
    k = sizes[-1]
    return {
        "synthesis_s": synth_s, "rss_mb_before": rss0, "rss_mb_with_100k_bank": rss_big,
        "task_draws": task_draws, "timing_repeats": timing_repeats, "largest_bank_mb": bank_mb,
        "table": rows, "records": [Record(
            f"Prior selection, {k:,} priors", f"< {num(GOAL_SECONDS_100K)} s, no accuracy loss",
            f"{num(select_ms)} ms; accuracy − exhaustive ≥ {pct(min(gaps, default=None))} at "
            "every size", f"evaluating all priors once: {num(floor_ms)} ms",
            f"{num(ratio(select_ms, floor_ms))}× the floor", k >= 100_000
            and select_ms < 1e3 * GOAL_SECONDS_100K and min(gaps, default=0.0) >= 0.0).row()],
    }
