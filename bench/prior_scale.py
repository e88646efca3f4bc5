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
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from transfer_learner.learner import LearnerConfig
from transfer_learner.lssvm import EigenSystem, LSSVMModel, loo_auc, loo_outputs
from transfer_learner.online import HybridLearner
from transfer_learner.priors import PriorBank

from bench.common import ratio, rss_mb
from bench.learning import Prepared
from experiments.records import Record, num, pct

SIZES: tuple[int, ...] = (10, 100, 1_000, 10_000, 100_000)
GOAL_SECONDS_100K = 1.0
EXHAUSTIVE_BUDGET_S = 20.0
"""Exhaustive selection at a size is skipped once the previous size took longer than this."""


def synthesise(p: Prepared, n_priors: int, seed: int = 0, block: int = 10_000) -> LSSVMModel:
    """One LS-SVM group of ``n_priors`` priors: the 10 real ones first, then random problems."""
    real = p.bank.groups[0]
    classes = np.unique(p.prior.y)
    onehot = p.prior.y[:, None] == classes[None, :]
    rng = np.random.default_rng(seed)
    system = EigenSystem(real.kernel(real.support))
    n, K = real.support.shape[0], n_priors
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
            Y[:, j] = np.where(onehot[:, members].any(axis=1), 1.0, -1.0)
            Y[rng.random(n) < rng.uniform(0.0, 0.3), j] *= -1.0
            names.append(f"synthetic-{g:06d}")
        sl = slice(start, start + m)
        alpha[:, sl], bias[sl], h = system.solve(real.C, Y)
        auc[sl], z[sl] = loo_auc(loo_outputs(Y, alpha[:, sl], h), Y)
    return LSSVMModel(real.kernel, real.C, real.support, alpha, bias, tuple(names), auc, z)


def prior_scale(p: Prepared, timing_repeats: int, task_draws: int,
                sizes: tuple[int, ...] = SIZES) -> tuple[dict[str, Any], LSSVMModel]:
    """Selection time/memory per bank size; accuracy at t = 1, top-k vs exhaustive, over
    ``task_draws`` choices of the first sample per class.

    Selection is the shipped hybrid's Multi-KT on the first sample of each new class.
    Returns the results and the largest synthetic prior group (for the ROS memory test).
    """
    rss0, t0 = rss_mb(), time.perf_counter()
    big = synthesise(p, max(sizes))
    synth_s, rss_big = time.perf_counter() - t0, rss_mb()
    rng, y, base = np.random.default_rng(1), p.new.y, LearnerConfig().hybrid
    streams = [np.asarray(rng.permutation([int(rng.choice(np.flatnonzero(y == c)))
                                           for c in p.classes]), dtype=np.int64)
               for _ in range(task_draws)]

    def select(bank: PriorBank, stream: NDArray[np.int64], top_k: int | None
               ) -> tuple[float, float]:
        """(seconds, test accuracy right after) of the selection on ``stream``."""
        t = time.perf_counter()
        h = HybridLearner(bank, replace(base, multikt=replace(base.multikt, top_k=top_k)))
        for i in stream:
            h.learn_one(p.znew.X[i], p.labels[i])
        h.lambdas()
        seconds = time.perf_counter() - t
        return seconds, float(np.mean(np.asarray(h.predict(p.znew.X_test)) == p.new.y_test))

    rows: list[dict[str, Any]] = []
    gaps: list[float] = []
    exhaustive_ms: float | str = 0.0
    for k in sizes:
        g = LSSVMModel(  # the first k priors of the big group (array views, no copies)
            big.kernel, big.C, big.support, big.alpha[:, :k], big.bias[:k], big.classes[:k],
            None if big.loo_auc is None else big.loo_auc[:k],
            None if big.loo_auc_z is None else big.loo_auc_z[:k])
        bank = PriorBank([g])
        ok = bank.eligible(base.multikt.min_prior_auc, base.multikt.min_prior_z)
        floor, times = [], []
        for _ in range(timing_repeats):
            t = time.perf_counter()
            bank.decision_function(p.znew.X[streams[0]])
            floor.append(time.perf_counter() - t)
            times.append(select(bank, streams[0], 50)[0])
        select_ms, floor_ms = 1e3 * float(np.median(times)), 1e3 * float(np.median(floor))
        top = float(np.mean([select(bank, s, 50)[1] for s in streams]))
        full: float | None = None  # exhaustive, while within the budget
        if isinstance(exhaustive_ms, float) and exhaustive_ms < 1e3 * EXHAUSTIVE_BUDGET_S:
            every = [select(bank, s, None) for s in streams]
            full = float(np.mean([acc for _, acc in every]))
            exhaustive_ms = 1e3 * float(np.median([dt for dt, _ in every]))
            gaps.append(top - full)
        else:
            exhaustive_ms = "not run"
        bank_mb = (g.alpha.nbytes + g.support.nbytes + g.bias.nbytes) / 2**20
        rows.append({"priors": f"{k:,}", "eligible": f"{k if ok is None else int(ok.sum()):,}",
                     "bank MB": bank_mb, "select ms (top-50)": select_ms,
                     "floor: evaluate all ms": floor_ms,
                     "over floor": f"{num(ratio(select_ms, floor_ms))}×",
                     "exhaustive ms": exhaustive_ms, "accuracy top-50": pct(top),
                     "accuracy exhaustive": pct(full)})
    k = sizes[-1]
    return {
        "how": "LS-SVMs on one shared support (300 prior descriptors): 10 real one-vs-all "
               "priors + random label problems (1-3 prior objects vs rest, 0-30% labels "
               "flipped), one eigendecomposition for all",
        "synthesis_s": synth_s, "rss_mb_before": rss0, "rss_mb_with_100k_bank": rss_big,
        "task_draws": task_draws, "timing_repeats": timing_repeats, "largest_bank_mb": bank_mb,
        "table": rows, "records": [Record(
            f"Prior selection, {k:,} priors", f"< {num(GOAL_SECONDS_100K)} s, no accuracy loss",
            f"{num(select_ms)} ms; accuracy − exhaustive ≥ {pct(min(gaps, default=None))} at "
            "every size", f"evaluating all priors once: {num(floor_ms)} ms",
            f"{num(ratio(select_ms, floor_ms))}× the floor", k >= 100_000
            and select_ms < 1e3 * GOAL_SECONDS_100K and min(gaps, default=0.0) >= 0.0).row()],
    }, big
