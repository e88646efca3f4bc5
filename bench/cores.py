"""The core computations on process CPU time (their cost whatever else runs on the machine;
wall batches are shown too): the simulator's trials and scheduler tick, and the descriptor
beside a textbook numpy Hjorth of the same window, the least any Hjorth descriptor costs.
"""

# ruff: noqa: RUF001 -- the records are typeset (multiplication sign)

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np
import texture_features.descriptors as fd
from biotac_driver_sim.objects import shipped_library
from biotac_driver_sim.stream import ExplorationScheduler
from biotac_driver_sim.synthesis import DEFAULT_CONFIG, generate_trial
from numpy.typing import NDArray
from tactile_common.layout import ELECTRODES, FRAME_RATE_HZ, PAC, PAC_RATE_HZ

from bench.common import timed_each
from experiments.records import Record, num

GOAL_X_REALTIME = 50.0
GOAL_MS = 1.0


def simulator(rounds: int = 5, ticks: int = 5000, seed: int = 0) -> dict[str, Any]:
    """generate_trial over every shipped object per round (goal on the median round), and ticks."""
    library, rng = shipped_library(), np.random.default_rng(seed)
    generate_trial(library["rough ball"], rng)  # warm-up: caches, imports
    per_trial, wall = [], 0.0
    for _ in range(rounds):
        w0, c0 = time.perf_counter(), time.process_time()
        for name in library.names():
            generate_trial(library[name], rng)
        per_trial.append((time.process_time() - c0) / len(library))
        wall += time.perf_counter() - w0
    trial_s = DEFAULT_CONFIG.sliding_duration_s
    x, best = trial_s / statistics.median(per_trial), trial_s / min(per_trial)
    scheduler = ExplorationScheduler(library, seed=seed)
    for name in library.names():
        scheduler.request(name, 2)
    scheduler.tick()
    c0 = time.process_time()
    for _ in range(ticks):
        scheduler.tick()
    tick_s = (time.process_time() - c0) / ticks
    return {"records": [Record(
        "Simulator core, 5 fingers", f"≥ {num(GOAL_X_REALTIME)}× real time",
        f"{num(x)}× real time (CPU, median round)", "real time (1×)", f"{num(x)}×",
        x >= GOAL_X_REALTIME).row()], "table": [
        {"What": "generate_trial (whole trial, 5 BioTacs, joints)",
         "Simulated": f"{num(trial_s)} s trial",
         "Cost": f"{num(1e3 * statistics.median(per_trial))} ms CPU (median round)",
         "× real time": f"{num(x)}× (best round {num(best)}×, "
                        f"wall {num(trial_s * rounds * len(library) / wall)}×)"},
        {"What": "ExplorationScheduler.tick (100 Hz stream incl. trials)",
         "Simulated": "10 ms of stream", "Cost": f"{num(1e6 * tick_s)} µs CPU",
         "× real time": f"{num(0.01 / tick_s)}×"}]}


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


def descriptor(reps: int = 200, frames: int = 800, seed: int = 0) -> dict[str, Any]:
    """ms per trial per finger for each configuration and finger count, with the floor: a
    warm-up call, then batches of 10 calls (best and median wall batch, mean CPU)."""
    rng = np.random.default_rng(seed)
    rows: list[dict[str, Any]] = []
    for label, config in (("default", fd.DEFAULT_CONFIG), ("textbook Hjorth (floor)", None),
                          ("all blocks", fd.DescriptorConfig(fd.BLOCKS))):
        for fingers in (1, 2):
            w = np.rint(rng.uniform(0, 4095, size=(frames, fingers, 44)))

            def ten(_: int, w: NDArray[np.float64] = w, c: fd.DescriptorConfig | None = config
                    ) -> None:
                for _ in range(10):
                    textbook_hjorth(w) if c is None else fd.compute_descriptor(w, c)

            ten(0)
            batches, cpu0 = max(1, reps // 10), time.process_time()
            walls = [t / 10 for t in timed_each(ten, range(batches))]
            cpu = (time.process_time() - cpu0) / (batches * 10)
            rows.append({"blocks": label, "fingers": fingers, "CPU": 1e3 * cpu / fingers,
                         "best wall batch": 1e3 * min(walls) / fingers,
                         "median wall batch": 1e3 * statistics.median(walls) / fingers})
    floor = {r["fingers"]: r["CPU"] for r in rows if r["blocks"].startswith("textbook")}
    for r in rows:
        r["CPU over the floor"] = f"{num(r['CPU'] / floor[r['fingers']])}×"
    worst = max((r for r in rows if r["blocks"] == "default"), key=lambda r: r["CPU"])
    return {"frames": frames, "trial_s": frames / FRAME_RATE_HZ, "reps": reps, "table": rows,
            "records": [Record(
                "Descriptor core, 8 s trial", f"≤ {num(GOAL_MS)} ms per trial per finger",
                f"{num(worst['CPU'])} ms CPU (best wall batch {num(worst['best wall batch'])} "
                f"ms; {worst['fingers']} finger, default blocks)",
                f"textbook numpy Hjorth of PAC + electrodes: {num(floor[worst['fingers']])} ms",
                f"{num(worst['CPU'] / floor[worst['fingers']])}× the floor",
                worst["CPU"] <= GOAL_MS).row()]}
