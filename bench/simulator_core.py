"""Core simulator speed: trial generation as a multiple of real time, 5 fingers (goal >= 50x).

Run alone: ``python -m bench.bench_simulator_core``. Generates whole trials (all five
BioTacs, 2.2 kHz PAC, joints) for every shipped object with generate_trial and reports
simulated seconds per CPU second (real time is the reference, 1x); also times the
100 Hz stream (ExplorationScheduler.tick) including its trials, which bounds the node's
time_scale from the library side. Times are process CPU time, so other load on the
machine does not count against the simulator; wall time is reported too.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from biotac_driver_sim.objects import shipped_library
from biotac_driver_sim.stream import ExplorationScheduler
from biotac_driver_sim.synthesis import DEFAULT_CONFIG, generate_trial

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
    """Both measurements, with the goal verdict (median round against 50x)."""
    gen = generation_speed(rounds, seed)
    return {
        "generate_trial": gen,
        "stream_tick": stream_speed(ticks, seed),
        "goal_x_realtime": GOAL_X_REALTIME,
        "goal_met": gen["x_realtime_median"] >= GOAL_X_REALTIME,
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Print the benchmark; exit 0 (the goal is reported, not enforced)."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5, help="rounds over all 22 objects")
    parser.add_argument("--ticks", type=int, default=5000, help="stream ticks to time")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    res = run(args.rounds, args.ticks, args.seed)
    gen, st = res["generate_trial"], res["stream_tick"]
    print(f"generate_trial, {gen['trial_s']:g} s trials, 5 fingers, "
          f"{int(gen['trials'])} trials over 22 objects:")
    print(f"  CPU per trial: best round {gen['cpu_ms_per_trial_best']:.2f} ms, "
          f"median round {gen['cpu_ms_per_trial_median']:.2f} ms")
    print(f"  speed: {gen['x_realtime_best']:.0f}x real time (best round), "
          f"{gen['x_realtime_median']:.0f}x (median), {gen['x_realtime_wall']:.0f}x by wall clock"
          f" — goal >= {GOAL_X_REALTIME:.0f}x: {'met' if res['goal_met'] else 'NOT met'}")
    print(f"stream (ExplorationScheduler.tick, trials included): {st['us_per_tick']:.0f} us per "
          f"tick = {st['x_realtime']:.0f}x real time at 100 Hz")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
