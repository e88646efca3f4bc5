"""The benchmarks' data: simulated descriptors of the paper's 10 prior and 12 new objects.

Split as in the paper's protocol (docs/method.md §7): priors 30 training and 20 test
trials each, new objects 10 training and 20 test trials each. Generated from the
simulator and the default descriptor (dimension 30) in about 20 s; ``cache`` keeps a
copy in results/ for quicker re-runs while developing the harness.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from bench.common import ROOT

PRIOR_OBJECTS: tuple[str, ...] = (
    "red ball", "yellow ball", "rough ball", "orange", "apple", "colorful ball",
    "spongy ball", "pine-apple ball", "string ball", "mirror ball",
)
NEW_OBJECTS: tuple[str, ...] = (
    "soft sponge", "memory sponge", "toothbrush", "floor brush", "rough star", "soap",
    "spray", "coffee capsule", "paper box", "cream tube", "baby feeder", "metal ruler",
)
PRIOR_TRAIN, PRIOR_TEST, NEW_TRAIN, NEW_TEST = 30, 20, 10, 20


@dataclass(frozen=True)
class TrainTest:
    """Training and test descriptors with their labels."""

    X_train: NDArray[np.float64]
    y_train: NDArray[np.str_]
    X_test: NDArray[np.float64]
    y_test: NDArray[np.str_]


@dataclass(frozen=True)
class BenchData:
    """Prior and new-task splits (raw descriptors, not standardised)."""

    prior: TrainTest
    new: TrainTest
    names: tuple[str, ...]
    seconds_to_generate: float


def _split(objects: tuple[str, ...], n_train: int, n_test: int, seed: int) -> TrainTest:
    from experiments.datasets import simulated_descriptors

    X, labels, _ = simulated_descriptors(objects, n_train + n_test, seed)
    y = np.asarray(labels, dtype=np.str_)
    train = np.arange(X.shape[0]) % (n_train + n_test) < n_train
    return TrainTest(X[train], y[train], X[~train], y[~train])


def load(seed: int = 0, cache: bool = False) -> BenchData:
    """Simulated descriptors for the benchmarks, regenerated unless ``cache`` finds a copy."""
    from texture_features.descriptors import DEFAULT_CONFIG, descriptor_names

    path = ROOT / "results" / f".bench-descriptors-{seed}.npz"
    parts = [f.name for f in fields(TrainTest)]
    if cache and path.is_file():
        with np.load(path, allow_pickle=False) as z:
            prior, new = (TrainTest(*(z[f"{s}_{f}"] for f in parts)) for s in ("prior", "new"))
            return BenchData(prior, new, tuple(str(n) for n in z["names"]), float(z["seconds"]))
    t0 = time.perf_counter()
    data = BenchData(_split(PRIOR_OBJECTS, PRIOR_TRAIN, PRIOR_TEST, seed),
                     _split(NEW_OBJECTS, NEW_TRAIN, NEW_TEST, seed + 1),
                     descriptor_names(DEFAULT_CONFIG), time.perf_counter() - t0)
    if cache:
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(path, names=np.asarray(data.names), seconds=np.asarray(data.seconds_to_generate),
                 **{f"{s}_{f}": getattr(getattr(data, s), f) for s in ("prior", "new")
                    for f in parts})
    return data
