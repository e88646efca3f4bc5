"""Cross-validated accuracy of descriptor block sets on the real dataset.

Measures what docs/features.md reports: an RBF SVM on standardised
descriptors, with (C, gamma) chosen by an inner grid search inside each outer
fold, scored by stratified 5-fold cross-validation over the 20 materials x 50
trials; plus an ablation (default minus each block, default plus each other
block, and the paper's and the dataset README's reference sets).

Run: ``python -m experiments.evaluate_real [--dataset PATH]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Final, TextIO

import numpy as np
import numpy.typing as npt
from sklearn.model_selection import GridSearchCV, StratifiedKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from texture_features.dataset import RealDataset, default_dataset_path
from texture_features.descriptors import (
    BLOCKS,
    DEFAULT_CONFIG,
    PAPER_BLOCKS,
    DescriptorConfig,
    DescriptorExtractor,
)
from texture_features.errors import TextureFeaturesError

C_GRID: Final[tuple[float, ...]] = (1.0, 10.0, 100.0, 1000.0)
GAMMA_FACTORS: Final[tuple[float, ...]] = (0.25, 0.5, 1.0, 2.0)
"""gamma = factor / n_informative, n_informative = number of non-constant columns
(sklearn's 'scale' on standardised data is 1 / n_features); counting only non-constant
columns keeps a block that is constant on this data (cross_finger, one finger) from
shifting the grid."""

README_BLOCKS: Final[tuple[str, ...]] = ("pac_hjorth", "electrode_mean_hjorth", "pdc_hjorth")
"""The dataset README's nine-number reference set."""


@dataclass(frozen=True)
class CvResult:
    """Outer-fold accuracies of one block set."""

    blocks: tuple[str, ...]
    dim: int
    fold_accuracy: tuple[float, ...]

    @property
    def mean(self) -> float:
        return float(np.mean(self.fold_accuracy))

    @property
    def std(self) -> float:
        return float(np.std(self.fold_accuracy))


def descriptor_matrix(
    dataset: RealDataset, config: DescriptorConfig
) -> tuple[npt.NDArray[np.float64], DescriptorExtractor]:
    """Descriptors of every trial under config, as (n_trials, dim)."""
    extractor = DescriptorExtractor(config)
    rows = [trial.descriptor(config) for trial in dataset]
    return np.vstack(rows), extractor


def nested_cv(
    x: npt.NDArray[np.float64],
    y: npt.NDArray[np.int64],
    *,
    folds: int = 5,
    inner_folds: int = 3,
    seed: int = 0,
    n_jobs: int = 1,
) -> tuple[float, ...]:
    """Outer stratified k-fold accuracies, (C, gamma) grid-searched inside each fold.

    Returns one accuracy per outer fold.
    """
    dim = max(1, int(np.count_nonzero(x.std(axis=0) > 0)))
    grid = {
        "svc__C": list(C_GRID),
        "svc__gamma": [f / dim for f in GAMMA_FACTORS],
    }
    inner = StratifiedKFold(inner_folds, shuffle=True, random_state=seed + 1)
    search = GridSearchCV(make_pipeline(StandardScaler(), SVC(kernel="rbf")), grid, cv=inner)
    outer = StratifiedKFold(folds, shuffle=True, random_state=seed)
    scores = cross_val_score(search, x, y, cv=outer, n_jobs=n_jobs)
    return tuple(float(s) for s in scores)


def columns_for(extractor: DescriptorExtractor, blocks: Sequence[str]) -> npt.NDArray[np.int64]:
    """Column indices of the given blocks in an all-block descriptor."""
    return np.flatnonzero(np.isin(np.asarray(extractor.blocks), list(blocks))).astype(np.int64)


def ablation_sets(default: Sequence[str]) -> list[tuple[str, tuple[str, ...]]]:
    """Named block sets: default, minus each default block, plus each other block, references."""

    def ordered(bs: Sequence[str]) -> tuple[str, ...]:
        return tuple(b for b in BLOCKS if b in bs)

    sets: list[tuple[str, tuple[str, ...]]] = [("default", ordered(default))]
    for b in default:
        rest = ordered([d for d in default if d != b])
        if rest:
            sets.append((f"default - {b}", rest))
    for b in BLOCKS:
        if b not in default:
            sets.append((f"default + {b}", ordered([*default, b])))
    sets.append(("paper (method §6)", ordered(PAPER_BLOCKS)))
    sets.append(("README 9-number set", ordered(README_BLOCKS)))
    sets.append(("all blocks", BLOCKS))
    return sets


def score_sets(
    x_all: npt.NDArray[np.float64],
    extractor: DescriptorExtractor,
    y: npt.NDArray[np.int64],
    sets: Sequence[tuple[str, tuple[str, ...]]],
    *,
    seed: int = 0,
    repeats: int = 3,
    n_jobs: int = 1,
    out: TextIO | None = None,
) -> list[tuple[str, CvResult]]:
    """Nested CV of each named block set on columns of an all-block matrix; prints a table.

    Each set is scored by ``repeats`` repetitions of 5-fold CV with shuffling
    seeds seed, seed+1, ...; the spread is over all folds of all repetitions.
    """
    stream = sys.stdout if out is None else out
    print(
        f"| block set | values | 5-fold CV accuracy, {repeats} repetition(s) "
        "(mean ± sd over folds) |",
        file=stream,
    )
    print("|---|---:|---|", file=stream)
    results: list[tuple[str, CvResult]] = []
    for name, blocks in sets:
        cols = columns_for(extractor, blocks)
        acc = tuple(
            a
            for r in range(repeats)
            for a in nested_cv(x_all[:, cols], y, seed=seed + r, n_jobs=n_jobs)
        )
        res = CvResult(blocks, int(cols.size), acc)
        results.append((name, res))
        _print_row(stream, name, res)
    return results


def _print_row(stream: TextIO, name: str, res: CvResult) -> None:
    print(
        f"| {name} | {res.dim} | {100 * res.mean:.1f}% ± {100 * res.std:.1f} |",
        file=stream,
        flush=True,
    )


def evaluate(
    dataset: RealDataset,
    *,
    base_config: DescriptorConfig = DEFAULT_CONFIG,
    ablation: bool = True,
    seed: int = 0,
    repeats: int = 3,
    band_sweep: Sequence[int] = (),
    n_jobs: int = 1,
    out: TextIO | None = None,
) -> list[tuple[str, CvResult]]:
    """Descriptors once with every block, then nested CV on each block set (see score_sets).

    ``band_sweep`` adds the default set with other PAC band counts.
    """
    stream = sys.stdout if out is None else out
    t0 = time.perf_counter()
    x_all, extractor = descriptor_matrix(dataset, replace(base_config, blocks=BLOCKS))
    y = np.asarray(dataset.material, dtype=np.int64)
    print(
        f"descriptors: {x_all.shape[0]} trials x {x_all.shape[1]} values (all blocks) "
        f"in {time.perf_counter() - t0:.1f} s",
        file=stream,
    )
    sets = ablation_sets(base_config.blocks) if ablation else [("default", base_config.blocks)]
    results = score_sets(
        x_all, extractor, y, sets, seed=seed, repeats=repeats, n_jobs=n_jobs, out=stream
    )
    for n_bands in band_sweep:
        config = replace(base_config, pac_bands=n_bands)
        x, ext = descriptor_matrix(dataset, config)
        acc = tuple(
            a for r in range(repeats) for a in nested_cv(x, y, seed=seed + r, n_jobs=n_jobs)
        )
        res = CvResult(config.blocks, ext.dim, acc)
        results.append((f"default, pac_bands={n_bands}", res))
        _print_row(stream, f"default, pac_bands={n_bands}", res)
    print(f"total time {time.perf_counter() - t0:.1f} s", file=stream)
    return results


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; exit 0 on success, 1 on data errors."""
    parser = argparse.ArgumentParser(
        prog="python -m experiments.evaluate_real", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--dataset", type=Path, default=None, help="dataset npz path")
    parser.add_argument("--no-ablation", action="store_true", help="only the default set")
    parser.add_argument("--seed", type=int, default=0, help="first CV shuffling seed")
    parser.add_argument("--repeats", type=int, default=3, help="repetitions of 5-fold CV")
    parser.add_argument(
        "--band-sweep",
        type=int,
        nargs="*",
        default=[],
        metavar="N",
        help="also score the default set with N PAC bands (e.g. 4 8 24)",
    )
    parser.add_argument("--jobs", type=int, default=-1, help="parallel outer folds (-1: all cores)")
    args = parser.parse_args(argv)
    path = args.dataset if args.dataset is not None else default_dataset_path()
    if path is None:
        print(
            "error: real dataset not found; pass --dataset or set BIOTAC_SLIDE_20_50",
            file=sys.stderr,
        )
        return 1
    try:
        dataset = RealDataset.load(path)
        evaluate(
            dataset,
            ablation=not args.no_ablation,
            seed=args.seed,
            repeats=args.repeats,
            band_sweep=tuple(args.band_sweep),
            n_jobs=args.jobs,
        )
    except TextureFeaturesError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
