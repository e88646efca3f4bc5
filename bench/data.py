"""The benchmarks' data: simulated descriptors of the paper's 10 prior and 12 new objects.

Split as in the paper's protocol (docs/method.md §7): priors 30 training and 20 test
trials each, new objects 10 training and 20 test trials each; the default descriptor
(dimension 30), about 20 s to generate.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

PRIOR_OBJECTS: tuple[str, ...] = (
    "red ball", "yellow ball", "rough ball", "orange", "apple", "colorful ball",
    "spongy ball", "pine-apple ball", "string ball", "mirror ball")
NEW_OBJECTS: tuple[str, ...] = (
    "soft sponge", "memory sponge", "toothbrush", "floor brush", "rough star", "soap",
    "spray", "coffee capsule", "paper box", "cream tube", "baby feeder", "metal ruler")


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


def load(seed: int = 0) -> BenchData:
    """Simulated descriptors for the benchmarks (the same seed, the same data)."""
    from texture_features.descriptors import DEFAULT_CONFIG, descriptor_names

    t0 = time.perf_counter()
    return BenchData(_split(PRIOR_OBJECTS, 30, 20, seed), _split(NEW_OBJECTS, 10, 20, seed + 1),
                     descriptor_names(DEFAULT_CONFIG), time.perf_counter() - t0)
