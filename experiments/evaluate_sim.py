"""The descriptor on simulated trials: finite, fixed-size, and how well it separates objects.

Simulated trials slide two fingers drawn at random per trial (the real data
have one), so this is where the finger-count independence and the
cross-finger block are exercised. Same classifier protocol as evaluate_real.

Run: ``python -m experiments.evaluate_sim [--trials 20] [--seed 0]``
(needs biotac_driver_sim's synthesis module).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

import numpy as np
from tactile_common.layout import finger_index
from texture_features.descriptors import (
    BLOCKS,
    DEFAULT_CONFIG,
    DescriptorConfig,
    DescriptorExtractor,
    compute_descriptor,
)

from experiments.evaluate_real import ablation_sets, score_sets


def simulated_matrix(
    n_trials: int, seed: int, config: DescriptorConfig
) -> tuple[np.ndarray, np.ndarray, int]:
    """(descriptors, object index, number of distinct sliding-finger sets) for every object."""
    # imported here: the rest of the package needs only tactile_common.layout
    from biotac_driver_sim.objects import shipped_library
    from biotac_driver_sim.synthesis import generate_trial

    library = shipped_library()
    rng = np.random.default_rng(seed)
    rows, labels, finger_sets = [], [], set()
    for k, name in enumerate(library.names()):
        for _ in range(n_trials):
            trial = generate_trial(library[name], rng)
            cols = [finger_index(f) for f in trial.sliding_fingers]
            finger_sets.add(tuple(cols))
            window = trial.frames[:, cols].astype(np.float64)
            rows.append(compute_descriptor(window, config, context=f"{name} trial"))
            labels.append(k)
    return np.vstack(rows), np.asarray(labels, dtype=np.int64), len(finger_sets)


def main(argv: Sequence[str] | None = None) -> int:
    """Print the ablation table on simulated trials; exit 0."""
    parser = argparse.ArgumentParser(
        prog="python -m experiments.evaluate_sim", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--trials", type=int, default=20, help="trials per object")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=1, help="repetitions of 5-fold CV")
    parser.add_argument("--jobs", type=int, default=-1, help="parallel outer folds")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    full = DescriptorConfig(blocks=BLOCKS)
    x, y, n_sets = simulated_matrix(args.trials, args.seed, full)
    print(
        f"simulated: {x.shape[0]} trials of {np.unique(y).size} objects, "
        f"{n_sets} distinct sliding-finger pairs, {x.shape[1]} values, all finite: "
        f"{bool(np.isfinite(x).all())} ({time.perf_counter() - t0:.1f} s)"
    )
    score_sets(
        x,
        DescriptorExtractor(full),
        y,
        ablation_sets(DEFAULT_CONFIG.blocks),
        seed=args.seed,
        repeats=args.repeats,
        n_jobs=args.jobs,
    )
    print(f"total time {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
