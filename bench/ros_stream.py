"""The simulator's /rh/tactile stream and the feature node, beside trivial nodes as floors.

``simulator_stream``: rate, jitter and CPU at time_scale 1 beside a trivial 100 Hz
publisher, counted by a sensor-QoS subscriber from gaps in the header stamps (a RELIABLE
probe shows such a reader is not matched with the best-effort stream at all).
``time_scale_sweep``: the highest time_scale delivered without loss.
``descriptor_latency``: trial end -> descriptor for the feature node as shipped and with
grace_s 0, and its CPU beside a do-nothing subscriber.
"""

# ruff: noqa: RUF001 -- the records are typeset (multiplication sign, sigma)

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from tactile_common.qos import EVENT_QOS
from texture_features.messages import stamp_to_ns

from bench.common import quantiles, ratio, rss_mb
from bench.ros_bench import DESCRIPTOR_TOPIC, Graph
from experiments.records import Record, num, pct

GOAL_RATE_HZ, GOAL_RATE_TOLERANCE_HZ = 100.0, 2.0
GOAL_DESCRIPTOR_LATENCY_MS = 20.0
SCALES: tuple[float, ...] = (2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 50.0, 100.0)
"""time_scale values tried, in order, until two in a row are not sustained."""
NOGRACE_NODE = "texture_features_nograce"
STREAM_ROWS = {"rate_hz": "rate (Hz)", "interval_ms_std": "interval σ (ms)",
               "interval_ms_p99_abs_dev": "p99 of abs(interval − 10 ms) (ms)",
               "lateness_ms_p99": "receipt − stamp, p99 (ms)", "lost": "frames lost (stamp gaps)",
               "publisher_cpu_share": "publisher CPU (share of one core)",
               "subscriber_cpu_share": "bench subscriber CPU",
               "publisher_rss_mb": "publisher RSS (MB)"}


def _measure_stream(g: Graph, proc: Any, topic: str, window_s: float,
                    probe: dict[str, int] | None = None) -> dict[str, Any]:
    """After the first message and a 1 s warm-up, record ``window_s`` with the publisher's CPU:
    rate, receipt jitter, lateness against the stamp, frames lost (stamp gaps, 10 ms a frame);
    ``probe`` counts what a RELIABLE subscriber of the same topic gets (and its QoS events)."""
    from rclpy.event_handler import SubscriptionEventCallbacks

    from tactile_interfaces.msg import BiotacAll

    got: list[tuple[int, int, int]] = []  # (receipt monotonic, stamp, receipt wall) in ns

    def on_incompatible(info: Any) -> None:
        if probe is not None:
            probe["incompatible_qos_events"] = int(info.total_count)

    with g.session():
        g.subscribe(BiotacAll, topic, lambda m: got.append(
            (time.monotonic_ns(), stamp_to_ns(m.header.stamp), time.time_ns())))
        if probe is not None:
            g.subscribe(BiotacAll, topic, lambda _m: probe.__setitem__(
                "received", probe["received"] + 1), EVENT_QOS,
                event_callbacks=SubscriptionEventCallbacks(incompatible_qos=on_incompatible))
        g.client.spin_until(lambda: len(got) > 0, 60.0, f"first message on {topic}")
        g.client.spin_for(1.0, 0.005)
        got.clear()
        if probe is not None:
            probe["received"] = 0
        cpu0 = time.process_time()
        cpu = g.cpu_window({"publisher_cpu_share": proc},
                           lambda: g.client.spin_for(window_s, 0.005))
        cpu["subscriber_cpu_share"] = (time.process_time() - cpu0) / cpu.pop("window_s")
        out = {**cpu, "publisher_rss_mb": rss_mb(proc.pid)}
    if len(got) < 3:
        return {**out, "received": float(len(got)), "rate_hz": 0.0, "lost": float("nan"),
                "sim_seconds_per_wall_second": 0.0}
    recv, stamps, wall_ns = np.asarray(got, np.int64).T
    wall = (recv[-1] - recv[0]) / 1e9
    dt, ds = np.diff(recv) / 1e6, np.diff(stamps)
    return {**out, "rate_hz": (recv.size - 1) / wall, "interval_ms_std": float(np.std(dt)),
            "interval_ms_p99_abs_dev": float(np.percentile(np.abs(dt - 10.0), 99)),
            "lateness_ms_p99": float(np.percentile((wall_ns - stamps) / 1e6, 99)),
            "sim_seconds_per_wall_second": float((stamps[-1] - stamps[0]) / 1e9 / wall),
            "lost": float(np.sum(np.maximum(np.rint(ds[ds > 0] / 1e7) - 1, 0)))}


def _sim(g: Graph, scale: float, window_s: float, probe: dict[str, int] | None = None
         ) -> dict[str, Any]:
    """The simulator exploring at ``scale``, measured on /rh/tactile."""
    with g.session():
        sim = g.node_proc("biotac_driver_sim", "biotac_sim_node", {
            "explore_objects": ["rough ball", "spray", "soap"], "trials_per_object": 1000,
            "time_scale": scale})
        return _measure_stream(g, sim, "/rh/tactile", window_s, probe)


def simulator_stream(g: Graph, window_s: float) -> dict[str, Any]:
    """The simulator at time_scale 1 beside the trivial 100 Hz publisher (the floor)."""
    probe = {"received": 0, "incompatible_qos_events": 0}
    s = _sim(g, 1.0, window_s, probe)
    with g.session():
        f = _measure_stream(g, g.helper("pub"), "/bench/tactile", window_s)
    cpu, jitter = (ratio(s[k], f[k]) for k in ("publisher_cpu_share", "interval_ms_std"))
    return {
        "simulator": {"window_s": window_s}, "reliable_subscriber": probe,
        "table": [{"": label, "biotac_sim_node": pct(s[k]) if "cpu" in k else s[k],
                   "trivial 100 Hz publisher (floor)": pct(f[k]) if "cpu" in k else f[k]}
                  for k, label in STREAM_ROWS.items()],
        "records": [
            Record("Simulator /rh/tactile at time_scale 1",
                   f"{num(GOAL_RATE_HZ)} ± {num(GOAL_RATE_TOLERANCE_HZ)} Hz",
                   f"{num(s['rate_hz'])} Hz, interval σ {num(s['interval_ms_std'])} ms, "
                   f"lost {num(s['lost'])}", f"trivial 100 Hz publisher: {num(f['rate_hz'])} "
                   f"Hz, σ {num(f['interval_ms_std'])} ms", f"jitter {num(jitter)}× the floor",
                   abs(s["rate_hz"] - GOAL_RATE_HZ) <= GOAL_RATE_TOLERANCE_HZ).row(),
            Record("Simulator CPU at 100 Hz", "–", f"{pct(s['publisher_cpu_share'])} of one core",
                   f"trivial publisher {pct(f['publisher_cpu_share'])}", f"{num(cpu)}×").row()]}


def time_scale_sweep(g: Graph, window_s: float) -> dict[str, Any]:
    """The highest time_scale below which every tested one was sustained: no stamp gaps and
    the stamps advance at >= 98 % of time_scale x wall time; stops after two misses in a row."""
    highest, misses, missed = 0.0, 0, False
    for scale in SCALES:
        r = _sim(g, scale, window_s)
        sustained = r["lost"] == 0 and r["sim_seconds_per_wall_second"] >= 0.98 * scale
        missed, misses = missed or not sustained, 0 if sustained else misses + 1
        highest = highest if missed else scale
        if misses == 2:
            break
    return {"highest_sustained": highest, "records": [Record(
        "Highest time_scale without loss", "–",
        f"{num(highest)}× (sensor-QoS subscriber, no stamp gaps)", "time_scale 1",
        f"{num(highest)}×").row()]}


def descriptor_latency(g: Graph, max_wait_s: float, n_trials: int,
                       trigger_ms: float | None) -> dict[str, Any]:
    """Trial end → descriptor, for the feature node as shipped and with grace_s 0; CPU shares.

    Latency: from the bench client's receipt of the trial's end event to its receipt of the
    descriptor. The simulator runs short trials (1 s slides, 0.3 s rest) at time_scale 1;
    the do-nothing sensor-QoS subscriber beside them is the CPU floor of reading the stream;
    ``trigger_ms`` (a Trigger round trip) is the floor of one hop.
    """
    from tactile_interfaces.msg import ExplorationTrial, TextureDescriptor

    ends: dict[int, int] = {}  # trial id -> receipt of its end event
    got: dict[str, dict[int, int]] = {"shipped": {}, "grace_0": {}}

    def on_trial(msg: Any) -> None:
        if msg.phase == ExplorationTrial.PHASE_END:
            ends[int(msg.trial_id)] = time.time_ns()

    def on_descriptor(arrivals: dict[int, int]) -> Callable[[Any], None]:
        return lambda msg: arrivals.__setitem__(int(msg.trial_id), time.time_ns())

    def until_enough() -> None:
        while len(got["shipped"]) - first < n_trials and time.monotonic() < deadline:
            g.client.executor.spin_once(timeout_sec=0.005)
        g.client.spin_for(0.3, 0.005)

    with g.session():
        g.subscribe(ExplorationTrial, "/exploration/trial", on_trial, EVENT_QOS)
        for arrivals, topic in ((got["shipped"], DESCRIPTOR_TOPIC),
                                (got["grace_0"], f"/{NOGRACE_NODE}/descriptors")):
            g.subscribe(TextureDescriptor, topic, on_descriptor(arrivals), EVENT_QOS)
        procs = {"feature_node": g.node_proc("texture_features", "texture_features_node", {}),
                 "feature_node_grace0": g.node_proc("texture_features", "texture_features_node",
                                                    {"grace_s": 0.0}, "-r",
                                                    f"__node:={NOGRACE_NODE}"),
                 "floor_sink": g.helper("sink")}
        g.wait_subscribers({"/rh/tactile": 3}, "the feature nodes")
        g.wait_subscribers({DESCRIPTOR_TOPIC: 1, f"/{NOGRACE_NODE}/descriptors": 1},
                           "the feature nodes' publishers", publishers=True)
        procs["simulator"] = g.node_proc("biotac_driver_sim", "biotac_sim_node", {
            "explore_objects": ["rough ball", "spray", "soap", "apple"],
            "trials_per_object": 100, "sliding_duration_s": 1.0, "rest_s": 0.3})
        g.client.spin_until(lambda: len(got["shipped"]) >= 1, 60.0, "the first descriptor")
        first, deadline = len(got["shipped"]), time.monotonic() + max_wait_s
        cpu = g.cpu_window(procs, until_enough)
        rss = {k: rss_mb(p.pid) for k, p in procs.items()}
    out: dict[str, Any] = {"window_s": cpu.pop("window_s"), "records": []}
    for which, label in (("shipped", "as shipped (grace_s 0.01)"), ("grace_0", "grace_s 0")):
        trials = [t for t in got[which] if t in ends]
        if trials:
            q = quantiles([got[which][t] - ends[t] for t in trials], 1e-6)
            out["records"].append(Record(
                f"Descriptor latency from trial end, {label}",
                f"≤ {num(GOAL_DESCRIPTOR_LATENCY_MS)} ms",
                f"p50 {num(q['median'])} ms, p99 {num(q['p99'])} ms ({len(trials)} trials)",
                f"Trigger round trip {num(trigger_ms)} ms",
                f"{num(q['median'] / trigger_ms)}×" if trigger_ms else "–",
                q["median"] <= GOAL_DESCRIPTOR_LATENCY_MS).row())
    out["table"] = [{"process": label, "CPU (share of one core)": pct(cpu[k]), "RSS (MB)": rss[k]}
                    for k, label in (("feature_node", "texture_features_node (as shipped)"),
                                     ("feature_node_grace0", "texture_features_node, grace_s 0"),
                                     ("floor_sink", "do-nothing sensor-QoS subscriber (floor)"),
                                     ("simulator", "biotac_sim_node (1 s slides)"))]
    out["records"].append(Record(
        "Feature node CPU, 100 Hz × 5 fingers", "–", pct(cpu["feature_node"]),
        f"do-nothing subscriber {pct(cpu['floor_sink'])}",
        f"{num(ratio(cpu['feature_node'], cpu['floor_sink']))}×").row())
    return out
