"""Command line: ``python -m experiments.run NAME [--out DIR] [--reps N] [--seed S]``.

NAME is one of fig3a, fig3b, fig3c, fig4, real, real-5priors, real-negative, sim-vs-real
(the simulator's flat slide against the real data, see experiments/sim_vs_real.py),
real-open-set, sim-open-set (the unknown flag, experiments/open_set.py), real-live (the
real recordings replayed through the live nodes, experiments/real_live.py) or ``all``
(every run, fig4 first so fig3c reuses its dissimilar set). Each run writes
``<out>/<name>.json`` and ``<out>/<name>.png``. BLAS is limited to one thread: the
learner's many small matrix products run several times faster that way on few cores.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from dataclasses import astuple
from pathlib import Path
from typing import Any

from threadpoolctl import threadpool_limits

from experiments import open_set
from experiments.errors import DatasetMissingError, ExperimentError, UnknownExperimentError
from experiments.plots import confusion_figure, curve_figure
from experiments.protocol import Protocol
from experiments.results_io import write_json
from experiments.suite import (
    CURVE_SPECS,
    EXPERIMENTS,
    FIG4_DEFAULT_REPS,
    RunContext,
    run_named,
)

SIM_VS_REAL = "sim-vs-real"
"""experiments.sim_vs_real, imported only when asked for (it needs the simulator's flat-slide
protocol, which an older installed workspace lacks)."""
REAL_LIVE = "real-live"
"""experiments.real_live: ROS nodes in processes of their own, so not part of ``all``."""
OPEN_SET = open_set.NAMES
"""experiments.open_set: the unknown score on textures the task was never taught."""
PLOTTED_VARIANTS: tuple[str, ...] = ("paper", "paper_sigma_zeros_s0.1", "refit_each_sample",
                                     "batch_lssvm", "paper_no_guard", "default_no_guard",
                                     "no_transfer_true_kernel")


def write_result(result: dict[str, Any], out: Path) -> tuple[Path, Path]:
    """Write ``<name>.json`` and ``<name>.png`` into out."""
    out.mkdir(parents=True, exist_ok=True)
    name = str(result["name"])
    js = write_json(out, name, result)
    png = out / f"{name}.png"
    if name == "fig4":
        confusion_figure(result, png)
    else:
        shown = [v for v in PLOTTED_VARIANTS if v in result.get("variants", {})]
        curve_figure(result, png, shown)
    return js, png


def run_experiments(
    names: Sequence[str],
    out: Path,
    seed: int = 0,
    reps: int | None = None,
    protocol: Protocol | None = None,
    cache: bool = True,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Run the named experiments in order, writing their files; returns the results."""
    for n in names:
        if n not in EXPERIMENTS:
            raise UnknownExperimentError(
                f"unknown experiment {n!r}; choose from {', '.join(EXPERIMENTS)} or all"
            )
    ctx = RunContext(out=out, seed=seed, protocol=protocol or Protocol(),
                     cache_dir=out / "cache" if cache else None, progress=progress)
    results = []
    with threadpool_limits(limits=1):
        for n in names:
            result = run_named(n, ctx, reps)
            js, png = write_result(result, out)
            if progress:
                print(f"{n}: {result['seconds']:.1f} s -> {js}, {png}", file=sys.stderr)
            results.append(result)
    return results


def _trials(text: str) -> Protocol:
    try:
        parts = [int(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--trials needs 4 integers, got {text!r}") from None
    if len(parts) != 4:
        raise argparse.ArgumentTypeError(f"--trials needs 4 integers, got {text!r}")
    try:
        return Protocol(*parts)
    except ExperimentError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m experiments.run",
        description="Run the paper's experiments and the real-data runs; write "
                    "<out>/<name>.json/.png.",
    )
    parser.add_argument("name", choices=[*EXPERIMENTS, SIM_VS_REAL, REAL_LIVE, *OPEN_SET, "all"])
    parser.add_argument("--out", type=Path, default=Path("results"),
                        help="output directory (default results/)")
    parser.add_argument("--reps", type=int, default=None,
                        help="repetitions (default per run: "
                        + ", ".join(f"{k} {v.default_reps}" for k, v in CURVE_SPECS.items())
                        + f", fig4 {FIG4_DEFAULT_REPS})")
    parser.add_argument("--seed", type=int, default=0, help="master seed (default 0)")
    parser.add_argument("--trials", type=_trials, default=Protocol(),
                        metavar="PT,PE,NT,NE",
                        help="trials per prior texture (train, test) and per new texture "
                        "(train, test); default 30,20,10,20 as in the paper")
    parser.add_argument("--no-cache", action="store_true",
                        help="do not read or write <out>/cache/ (real descriptor matrix)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.reps is not None and args.reps < 1:
        parser.error(f"--reps must be >= 1, got {args.reps}")
    if args.name == SIM_VS_REAL:
        from experiments import sim_vs_real

        return sim_vs_real.main(["--out", str(args.out), "--seed", str(args.seed)])
    if args.name == REAL_LIVE:
        from experiments import real_live

        return real_live.main(["--out", str(args.out), "--seed", str(args.seed),
                               *(["--reps", str(args.reps)] if args.reps is not None else []),
                               "--protocol", *map(str, astuple(args.trials)),
                               *(["--quiet"] if args.quiet else [])])
    if args.name in OPEN_SET:
        try:
            open_set.run(args.name, args.out, args.seed, args.reps, args.trials,
                         cache=not args.no_cache, progress=not args.quiet)
        except ExperimentError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        return 0
    names = list(EXPERIMENTS) if args.name == "all" else [args.name]
    t0 = time.perf_counter()
    try:
        run_experiments(names, args.out, args.seed, args.reps, args.trials,
                        cache=not args.no_cache, progress=not args.quiet)
    except DatasetMissingError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ExperimentError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if len(names) > 1 and not args.quiet:
        print(f"all: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
