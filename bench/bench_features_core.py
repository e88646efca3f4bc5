"""Core descriptor time per trial per finger for an 8 s trial (goal <= 1 ms).

Run: PYTHONPATH=src/biotac_driver_sim:src/texture_features python bench/bench_features_core.py
Times compute_descriptor on random 800-frame windows in ADC counts, for the
default block set and for all blocks, with 1 and 2 sliding fingers; prints the
time per call divided by the number of fingers: best wall-clock batch (the
figure checked against the goal), median batch, and mean CPU time.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

try:
    from texture_features.descriptors import (
        BLOCKS,
        DEFAULT_CONFIG,
        DescriptorConfig,
        compute_descriptor,
    )
except ImportError:  # run from a checkout without PYTHONPATH
    root = Path(__file__).resolve().parents[1] / "src"
    sys.path[:0] = [str(root / "biotac_driver_sim"), str(root / "texture_features")]
    from texture_features.descriptors import (
        BLOCKS,
        DEFAULT_CONFIG,
        DescriptorConfig,
        compute_descriptor,
    )

GOAL_MS = 1.0


def time_per_call(
    window: np.ndarray, config: DescriptorConfig, reps: int
) -> tuple[float, float, float]:
    """(best wall, median wall, mean CPU) seconds per call, batches of 10 after a warm-up.

    The best wall-clock batch is the cost without interference from other
    processes; the median shows what the machine gave meanwhile; the CPU time
    (process_time) excludes time spent descheduled on a loaded machine.
    """
    compute_descriptor(window, config)
    times = []
    cpu0 = time.process_time()
    batches = max(1, reps // 10)
    for _ in range(batches):
        t0 = time.perf_counter()
        for _ in range(10):
            compute_descriptor(window, config)
        times.append((time.perf_counter() - t0) / 10)
    cpu = (time.process_time() - cpu0) / (batches * 10)
    return min(times), statistics.median(times), cpu


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=200)
    parser.add_argument("--frames", type=int, default=800, help="frames per trial (8 s)")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    ok = True
    print(f"descriptor core, {args.frames} frames ({args.frames / 100:.0f} s trial)")
    for label, config in (("default", DEFAULT_CONFIG), ("all blocks", DescriptorConfig(BLOCKS))):
        for n_fingers in (1, 2):
            w = np.rint(rng.uniform(0, 4095, size=(args.frames, n_fingers, 44)))
            best, median, cpu = (t / n_fingers * 1e3 for t in time_per_call(w, config, args.reps))
            mark = "ok" if best <= GOAL_MS else "over goal"
            if label == "default":
                ok &= best <= GOAL_MS
            print(
                f"  {label:10s} {n_fingers} finger(s): {best:.3f} ms per trial per finger "
                f"(median wall {median:.3f}, CPU {cpu:.3f}; goal <= {GOAL_MS} ms: {mark})"
            )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
