"""What limits one-shot accuracy on the paper's simulated task (fig3a at t = 1)?

Run from the project root::

    python -m experiments.one_shot_limit --out results [--reps 20] [--seed 0]

fig3a's repetitions (the 10 prior objects, the 12 new ones, the same pools, splits, order
and priors: ``experiments.suite``'s streams), measured four ways:

- confusion at t = 1: which new objects the default hybrid and no-transfer PA mistake
  for which, summed over the repetitions (the pairs behind the misses);
- the ceiling: the same learners (and the batch Multi-KT LS-SVM) taught 30 trials per new
  object instead of 10, on 20 test trials (how separable the simulated objects are at
  all with this descriptor);
- one nearest neighbour in the learner's space from the one trial per object (what the
  space alone gives, no learning), and the nearest class mean of the ceiling's 30 trials
  (a perfect prototype instead of one trial);
- exploration held fixed: the same t = 1 on a pool simulated with one speed, one force and
  one stroke length for every trial (``FIXED_EXPLORATION``; contact location, orientation,
  drift and noise still vary): how much of the miss is the trial-to-trial variation of
  the exploration;
- from ``<out>/fig3a.json`` when present (50 repetitions): hybrid minus no-transfer at
  t = 1 with the learned metric and in the plain standardised space (what the priors'
  lambda pick adds, and what their metric adds), and the priors' own accuracy.

Writes ``<out>/one-shot-limit.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Final

import numpy as np
from biotac_driver_sim.objects import new_objects, prior_objects
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits
from transfer_learner.learner import LearnerConfig

from biotac_driver_sim.config import SynthesisConfig
from experiments.datasets import DescriptorSet, simulated_descriptors
from experiments.methods import default_methods, variants
from experiments.protocol import Protocol, Split, draw_split, train_priors
from experiments.results_io import write_json
from experiments.suite import RunContext, rep_streams, sim_choose, simulator_data

NAME: Final[str] = "one-shot-limit"
CEILING_TRAIN: Final[int] = 30
"""Training trials per new object of the ceiling (the pool holds 50: 30 + 20 test)."""
CEILING_AT: Final[tuple[int, ...]] = (1, 10, 30)
TOP_PAIRS: Final[int] = 8
FIXED_EXPLORATION: Final[SynthesisConfig] = SynthesisConfig(
    speed_range_m_s=(0.022, 0.022), sliding_force_range_n=(0.55, 0.55),
    stroke_length_range_m=(0.012, 0.012),
)
"""The middle of the default ranges, the same for every trial."""


def _confusion(
    pred: Sequence[str], truth: Sequence[str], labels: Sequence[str]
) -> NDArray[np.int64]:
    index = {c: i for i, c in enumerate(labels)}
    out = np.zeros((len(labels), len(labels)), dtype=np.int64)
    for p, t in zip(pred, truth, strict=True):
        out[index[t], index[p]] += 1
    return out


def _pairs(conf: NDArray[np.int64], labels: Sequence[str]) -> list[dict[str, Any]]:
    """The largest off-diagonal entries: (true, predicted, count, share of all errors)."""
    errors = int(conf.sum() - np.trace(conf))
    off = [(int(conf[i, j]), labels[i], labels[j])
           for i in range(len(labels)) for j in range(len(labels)) if i != j and conf[i, j]]
    off.sort(reverse=True)
    return [{"true": t, "predicted": p, "count": n, "share_of_errors": n / max(errors, 1)}
            for n, t, p in off[:TOP_PAIRS]]


def _first_round(
    learner: Any, data: DescriptorSet, split: Split, standardizer: Any
) -> tuple[list[str], NDArray[np.float64], NDArray[np.float64]]:
    """Predictions on the new test trials after round 1; the round's and the test rows
    in the learner's space."""
    rows = np.asarray([r for r, _ in split.rounds[0]], dtype=np.int64)
    Z1 = standardizer.transform(data.X[rows])
    learner.partial_fit(Z1, [lab for _, lab in split.rounds[0]])
    Zt = standardizer.transform(data.X[split.new_test])
    return [str(p) for p in learner.predict(Zt)], Z1, Zt


def _curve_at(
    learner: Any, data: DescriptorSet, split: Split, standardizer: Any, at: Sequence[int]
) -> list[float]:
    Zt = standardizer.transform(data.X[split.new_test])
    truth = np.asarray(split.new_test_labels)
    out = []
    for t, rnd in enumerate(split.rounds, start=1):
        rows = np.asarray([r for r, _ in rnd], dtype=np.int64)
        learner.partial_fit(standardizer.transform(data.X[rows]), [lab for _, lab in rnd])
        if t in at:
            out.append(float(np.mean(np.asarray(learner.predict(Zt)) == truth)))
    return out


def _fig3a_numbers(path: Path) -> dict[str, Any] | None:
    """The transfer's share of t = 1 from a saved fig3a run (None when absent)."""
    if not path.is_file():
        return None
    d = json.loads(path.read_text())
    v = d["variants"]
    h, p = d["hybrid"]["mean"][0], d["no_transfer"]["mean"][0]
    hs, ps = v["hybrid_standard_metric"]["mean"][0], v["no_transfer_standard_metric"]["mean"][0]
    return {
        "source": str(path), "reps": d["protocol"]["reps"],
        "hybrid_t1": h, "no_transfer_t1": p, "lambda_pick_gain_t1": h - p,
        "hybrid_standard_metric_t1": hs, "no_transfer_standard_metric_t1": ps,
        "lambda_pick_gain_standard_metric_t1": hs - ps,
        "metric_gain_no_transfer_t1": p - ps,
        "batch_lssvm_t1": v["batch_lssvm"]["mean"][0],
        "prior_accuracy": d["prior_accuracy"],
    }


def _fixed_exploration_data(objects: Sequence[str], n: int, seed: int) -> DescriptorSet:
    X, labels, names = simulated_descriptors(objects, n, seed, synthesis=FIXED_EXPLORATION)
    return DescriptorSet(X, tuple(labels), names, "simulator")


def _t1_runs(
    data: DescriptorSet, reps: int, seed: int, ceiling: bool
) -> dict[str, Any]:
    """t = 1 of fig3a's repetitions on ``data`` (and the ceiling when asked)."""
    new = tuple(new_objects())
    protocol = Protocol()
    choose = sim_choose(10, new)
    ceiling_protocol = Protocol(n_new_train=CEILING_TRAIN, n_new_test=protocol.n_new_test)
    config = LearnerConfig()
    hybrid, pa = default_methods(config)
    batch = variants(("batch_lssvm",))[0]
    conf = {m.name: np.zeros((len(new), len(new)), dtype=np.int64) for m in (hybrid, pa)}
    t1: dict[str, list[float]] = {"hybrid": [], "no_transfer": [], "nearest_neighbour": []}
    top: dict[str, list[list[float]]] = {"hybrid": [], "no_transfer": [], "batch_lssvm": []}
    class_mean: list[float] = []
    prior_acc = []
    for r in range(reps):
        streams = rep_streams(seed, "simulator", r)
        priors, new_r = choose(streams)
        split = draw_split(data, priors, new_r, protocol, streams[1])
        trained = train_priors(data, split, config)
        prior_acc.append(trained.test_accuracy)
        truth = np.asarray(split.new_test_labels)
        for m in (hybrid, pa):
            pred, Z1, Zt = _first_round(m.build(trained), data, split, trained.standardizer)
            conf[m.name] += _confusion(pred, list(truth), new)
            t1[m.name].append(float(np.mean(np.asarray(pred) == truth)))
        labels1 = np.asarray([lab for _, lab in split.rounds[0]])
        t1["nearest_neighbour"].append(float(np.mean(labels1[_nearest(Zt, Z1)] == truth)))
        if ceiling:
            big = draw_split(data, priors, new_r, ceiling_protocol, streams[2])
            bp = train_priors(data, big, config)
            for m in (hybrid, pa, batch):
                top[m.name].append(
                    _curve_at(m.build(bp), data, big, bp.standardizer, CEILING_AT))
            Zb = bp.standardizer.transform(data.X[np.asarray(
                [row for rnd in big.rounds for row, _ in rnd], dtype=np.int64)])
            yb = np.asarray([lab for rnd in big.rounds for _, lab in rnd])
            means = np.vstack([Zb[yb == c].mean(axis=0) for c in new_r])
            Zt_big = bp.standardizer.transform(data.X[big.new_test])
            class_mean.append(float(np.mean(
                np.asarray(new_r)[_nearest(Zt_big, means)] == np.asarray(big.new_test_labels))))
        print(f"{NAME}: repetition {r + 1}/{reps}", file=sys.stderr)
    out: dict[str, Any] = {
        "t1_accuracy": {k: float(np.mean(v)) for k, v in t1.items()},
        "t1_confusion": {k: c.tolist() for k, c in conf.items()},
        "t1_top_confusions": {k: _pairs(c, new) for k, c in conf.items()},
        "t1_per_object_recall": {
            k: {c: float(m[i, i] / m[i].sum()) for i, c in enumerate(new)}
            for k, m in conf.items()},
        "prior_accuracy": float(np.mean(prior_acc)),
    }
    if ceiling:
        out["ceiling"] = {
            "n_new_train": CEILING_TRAIN, "n_new_test": protocol.n_new_test,
            "t": list(CEILING_AT),
            "accuracy": {k: [float(x) for x in np.mean(v, axis=0)] for k, v in top.items()},
            "nearest_class_mean": float(np.mean(class_mean)),
        }
    return out


def _nearest(Z: NDArray[np.float64], ref: NDArray[np.float64]) -> NDArray[np.int64]:
    """Index of the nearest row of ``ref`` for every row of ``Z`` (Euclidean)."""
    d2 = ((Z[:, None, :] - ref[None, :, :]) ** 2).sum(axis=2)
    out: NDArray[np.int64] = d2.argmin(axis=1)
    return out


def run(out: Path, reps: int, seed: int = 0) -> dict[str, Any]:
    """Measure the limits on ``reps`` of fig3a's repetitions; writes the JSON."""
    t0 = time.perf_counter()
    objects = (*prior_objects(), *new_objects())
    ctx = RunContext(out=out, seed=seed, protocol=Protocol(), cache_dir=None, progress=False)
    default = _t1_runs(simulator_data(ctx, objects), reps, seed, ceiling=True)
    fixed = _t1_runs(_fixed_exploration_data(objects, ctx.protocol.pool_size, seed), reps,
                     seed, ceiling=False)
    result: dict[str, Any] = {
        "name": NAME,
        "seed": seed,
        "reps": reps,
        "new_objects": list(new_objects()),
        **default,
        "fixed_exploration": {"synthesis": {
            "speed_range_m_s": list(FIXED_EXPLORATION.speed_range_m_s),
            "sliding_force_range_n": list(FIXED_EXPLORATION.sliding_force_range_n),
            "stroke_length_range_m": list(FIXED_EXPLORATION.stroke_length_range_m)},
            **{k: fixed[k] for k in ("t1_accuracy", "t1_top_confusions", "prior_accuracy")}},
        "fig3a": _fig3a_numbers(out / "fig3a.json"),
        "seconds": time.perf_counter() - t0,
    }
    out.mkdir(parents=True, exist_ok=True)
    write_json(out, NAME, result)
    return result


def main(argv: Sequence[str] | None = None) -> int:
    """Run the measurement and print its summary; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m experiments.one_shot_limit",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--reps", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.reps < 1:
        parser.error("--reps must be at least 1")
    with threadpool_limits(limits=1):
        result = run(args.out, args.reps, args.seed)
    print(json.dumps({k: result[k] for k in ("t1_accuracy", "ceiling", "prior_accuracy",
                                             "fig3a", "fixed_exploration")}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
