"""Prior selection with 10 to 100,000 prior models: time, memory, accuracy vs exhaustive.

How the many priors are made (cheaply, and not all useless): every prior is an
LS-SVM on the same support set, the 300 standardised prior training descriptors,
with the same kernel and C as the 10 real priors, so one eigendecomposition solves
them all (``U diag(1/(s + 1/C)) Uᵀ Y`` for 100,000 target columns at once). The
10 real priors are the one-vs-all models of the 10 prior objects; each synthetic
prior is a "random label problem": a random union of 1-3 prior objects against
the rest, with a random 0-30 % of the labels flipped. They are functions of real
texture classes, so some are informative for new objects and many are redundant or
noisy; each carries its exact LOO AUC, so the library's reliability filter applies
as for trained priors. The bank of K priors is the 10 real ones plus the first
K - 10 synthetic ones.
"""

# ruff: noqa: RUF001 -- the records are typeset (multiplication sign, minus)

from __future__ import annotations

import time
import tracemalloc
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.stats import rankdata
from transfer_learner.learner import LearnerConfig
from transfer_learner.lssvm import EigenSystem, LSSVMModel
from transfer_learner.multikt import MultiKTConfig
from transfer_learner.online import HybridConfig, HybridLearner
from transfer_learner.priors import PriorBank

from bench.common import ratio, rss_mb
from bench.learning import Prepared
from experiments.records import Record, num, pct

SIZES: tuple[int, ...] = (10, 100, 1_000, 10_000, 100_000)
GOAL_SECONDS_100K = 1.0
EXHAUSTIVE_BUDGET_S = 20.0
"""Exhaustive selection at a size is skipped once the previous size took longer than this."""


def _auc(scores: NDArray[np.float64], Y: NDArray[np.float64]) -> tuple[NDArray[np.float64],
                                                                        NDArray[np.float64]]:
    """Column-wise AUC of scores against ±1 labels and its Mann-Whitney z (vectorised)."""
    ranks = rankdata(scores, axis=0)
    pos = Y > 0
    n1 = pos.sum(axis=0).astype(np.float64)
    n0 = Y.shape[0] - n1
    ok = (n1 > 0) & (n0 > 0)
    n1s, n0s = np.where(ok, n1, 1.0), np.where(ok, n0, 1.0)
    auc = np.where(ok, ((ranks * pos).sum(axis=0) - n1s * (n1s + 1) / 2) / (n1s * n0s), 0.5)
    z = np.where(ok, (auc - 0.5) / np.sqrt((n1s + n0s + 1) / (12.0 * n1s * n0s)), 0.0)
    return auc, z


def synthesise(p: Prepared, n_priors: int, seed: int = 0, block: int = 10_000) -> LSSVMModel:
    """One LS-SVM group of ``n_priors`` priors: the 10 real ones first, then random problems."""
    real = p.bank.groups[0]
    S, C = real.support, real.C
    y = p.data.prior.y_train
    classes = np.unique(y)
    onehot = y[:, None] == classes[None, :]
    rng = np.random.default_rng(seed)
    system = EigenSystem(real.kernel(S))
    n, K = S.shape[0], n_priors
    alpha, bias, auc, z = np.empty((n, K)), np.empty(K), np.empty(K), np.empty(K)
    names: list[str] = []
    for start in range(0, K, block):
        m = min(block, K - start)
        Y = np.empty((n, m))
        for j in range(m):
            g = start + j
            if g < len(classes):
                Y[:, j] = np.where(onehot[:, g], 1.0, -1.0)
                names.append(str(classes[g]))
                continue
            members = rng.choice(len(classes), size=int(rng.integers(1, 4)), replace=False)
            col = np.where(onehot[:, members].any(axis=1), 1.0, -1.0)
            col[rng.random(n) < rng.uniform(0.0, 0.3)] *= -1.0
            Y[:, j] = col
            names.append(f"synthetic-{g:06d}")
        a, b, h = system.solve(C, Y)
        sl = slice(start, start + m)
        alpha[:, sl], bias[sl] = a, b
        auc[sl], z[sl] = _auc(Y - a / h[:, None], Y)
    return LSSVMModel(real.kernel, C, S, alpha, bias, tuple(names), auc, z)


def _first(model: LSSVMModel, k: int) -> PriorBank:
    """The bank of the first k priors of the big group (array views, no copies)."""
    auc, z = model.loo_auc, model.loo_auc_z
    return PriorBank([LSSVMModel(
        model.kernel, model.C, model.support, model.alpha[:, :k], model.bias[:k],
        model.classes[:k], None if auc is None else auc[:k], None if z is None else z[:k])])


def _eligible(bank: PriorBank) -> int:
    """Priors that pass the default reliability filter of Multi-KT."""
    cfg = MultiKTConfig()
    ok = bank.eligible(cfg.min_prior_auc, cfg.min_prior_z)
    return bank.n_priors if ok is None else int(np.count_nonzero(ok))


CONFIGS: dict[str, HybridConfig] = {
    "default": LearnerConfig().hybrid,
    "paper": HybridConfig(multikt=MultiKTConfig(class_balance=False))}
"""The shipped learner (λ radius 0.25) and the paper's λ ball (radius 1), both without class
weights (the exact learner shares one system between the classes)."""


def _select(p: Prepared, bank: PriorBank, stream: NDArray[np.int64], top_k: int | None,
            base: HybridConfig = CONFIGS["default"]) -> tuple[HybridLearner, float]:
    """Multi-KT over the bank on the first sample of each new class; (learner, seconds)."""
    M = len(p.classes)
    labels = p.data.new.y_train
    cfg = replace(base, multikt=replace(base.multikt, top_k=top_k))
    t0 = time.perf_counter()
    h = HybridLearner(bank, cfg)
    for i in stream[:M]:
        h.learn_one(p.Zn[i], str(labels[i]))
    h.lambdas()
    return h, time.perf_counter() - t0


def _peak_alloc_mb(p: Prepared, bank: PriorBank, stream: NDArray[np.int64],
                   top_k: int | None) -> float:
    """Peak memory allocated during one selection (tracemalloc sees numpy's buffers), MB."""
    tracemalloc.start()
    try:
        _select(p, bank, stream, top_k)
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def _streams(p: Prepared, n: int, seed: int) -> list[NDArray[np.int64]]:
    """n different choices of the first sample per class (task draws)."""
    rng = np.random.default_rng(seed)
    y = p.data.new.y_train
    out = []
    for _ in range(n):
        firsts = [int(rng.choice(np.flatnonzero(y == c))) for c in p.classes]
        out.append(np.asarray(rng.permutation(firsts), dtype=np.int64))
    return out


def prior_scale(p: Prepared, timing_repeats: int, task_draws: int,
                sizes: tuple[int, ...] = SIZES) -> tuple[dict[str, Any], LSSVMModel]:
    """Selection time/memory per bank size; accuracy at t = 1, top-k vs exhaustive.

    Returns the results and the largest synthetic prior group (for the ROS memory test).
    """
    rss0, t0 = rss_mb(), time.perf_counter()
    big = synthesise(p, max(sizes))
    synth_s, rss_big = time.perf_counter() - t0, rss_mb()
    streams = _streams(p, task_draws, seed=1)
    X12 = p.Zn[streams[0]]

    def accuracy(h: HybridLearner) -> float:
        return float(np.mean(np.asarray(h.predict(p.Zn_test)) == p.data.new.y_test))

    rows: list[dict[str, Any]] = []
    exhaustive_ok = True
    for k in sizes:
        bank = _first(big, k)
        g = bank.groups[0]
        floor, times = [], []
        for _ in range(timing_repeats):
            t = time.perf_counter()
            bank.decision_function(X12)
            floor.append(time.perf_counter() - t)
            times.append(_select(p, bank, streams[0], 50)[1])
        row: dict[str, Any] = {
            "priors": k, "eligible": _eligible(bank),
            "bank_mb": (g.alpha.nbytes + g.support.nbytes + g.bias.nbytes) / 2**20,
            "select_ms": 1e3 * float(np.median(times)), "floor_ms": 1e3 * float(np.median(floor)),
            "peak_alloc_mb": _peak_alloc_mb(p, bank, streams[0], 50)}
        for name, base in CONFIGS.items():
            top, every, ex_times = [], [], []
            for s in streams:
                top.append(accuracy(_select(p, bank, s, 50, base)[0]))
                if exhaustive_ok:
                    if s is streams[0] and name == "default":
                        row["exhaustive_peak_alloc_mb"] = _peak_alloc_mb(p, bank, s, None)
                    h, dt = _select(p, bank, s, None, base)
                    ex_times.append(dt)
                    every.append(accuracy(h))
            row[f"{name}_accuracy_top50"] = float(np.mean(top))
            if every:
                row[f"{name}_accuracy_exhaustive"] = float(np.mean(every))
                row[f"{name}_exhaustive_ms"] = 1e3 * float(np.median(ex_times))
        exhaustive_ok = exhaustive_ok and row["default_exhaustive_ms"] < 1e3 * EXHAUSTIVE_BUDGET_S
        rows.append(row)
    last = rows[-1]
    gaps = [r["default_accuracy_top50"] - r["default_accuracy_exhaustive"] for r in rows
            if "default_accuracy_exhaustive" in r]
    over = ratio(last["select_ms"], last["floor_ms"])
    return {
        "how": "LS-SVMs on one shared support (300 prior descriptors): 10 real one-vs-all "
               "priors + random label problems (1-3 prior objects vs rest, 0-30% labels "
               "flipped), one eigendecomposition for all",
        "synthesis_s": synth_s, "rss_mb_before": rss0, "rss_mb_with_100k_bank": rss_big,
        "task_draws": task_draws, "timing_repeats": timing_repeats, "rows": rows,
        "largest_bank_mb": last["bank_mb"],
        "table": [{"priors": f"{r['priors']:,}", "eligible": f"{r['eligible']:,}",
                   "bank MB": r["bank_mb"], "select ms (top-50)": r["select_ms"],
                   "floor: evaluate all ms": r["floor_ms"],
                   "over floor": f"{num(ratio(r['select_ms'], r['floor_ms']))}×",
                   "peak alloc MB": r["peak_alloc_mb"],
                   "exhaustive ms": r.get("default_exhaustive_ms", "not run"),
                   **{head: pct(r.get(key)) for head, key in (
                       ("accuracy top-50", "default_accuracy_top50"),
                       ("accuracy exhaustive", "default_accuracy_exhaustive"),
                       ("paper's: top-50", "paper_accuracy_top50"),
                       ("paper's: exhaustive", "paper_accuracy_exhaustive"))}} for r in rows],
        "records": [Record(
            f"Prior selection, {last['priors']:,} priors",
            f"< {num(GOAL_SECONDS_100K)} s, no accuracy loss",
            f"{num(last['select_ms'])} ms; accuracy − exhaustive ≥ "
            f"{pct(min(gaps, default=None))} at every size",
            f"evaluating all priors once: {num(last['floor_ms'])} ms",
            f"{num(over)}× the floor", last["priors"] >= 100_000
            and last["select_ms"] < 1e3 * GOAL_SECONDS_100K
            and min(gaps, default=0.0) >= 0.0).row()],
    }, big
