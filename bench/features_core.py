"""Core descriptor time per trial per finger for an 8 s trial (800 random frames, ADC counts).

compute_descriptor with the default and all blocks, 1 and 2 sliding fingers, beside a
textbook numpy Hjorth of PAC and the 19 electrodes (``np.var`` of the signal and its
differences), the least any Hjorth descriptor of the window must compute. The goal is
checked on CPU time (the computation's cost whatever else runs); wall batches are shown too.
"""

# ruff: noqa: RUF001 -- the records are typeset (multiplication sign)

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import texture_features.descriptors as fd
from numpy.typing import NDArray
from tactile_common.layout import ELECTRODES, FRAME_RATE_HZ, PAC, PAC_RATE_HZ

from bench.common import profile
from experiments.records import Record, num

GOAL_MS = 1.0


def textbook_hjorth(window: NDArray[np.float64]) -> NDArray[np.float64]:
    """The paper's Hjorth numbers by direct numpy, per finger, averaged: the floor."""
    out = []
    for f in range(window.shape[1]):
        row = []
        for sig, rate in ((window[:, f, PAC].reshape(-1), PAC_RATE_HZ),
                          (window[:, f, ELECTRODES].T, FRAME_RATE_HZ)):
            d1 = np.diff(sig, axis=-1) * rate
            v0, v1, v2 = (np.var(s, axis=-1) for s in (sig, d1, np.diff(d1, axis=-1) * rate))
            mob, mob1 = np.sqrt(v1 / v0), np.sqrt(v2 / v1)
            row += [np.mean(v0), np.mean(mob), np.mean(mob1 / mob)]
        out.append(row)
    means: NDArray[np.float64] = np.mean(np.asarray(out), axis=0)
    return means


def time_per_call(fn: Callable[[], object], reps: int) -> tuple[float, float, float]:
    """(best wall, median wall, mean CPU) seconds per call, batches of 10 after a warm-up."""
    fn()
    times, batches, cpu0 = [], max(1, reps // 10), time.process_time()
    for _ in range(batches):
        t0 = time.perf_counter()
        for _ in range(10):
            fn()
        times.append((time.perf_counter() - t0) / 10)
    return min(times), statistics.median(times), (time.process_time() - cpu0) / (batches * 10)


def run(reps: int = 200, frames: int = 800, seed: int = 0) -> dict[str, Any]:
    """ms per trial per finger for each configuration and finger count, with the floor."""
    rng = np.random.default_rng(seed)
    rows: list[dict[str, Any]] = []
    for label, config in (("default", fd.DEFAULT_CONFIG), ("textbook Hjorth (floor)", None),
                          ("all blocks", fd.DescriptorConfig(fd.BLOCKS))):
        for fingers in (1, 2):
            w = np.rint(rng.uniform(0, 4095, size=(frames, fingers, 44)))

            def call(w: NDArray[np.float64] = w, config: fd.DescriptorConfig | None = config
                     ) -> object:
                return textbook_hjorth(w) if config is None else fd.compute_descriptor(w, config)

            best, median, cpu = (t / fingers * 1e3 for t in time_per_call(call, reps))
            rows.append({"blocks": label, "fingers": fingers, "CPU": cpu,
                         "best wall batch": best, "median wall batch": median})
    floor = {r["fingers"]: r["CPU"] for r in rows if r["blocks"].startswith("textbook")}
    for r in rows:
        r["CPU over the floor"] = f"{num(r['CPU'] / floor[r['fingers']])}×"
    worst = max((r for r in rows if r["blocks"] == "default"), key=lambda r: r["CPU"])
    w1 = np.rint(rng.uniform(0, 4095, size=(frames, 1, 44)))
    return {"frames": frames, "trial_s": frames / FRAME_RATE_HZ, "reps": reps, "table": rows,
            "profile": profile(lambda: fd.compute_descriptor(w1, fd.DEFAULT_CONFIG), 100, 8),
            "records": [Record(
                "Descriptor core, 8 s trial", f"≤ {num(GOAL_MS)} ms per trial per finger",
                f"{num(worst['CPU'])} ms CPU (best wall batch {num(worst['best wall batch'])} "
                f"ms; {worst['fingers']} finger, default blocks)",
                f"textbook numpy Hjorth of PAC + electrodes: {num(floor[worst['fingers']])} ms",
                f"{num(worst['CPU'] / floor[worst['fingers']])}× the floor",
                worst["CPU"] <= GOAL_MS).row()]}
