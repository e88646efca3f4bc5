"""Core simulator speed: trial generation as a multiple of real time, 5 fingers.

Generates whole trials (all five
BioTacs, 2.2 kHz PAC, joints) for every shipped object with generate_trial and reports
simulated seconds per CPU second (real time is the reference, 1x); also times the
100 Hz stream (ExplorationScheduler.tick) including its trials, which bounds the node's
time_scale from the library side. Times are process CPU time, so other load on the
machine does not count against the simulator; wall time is reported too.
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


def generation_speed(rounds: int, seed: int) -> dict[str, float]:
    """Real-time multiple of generate_trial over all objects, best and median round."""
    library = shipped_library()
    rng = np.random.default_rng(seed)
    generate_trial(library["rough ball"], rng)  # warm-up: caches, imports
    duration = DEFAULT_CONFIG.sliding_duration_s
    per_round: list[float] = []
    wall_total = cpu_total = 0.0
    for _ in range(rounds):
        w0, c0 = time.perf_counter(), time.process_time()
        for name in library.names():
            generate_trial(library[name], rng)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        wall_total += wall
        cpu_total += cpu
        per_round.append(cpu / len(library))
    n_trials = rounds * len(library)
    return {
        "trials": float(n_trials),
        "trial_s": duration,
        "cpu_ms_per_trial_best": 1e3 * min(per_round),
        "cpu_ms_per_trial_median": 1e3 * statistics.median(per_round),
        "x_realtime_best": duration / min(per_round),
        "x_realtime_median": duration / statistics.median(per_round),
        "x_realtime_wall": duration * n_trials / wall_total,
    }


def stream_speed(n_ticks: int, seed: int) -> dict[str, float]:
    """Ticks per CPU second of a busy stream (trials back to back, 1 s rest between)."""
    library = shipped_library()
    scheduler = ExplorationScheduler(library, seed=seed)
    for name in library.names():
        scheduler.request(name, 2)
    scheduler.tick()
    c0 = time.process_time()
    for _ in range(n_ticks):
        scheduler.tick()
    cpu = time.process_time() - c0
    return {"ticks": float(n_ticks), "us_per_tick": 1e6 * cpu / n_ticks,
            "x_realtime": n_ticks / 100.0 / cpu}


def run(rounds: int = 5, ticks: int = 5000, seed: int = 0) -> dict[str, Any]:
    """Both measurements; the goal is checked on the median round."""
    gen, st = generation_speed(rounds, seed), stream_speed(ticks, seed)
    x = gen["x_realtime_median"]
    return {"generate_trial": gen, "stream_tick": st, "records": [Record(
        "Simulator core, 5 fingers", f"≥ {num(GOAL_X_REALTIME)}× real time",
        f"{num(x)}× real time (CPU, median round)", "real time (1×)", f"{num(x)}×",
        x >= GOAL_X_REALTIME).row()], "table": [
        {"What": "generate_trial (whole trial, 5 BioTacs, joints)",
         "Simulated": f"{num(gen['trial_s'])} s trial",
         "Cost": f"{num(gen['cpu_ms_per_trial_median'])} ms CPU (median round)",
         "× real time": f"{num(x)}× (best round {num(gen['x_realtime_best'])}×, wall "
                        f"{num(gen['x_realtime_wall'])}×)"},
        {"What": "ExplorationScheduler.tick (100 Hz stream incl. trials)",
         "Simulated": "10 ms of stream", "Cost": f"{num(st['us_per_tick'])} µs CPU",
         "× real time": f"{num(st['x_realtime'])}×"}]}
