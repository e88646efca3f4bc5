"""Core descriptor time per trial per finger for an 8 s trial (goal <= 1 ms).

Run alone: ``python -m bench.bench_features_core``. Times compute_descriptor on random
800-frame windows in ADC counts, for the default block set and for all blocks, with 1
and 2 sliding fingers, and divides the time per call by the number of fingers. The
floor beside it is a textbook numpy Hjorth of PAC and the 19 electrodes (``np.var`` of
the signal and its first and second differences), the least any Hjorth descriptor of
the same window must compute. Reported per configuration: best wall-clock batch (the
cost without interference), median batch, and mean CPU time; the goal is checked on
the CPU time (the cost of the computation, whatever else runs on the machine).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tactile_common.layout import ELECTRODES, FRAME_RATE_HZ, PAC, PAC_RATE_HZ
from texture_features.descriptors import (
    BLOCKS,
    DEFAULT_CONFIG,
    DescriptorConfig,
    compute_descriptor,
)

from bench.common import profile

GOAL_MS = 1.0


def textbook_hjorth(window: NDArray[np.float64]) -> NDArray[np.float64]:
    """The paper's Hjorth numbers by direct numpy, per finger, averaged: the floor."""
    out = []
    for f in range(window.shape[1]):
        pac = window[:, f, PAC].reshape(-1)
        ele = window[:, f, ELECTRODES].T
        row = []
        for sig, rate in ((pac, PAC_RATE_HZ), (ele, FRAME_RATE_HZ)):
            d1 = np.diff(sig, axis=-1) * rate
            d2 = np.diff(d1, axis=-1) * rate
            v0, v1, v2 = (np.var(s, axis=-1) for s in (sig, d1, d2))
            mob, mob1 = np.sqrt(v1 / v0), np.sqrt(v2 / v1)
            row += [np.mean(v0), np.mean(mob), np.mean(mob1 / mob)]
        out.append(row)
    means: NDArray[np.float64] = np.mean(np.asarray(out), axis=0)
    return means


def time_per_call(fn: Callable[[], object], reps: int) -> tuple[float, float, float]:
    """(best wall, median wall, mean CPU) seconds per call, batches of 10 after a warm-up.

    The best wall-clock batch is the cost without interference from other
    processes; the median shows what the machine gave meanwhile; the CPU time
    (process_time) excludes time spent descheduled on a loaded machine.
    """
    fn()
    times = []
    cpu0 = time.process_time()
    batches = max(1, reps // 10)
    for _ in range(batches):
        t0 = time.perf_counter()
        for _ in range(10):
            fn()
        times.append((time.perf_counter() - t0) / 10)
    cpu = (time.process_time() - cpu0) / (batches * 10)
    return min(times), statistics.median(times), cpu


def run(reps: int = 200, frames: int = 800, seed: int = 0) -> dict[str, Any]:
    """ms per trial per finger for each configuration and finger count, with the floor."""
    rng = np.random.default_rng(seed)
    rows: list[dict[str, Any]] = []
    for label, config in (("default", DEFAULT_CONFIG), ("all blocks", DescriptorConfig(BLOCKS)),
                          ("textbook Hjorth (floor)", None)):
        for n_fingers in (1, 2):
            w = np.rint(rng.uniform(0, 4095, size=(frames, n_fingers, 44)))

            def call(w: NDArray[np.float64] = w, config: DescriptorConfig | None = config
                     ) -> object:
                return textbook_hjorth(w) if config is None else compute_descriptor(w, config)

            best, median, cpu = (t / n_fingers * 1e3 for t in time_per_call(call, reps))
            rows.append({"config": label, "fingers": n_fingers, "best_ms": best,
                         "median_ms": median, "cpu_ms": cpu})
    floor = {r["fingers"]: r["best_ms"] for r in rows if r["config"].startswith("textbook")}
    for r in rows:
        r["over_floor"] = r["best_ms"] / floor[r["fingers"]]
    default_cpu = max(r["cpu_ms"] for r in rows if r["config"] == "default")
    w1 = np.rint(rng.uniform(0, 4095, size=(frames, 1, 44)))
    return {"frames": frames, "trial_s": frames / FRAME_RATE_HZ, "reps": reps, "rows": rows,
            "goal_ms": GOAL_MS, "goal_met": default_cpu <= GOAL_MS,
            "profile_default_1_finger": profile(lambda: compute_descriptor(w1, DEFAULT_CONFIG),
                                                100, "texture_features/")}


def main(argv: list[str] | None = None) -> int:
    """Print the table; exit 1 when the default set misses the goal."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--reps", type=int, default=200)
    parser.add_argument("--frames", type=int, default=800, help="frames per trial (8 s)")
    args = parser.parse_args(argv)
    res = run(args.reps, args.frames)
    print(f"descriptor core, {args.frames} frames ({res['trial_s']:.0f} s trial)")
    for r in res["rows"]:
        print(f"  {r['config']:24s} {r['fingers']} finger(s): {r['best_ms']:.3f} ms per trial "
              f"per finger (median wall {r['median_ms']:.3f}, CPU {r['cpu_ms']:.3f}; "
              f"{r['over_floor']:.1f}x the floor)")
    print(f"goal <= {GOAL_MS} ms CPU for the default set: "
          f"{'met' if res['goal_met'] else 'NOT met'}")
    return 0 if res["goal_met"] else 1


if __name__ == "__main__":
    sys.exit(main())
