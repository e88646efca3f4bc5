"""Learner benchmarks: the shared data and stream, the paper's transfer step, prior training.

Every contender runs on the same standardised simulated descriptors (bench.data) and
the same sample stream, and contenders are interleaved repetition by repetition so a
busy machine slows them alike.
"""



from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray
from transfer_learner.kernels import median_heuristic_gamma
from transfer_learner.learner import LearnerConfig, TransferLearner
from transfer_learner.lssvm import DEFAULT_CS, DEFAULT_GAMMA_FACTORS, LSSVMGridSearch
from transfer_learner.online import HybridLearner
from transfer_learner.priors import PriorBank
from transfer_learner.standardize import Standardizer

from bench.common import interleaved, profile, quantiles, ratio, time_calls
from bench.data import BenchData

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
    med = {k: 1e3 * float(np.median([s[k] for s in segments])) for k in segments[0]}
    total = 1e3 * float(np.median(res["core"]))
    facade_ms = 1e3 * float(np.median(res["facade"]))
    return {
        "repeats": repeats,
        "samples": int(p.stream.shape[0]),
        "priors": p.bank.n_priors,
        "classes": len(p.classes),
        "core_ms": quantiles([1e3 * v for v in res["core"]]),
        "core_segments_median_ms": med,
        "facade_add_sample_ms": quantiles([1e3 * v for v in res["facade"]]),
        "paper_ms": PAPER_TRANSFER_MS,
        "speedup_vs_paper": ratio(PAPER_TRANSFER_MS, total),
        "facade_speedup_vs_paper": ratio(PAPER_TRANSFER_MS, facade_ms),
        "goal_ms": GOAL_TRANSFER_MS,
        "goal_met": total <= GOAL_TRANSFER_MS,
        "breakdown_us": transfer_breakdown(p),
        "lambda_iterations": lambda_iterations(p),
        "profile": profile_transfer(p, labels, 20),
    }


def transfer_breakdown(p: Prepared, calls: int = 2000) -> dict[str, float]:
    """Microseconds of the pieces of the transfer step, each timed alone (public APIs only).

    One hybrid PA step = input validation + the active priors on the sample
    (PriorBank.decision_row) + a kernel row against the stored samples + the learner's
    own glue (scores, PA coefficients, storing), which is the remainder. Multi-KT = the
    priors on the 12 first samples + their kernel matrix + fit_multikt (of which the λ
    search is the part that optimize_lambda=False skips) + installing the models.
    """
    from transfer_learner.multikt import fit_multikt
    from transfer_learner.validation import as_vector

    M = len(p.classes)
    labels = [str(v) for v in p.data.new.y_train]
    kernel = p.bank.groups[0].kernel
    x = p.Zn[int(p.stream[-1])]
    xsq = float(x @ x)
    X12 = p.Zn[p.stream[:M]]
    mid = p.Zn[p.stream[: p.stream.shape[0] // 2]]
    mid_sq = np.einsum("ij,ij->i", mid, mid)
    h = HybridLearner(p.bank)
    for i in p.stream[:M]:
        h.learn_one(p.Zn[i], labels[i])
    h.lambdas()
    cfg = h.config.multikt
    Y = -np.ones((M, M)) + 2.0 * np.eye(M)
    P = p.bank.decision_function(X12)
    omega = kernel(X12)
    eligible = p.bank.eligible(cfg.min_prior_auc, cfg.min_prior_z)
    no_lambda = replace(cfg, optimize_lambda=False)
    few = max(50, calls // 20)
    return {
        "validate_input_us": 1e6 * time_calls(lambda: as_vector(x, "x", x.shape[0]), calls),
        "prior_row_us": 1e6 * time_calls(lambda: p.bank.decision_row(x, xsq), calls),
        "kernel_row_mid_stream_us": 1e6 * time_calls(
            lambda: kernel.row(x, mid, xsq, mid_sq), calls),
        "multikt_prior_outputs_us": 1e6 * time_calls(lambda: p.bank.decision_function(X12),
                                                     few),
        "multikt_kernel_matrix_us": 1e6 * time_calls(lambda: kernel(X12), few),
        "fit_multikt_us": 1e6 * time_calls(
            lambda: fit_multikt(omega, Y, P, h.C, cfg, eligible), few),
        "fit_multikt_without_lambda_search_us": 1e6 * time_calls(
            lambda: fit_multikt(omega, Y, P, h.C, no_lambda, eligible), few),
    }


def lambda_iterations(p: Prepared, draws: int = 10,
                      max_iters: tuple[int, ...] = (50, 20, 10)) -> list[dict[str, float]]:
    """Cost and effect of the λ search's iteration budget, on the same task draws.

    For each ``max_iter``: fit_multikt time on the 12 first samples, the summed LOO
    hinge loss it reaches, and the test accuracy of the hybrid learner at t = 1.
    """
    from transfer_learner.multikt import fit_multikt
    from transfer_learner.online import HybridConfig

    M = len(p.classes)
    y = p.data.new.y_train
    rng = np.random.default_rng(5)
    firsts = [[int(rng.choice(np.flatnonzero(y == c))) for c in p.classes] for _ in range(draws)]
    base = HybridLearner(p.bank)
    kernel = p.bank.groups[0].kernel
    Y = 2.0 * np.eye(M) - 1.0  # sample j is the first of class j
    rows = []
    for max_iter in max_iters:
        cfg = replace(base.config.multikt, max_iter=max_iter)
        eligible = p.bank.eligible(cfg.min_prior_auc, cfg.min_prior_z)
        loss, acc, secs = [], [], []
        for idx in firsts:
            X = p.Zn[idx]
            args = (kernel(X), Y, p.bank.decision_function(X), base.C, cfg, eligible)
            loss.append(float(fit_multikt(*args).loo_loss.sum()))
            secs.append(time_calls(partial(fit_multikt, *args), 30))
            h = HybridLearner(p.bank, HybridConfig(multikt=cfg))
            for i in idx:
                h.learn_one(p.Zn[i], str(y[i]))
            acc.append(float(np.mean(np.asarray(h.predict(p.Zn_test)) == p.data.new.y_test)))
        rows.append({"max_iter": float(max_iter), "fit_multikt_ms": 1e3 * float(np.median(secs)),
                     "loo_loss": float(np.mean(loss)), "accuracy_t1": float(np.mean(acc))})
    return rows


def profile_transfer(p: Prepared, labels: list[str], runs: int) -> dict[str, Any]:
    """cProfile of ``runs`` transfer steps: the functions that take the time."""
    return profile(lambda: _transfer_once(p, labels), runs, "transfer_learner/")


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
    for name in ("lssvm_loo", "lssvm_kfold"):
        out[name]["speedup_vs_sklearn"] = ratio(peer["seconds"]["median"],
                                                out[name]["seconds"]["median"])
        out[name]["accuracy_minus_sklearn"] = out[name]["test_accuracy"] - peer["test_accuracy"]
        out[name]["goal_met"] = (out[name]["speedup_vs_sklearn"] > 1.0
                                 and out[name]["accuracy_minus_sklearn"] >= 0.0)
    return out
