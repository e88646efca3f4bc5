"""Choosing the hybrid's defaults on evidence: candidate configurations on a tuning seed.

``python -m experiments.tune [--seed 1] [--out results/tuning] [--runs real,fig3a,...]``
runs the chosen protocols with every candidate below as an extra method and prints,
per run and candidate, accuracy at t = 1, 5 and 10, the mean over t and the worst
difference to the no-transfer PA. The defaults are picked on seed 1 (its own texture
draws, splits, orders and simulator trials) and reported on seed 0 (``make
experiments``), so the reported curves are not the ones the choice was made on.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits
from transfer_learner.hybrid import HybridConfig
from transfer_learner.learner import LearnerConfig
from transfer_learner.standardize import METRICS

from experiments.methods import PAPER_HYBRID, BatchConfig, LearnerOptions, MethodSpec
from experiments.protocol import Protocol
from experiments.suite import CURVE_SPECS, RunContext, run_named


def _refit(radius: float, C: float | None, balance: bool) -> LearnerOptions:
    """Multi-KT on all samples so far: the library's exact learner without class weights,
    the batch re-solve with them."""
    mk = replace(PAPER_HYBRID.multikt, radius=radius, class_balance=balance)
    return BatchConfig(mk, C) if balance else HybridConfig(C=C, multikt=mk)


def candidates() -> tuple[MethodSpec, ...]:
    """The configurations compared: PA-step hybrids and batch (refit) hybrids."""
    p = PAPER_HYBRID
    pa_step = {
        "pa:paper": p,
        "pa:sigma_lambda": replace(p, sigma_init="lambda"),
        "pa:ones_s_auto": replace(p, sigma_scale=None),
        "pa:zeros_s0.1": replace(p, sigma_init="zeros", sigma_scale=0.1),
        "pa:zeros_s0.3": replace(p, sigma_init="zeros", sigma_scale=0.3),
        "pa:zeros_s_auto": replace(p, sigma_init="zeros", sigma_scale=None),
        "pa:eta0.5": replace(p, eta=0.5),
        "pa:eta0.1": replace(p, eta=0.1),
        "pa:crammer": replace(p, multiclass="crammer"),
        "pa:radius0.5": replace(p, multikt=replace(p.multikt, radius=0.5)),
    }
    specs = [MethodSpec(k, "tuning candidate", v) for k, v in pa_step.items()]
    for radius in (0.1, 0.25, 0.5, 1.0):
        for C in (None, 10.0, 30.0):
            for balance in (True, False):
                tag = f"refit:r{radius}_C{'prior' if C is None else int(C)}" + (
                    "" if balance else "_nobal")
                specs.append(MethodSpec(tag, "tuning candidate", _refit(radius, C, balance)))
    specs.append(MethodSpec("refit:lambda0", "tuning candidate",
                            BatchConfig(replace(p.multikt, optimize_lambda=False))))
    return tuple(specs)


def table(result: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per candidate: t = 1, 5, 10 (last), mean over t, worst gap to PA."""
    pa = np.asarray(result["no_transfer"]["mean"])
    rows = [{"method": "no_transfer", "t1": pa[0], "t5": pa[min(4, pa.size - 1)],
             "t10": pa[-1], "mean": float(pa.mean()), "worst_vs_pa": 0.0}]
    for name, v in result["variants"].items():
        m = np.asarray(v["mean"])
        rows.append({"method": name, "t1": m[0], "t5": m[min(4, m.size - 1)], "t10": m[-1],
                     "mean": float(m.mean()), "worst_vs_pa": float((m - pa).min())})
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m experiments.tune", description=__doc__)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", type=Path, default=Path("results/tuning"))
    parser.add_argument("--runs", default="real,fig3a,real-negative,fig3c")
    parser.add_argument("--reps", type=int, default=None)
    parser.add_argument("--selection", choices=["loo", "kfold"], default=None,
                        help="prior (gamma, C) selection rule (default: LearnerConfig's)")
    parser.add_argument("--metric", choices=list(METRICS), default=None,
                        help="feature metric learned from the priors (default: LearnerConfig's)")
    parser.add_argument("--only", default="",
                        help="comma-separated name prefixes of the candidates to run")
    args = parser.parse_args(argv)
    runs = [r for r in args.runs.split(",") if r]
    unknown = [r for r in runs if r not in CURVE_SPECS]
    if unknown:
        parser.error(f"unknown run(s) {unknown}; choose from {sorted(CURVE_SPECS)}")
    learner = LearnerConfig()
    if args.selection is not None:
        learner = replace(learner, selection=args.selection)
    if args.metric is not None:
        learner = replace(learner, metric=args.metric)
    ctx = RunContext(out=args.out, seed=args.seed, protocol=Protocol(),
                     cache_dir=args.out / "cache", learner=learner)
    prefixes = tuple(p for p in args.only.split(",") if p)
    chosen = tuple(c for c in candidates() if not prefixes or c.name.startswith(prefixes))
    args.out.mkdir(parents=True, exist_ok=True)
    summary: dict[str, list[dict[str, Any]]] = {}
    with threadpool_limits(limits=1):
        for run in runs:
            result = run_named(run, ctx, args.reps, chosen, variant_names=())
            (args.out / f"{run}.json").write_text(json.dumps(result, indent=1) + "\n")
            summary[run] = table(result)
            print(f"\n{run} (seed {args.seed}, {result['protocol']['reps']} reps, "
                  f"{result['seconds']:.0f} s)")
            print(f"{'method':28s} {'t=1':>6s} {'t=5':>6s} {'t=10':>6s} {'mean':>6s} "
                  f"{'worst-PA':>8s}")
            for row in summary[run]:
                print(f"{row['method']:28s} {row['t1']:6.3f} {row['t5']:6.3f} "
                      f"{row['t10']:6.3f} {row['mean']:6.3f} {row['worst_vs_pa']:+8.3f}")
            sys.stdout.flush()
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
