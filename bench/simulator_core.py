"""Core simulator speed: whole trials (5 BioTacs, 2.2 kHz PAC, joints) and the 100 Hz stream.

Simulated seconds per process CPU second (real time is 1x), so other load on the machine
does not count against the simulator; ExplorationScheduler.tick (the stream including its
trials) bounds the node's time_scale from the library side.
"""

# ruff: noqa: RUF001 -- the records are typeset (multiplication sign)

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np
from biotac_driver_sim.objects import shipped_library
from biotac_driver_sim.stream import ExplorationScheduler
from biotac_driver_sim.synthesis import DEFAULT_CONFIG, generate_trial

from experiments.records import Record, num

GOAL_X_REALTIME = 50.0


def run(rounds: int = 5, ticks: int = 5000, seed: int = 0) -> dict[str, Any]:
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
    x_wall = trial_s * rounds * len(library) / wall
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
         "× real time": f"{num(x)}× (best round {num(best)}×, wall {num(x_wall)}×)"},
        {"What": "ExplorationScheduler.tick (100 Hz stream incl. trials)",
         "Simulated": "10 ms of stream", "Cost": f"{num(1e6 * tick_s)} µs CPU",
         "× real time": f"{num(0.01 / tick_s)}×"}]}
