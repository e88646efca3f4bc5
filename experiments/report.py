"""Markdown tables of written results, for docs/results.md.

``python -m experiments.report [results] [--tuning results/tuning]`` prints, per curve
run, accuracy (mean ± std over repetitions) at selected t for the default hybrid, the
no-transfer PA and every variant, the goals, and fig4's dissimilar set; with
``--tuning`` also the candidate tables of ``experiments.tune``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from experiments.records import table

T_SHOWN: tuple[int, ...] = (1, 2, 3, 5, 10)
CURVE_RUNS: tuple[str, ...] = ("fig3a", "fig3b", "fig3c", "real", "real-5priors",
                               "real-negative")


def _cell(block: dict[str, Any], i: int) -> str:
    return f"{block['mean'][i]:.3f} ± {block['std'][i]:.3f}"


def curve_table(result: dict[str, Any]) -> str:
    """Methods x selected t, mean ± std."""
    t = list(result["t"])
    idx = [t.index(v) for v in T_SHOWN if v in t]
    blocks = [("**hybrid (default)**", result["hybrid"]),
              ("**no transfer (PA)**", result["no_transfer"]),
              ("hybrid minus no transfer (paired)", result["hybrid_minus_no_transfer"])]
    if "hybrid_minus_batch_lssvm" in result:
        blocks.append(("hybrid minus batch_lssvm (paired)", result["hybrid_minus_batch_lssvm"]))
    blocks += list(result.get("variants", {}).items())
    return table([{"method": name, **{f"t = {t[i]}": _cell(block, i) for i in idx}}
                  for name, block in blocks])


def goals_list(result: dict[str, Any]) -> str:
    """The goals as a bullet list with the measured value."""
    return "\n".join(
        f"- {g['goal']}: {g['value']:+.3f} — {'met' if g['met'] else '**not met**'}"
        for g in result.get("goals", [])
    )


def tuning_table(rows: list[dict[str, Any]]) -> str:
    """One tuning run: candidate, t = 1, 5, 10, mean over t, worst difference to PA."""
    return table([{"candidate": r["method"], "t = 1": f"{r['t1']:.3f}", "t = 5": f"{r['t5']:.3f}",
                   "t = 10": f"{r['t10']:.3f}", "mean over t": f"{r['mean']:.3f}",
                   "worst vs PA": f"{r['worst_vs_pa']:+.3f}"} for r in rows])


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m experiments.report", description=__doc__)
    parser.add_argument("results", nargs="?", type=Path, default=Path("results"))
    parser.add_argument("--tuning", type=Path, default=None)
    args = parser.parse_args(argv)
    for name in CURVE_RUNS:
        path = args.results / f"{name}.json"
        if not path.is_file():
            continue
        r = json.loads(path.read_text())
        p = r["protocol"]
        print(f"### {name}\n\n{p['description']}; {p['reps']} repetitions, seed {p['seed']}, "
              f"prior accuracy {r['prior_accuracy']:.3f} ± {r['prior_accuracy_std']:.3f}, "
              f"{r['seconds']:.1f} s.\n")
        print(curve_table(r) + "\n")
        if r.get("goals"):
            print(goals_list(r) + "\n")
    fig4 = args.results / "fig4.json"
    if fig4.is_file():
        r = json.loads(fig4.read_text())
        frac = ", ".join(f"{k} {v:.2f}" for k, v in r["dissimilar_fraction"].items())
        print(f"### fig4\n\ndissimilar: {', '.join(r['dissimilar'])} (rule: {r['rule']}); "
              f"fraction of repetitions dissimilar: {frac}; clustering accuracy "
              f"{r['clustering_accuracy']['mean']:.3f} ± {r['clustering_accuracy']['std']:.3f}; "
              f"paper: {', '.join(r['paper_dissimilar'])}.\n")
    if args.tuning is not None:
        summary = json.loads((args.tuning / "summary.json").read_text())
        for run, rows in summary.items():
            print(f"### tuning: {run}\n\n{tuning_table(rows)}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
