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

from bench.common import quantiles, ratio, rss_mb
from bench.ros_bench import DESCRIPTOR_TOPIC, Graph, reliable_qos, stamp_ns
from experiments.records import Record, num, pct

GOAL_RATE_HZ, GOAL_RATE_TOLERANCE_HZ = 100.0, 2.0
GOAL_DESCRIPTOR_LATENCY_MS = 20.0
SCALES: tuple[float, ...] = (2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 50.0, 100.0)
"""time_scale values tried, in order, until two in a row are not sustained."""
EXPLORING: dict[str, object] = {"explore_objects": ["rough ball", "spray", "soap"],
                                "trials_per_object": 1000}
NOGRACE_NODE = "texture_features_nograce"
STREAM_ROWS = {"rate_hz": "rate (Hz)", "interval_ms_std": "interval σ (ms)",
               "interval_ms_p99_abs_dev": "p99 of abs(interval − 10 ms) (ms)",
               "lateness_ms_p99": "receipt − stamp, p99 (ms)", "lost": "frames lost (stamp gaps)",
               "publisher_cpu_share": "publisher CPU (share of one core)",
               "subscriber_cpu_share": "bench subscriber CPU",
               "publisher_rss_mb": "publisher RSS (MB)"}


def stream_stats(recv_ns: list[int], stamps_ns: list[int], nominal_hz: float,
                 lateness_ms: list[float]) -> dict[str, float]:
    """Rate, receipt jitter, lateness against the stamp, and frames lost (stamp gaps)."""
    recv, stamps = np.asarray(recv_ns, np.int64), np.asarray(stamps_ns, np.int64)
    if recv.size < 3:
        return {"received": float(recv.size), "rate_hz": 0.0, "lost": float("nan")}
    wall = (recv[-1] - recv[0]) / 1e9
    dt, ds = np.diff(recv) / 1e6, np.diff(stamps)
    lost = float(np.sum(np.maximum(np.rint(ds[ds > 0] / 1e7) - 1, 0)))  # 10 ms per frame
    return {"rate_hz": (recv.size - 1) / wall, "interval_ms_std": float(np.std(dt)),
            "interval_ms_p99_abs_dev": float(np.percentile(np.abs(dt - 1e3 / nominal_hz), 99)),
            "lateness_ms_p99": float(np.percentile(lateness_ms, 99)),
            "sim_seconds_per_wall_second": float((stamps[-1] - stamps[0]) / 1e9 / wall),
            "lost": lost}


def _measure_stream(g: Graph, proc: Any, topic: str, nominal_hz: float, window_s: float,
                    probe: dict[str, int] | None = None) -> dict[str, Any]:
    """After the first message and a 1 s warm-up, record ``window_s`` with the publisher's CPU;
    ``probe`` counts what a RELIABLE subscriber of the same topic gets (and its QoS events)."""
    from rclpy.event_handler import SubscriptionEventCallbacks

    from tactile_interfaces.msg import BiotacAll

    recv: list[int] = []
    stamps: list[int] = []
    late: list[float] = []

    def on_frame(msg: Any) -> None:
        recv.append(time.monotonic_ns())
        stamps.append(stamp_ns(msg))
        late.append((time.time_ns() - stamps[-1]) / 1e6)

    def on_incompatible(info: Any) -> None:
        if probe is not None:
            probe["incompatible_qos_events"] = int(info.total_count)

    with g.session():
        g.subscribe(BiotacAll, topic, on_frame)
        if probe is not None:
            g.subscribe(BiotacAll, topic, lambda _m: probe.__setitem__(
                "received", probe["received"] + 1), reliable_qos(1000),
                event_callbacks=SubscriptionEventCallbacks(incompatible_qos=on_incompatible))
        g.client.spin_until(lambda: len(stamps) > 0, 60.0, f"first message on {topic}")
        g.client.spin_for(1.0, 0.005)
        for kept in (recv, stamps, late):
            kept.clear()
        if probe is not None:
            probe["received"] = 0
        cpu0 = time.process_time()
        cpu = g.cpu_window({"publisher_cpu_share": proc},
                           lambda: g.client.spin_for(window_s, 0.005))
        cpu["subscriber_cpu_share"] = (time.process_time() - cpu0) / cpu.pop("window_s")
        return {**stream_stats(recv, stamps, nominal_hz, late), **cpu,
                "publisher_rss_mb": rss_mb(proc.pid)}


def _sim(g: Graph, scale: float, window_s: float, probe: dict[str, int] | None = None
         ) -> dict[str, Any]:
    """The simulator exploring at ``scale``, measured on /rh/tactile."""
    with g.session():
        sim = g.node_proc("biotac_driver_sim", "biotac_sim_node",
                          {**EXPLORING, "time_scale": scale})
        return _measure_stream(g, sim, "/rh/tactile", 100.0 * scale, window_s, probe)


def simulator_stream(g: Graph, window_s: float) -> dict[str, Any]:
    """The simulator at time_scale 1 beside the trivial 100 Hz publisher (the floor)."""
    probe = {"received": 0, "incompatible_qos_events": 0}
    s = _sim(g, 1.0, window_s, probe)
    with g.session():
        f = _measure_stream(g, g.helper("pub"), "/bench/tactile", 100.0, window_s)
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
    """Delivery to a sensor-QoS subscriber at each time_scale; highest without loss.

    Sustained = no stamp gaps and the stamps advance at >= 98 % of time_scale x wall time;
    the highest is the largest scale below which every tested scale was sustained.
    """
    rows: list[dict[str, Any]] = []
    highest = 0.0
    for scale in SCALES:
        if len(rows) >= 2 and not rows[-1]["sustained"] and not rows[-2]["sustained"]:
            break
        r = _sim(g, scale, window_s)
        sustained = bool(r["lost"] == 0 and r["sim_seconds_per_wall_second"] >= 0.98 * scale)
        rows.append({"time_scale": scale, "target Hz": 100 * scale, "received Hz": r["rate_hz"],
                     "sim s per wall s": r["sim_seconds_per_wall_second"], "lost": r["lost"],
                     "simulator CPU": pct(r["publisher_cpu_share"]),
                     "subscriber CPU": pct(r["subscriber_cpu_share"]), "sustained": sustained})
    for r in rows:
        if not r["sustained"]:
            break
        highest = r["time_scale"]
    return {"table": rows, "highest_sustained": highest, "records": [Record(
        "Highest time_scale without loss", "–",
        f"{num(highest)}× (sensor-QoS subscriber, no stamp gaps)", "time_scale 1",
        f"{num(highest)}×").row()]}


def descriptor_latency(g: Graph, max_wait_s: float, n_trials: int,
                       trigger_ms: float | None) -> dict[str, Any]:
    """Trial end → descriptor, for the feature node as shipped and with grace_s 0; CPU shares.

    The simulator runs short trials (1 s slides, 0.3 s rest) at time_scale 1; the
    do-nothing sensor-QoS subscriber beside them is the CPU floor of reading the stream;
    ``trigger_ms`` (a Trigger round trip) is the floor of one hop.
    """
    from tactile_interfaces.msg import ExplorationTrial, TextureDescriptor

    ends: dict[int, tuple[int, int]] = {}  # trial id -> (receipt, stamp) of its end event
    got: dict[str, dict[int, int]] = {"shipped": {}, "grace_0": {}}

    def on_trial(msg: Any) -> None:
        if msg.phase == ExplorationTrial.PHASE_END:
            ends[int(msg.trial_id)] = (time.time_ns(), stamp_ns(msg))

    def on_descriptor(arrivals: dict[int, int]) -> Callable[[Any], None]:
        return lambda msg: arrivals.__setitem__(int(msg.trial_id), time.time_ns())

    def until_enough() -> None:
        while len(got["shipped"]) - first < n_trials and time.monotonic() < deadline:
            g.client.executor.spin_once(timeout_sec=0.005)
        g.client.spin_for(0.3, 0.005)

    with g.session():
        g.subscribe(ExplorationTrial, "/exploration/trial", on_trial, reliable_qos(100))
        for which, topic in (("shipped", DESCRIPTOR_TOPIC),
                             ("grace_0", f"/{NOGRACE_NODE}/descriptors")):
            g.subscribe(TextureDescriptor, topic, on_descriptor(got[which]), reliable_qos(100))
        procs = {"feature_node": g.node_proc("texture_features", "texture_features_node", {}),
                 "feature_node_grace0": g.node_proc("texture_features", "texture_features_node",
                                                    {"grace_s": 0.0}, "-r",
                                                    f"__node:={NOGRACE_NODE}"),
                 "floor_sink": g.helper("sink")}
        g.client.spin_until(lambda: g.node.count_subscribers("/rh/tactile") >= 3
                            and g.node.count_publishers(DESCRIPTOR_TOPIC) >= 1
                            and g.node.count_publishers(f"/{NOGRACE_NODE}/descriptors") >= 1,
                            60.0, "the feature nodes")
        procs["simulator"] = g.node_proc("biotac_driver_sim", "biotac_sim_node", {
            "explore_objects": ["rough ball", "spray", "soap", "apple"],
            "trials_per_object": 100, "sliding_duration_s": 1.0, "rest_s": 0.3})
        g.client.spin_until(lambda: len(got["shipped"]) >= 1, 60.0, "the first descriptor")
        first, deadline = len(got["shipped"]), time.monotonic() + max_wait_s
        cpu = g.cpu_window(procs, until_enough)
        rss = {k: rss_mb(p.pid) for k, p in procs.items()}
    out: dict[str, Any] = {"window_s": cpu.pop("window_s"), "records": [], "latency": []}
    for which, label in (("shipped", "as shipped (grace_s 0.01)"), ("grace_0", "grace_s 0")):
        trials = [t for t in got[which] if t in ends]
        if not trials:
            continue
        q = [quantiles([a - b for a, b in pairs], 1e-6) for pairs in (
            [(got[which][t], ends[t][0]) for t in trials],
            [(got[which][t], ends[t][1]) for t in trials], [ends[t] for t in trials])]
        out["latency"].append({"feature node": label, "trials": str(len(trials)), **{
            head: f"{num(x['median'])} / {num(x['p99'])}" for head, x in zip(
                ("end event → descriptor", "end stamp → descriptor", "end event transit"), q,
                strict=True)}})
        out["records"].append(Record(
            f"Descriptor latency from trial end, {label}",
            f"≤ {num(GOAL_DESCRIPTOR_LATENCY_MS)} ms",
            f"p50 {num(q[0]['median'])} ms, p99 {num(q[0]['p99'])} ms ({len(trials)} trials)",
            f"Trigger round trip {num(trigger_ms)} ms",
            f"{num(q[0]['median'] / trigger_ms)}×" if trigger_ms else "–",
            q[0]["median"] <= GOAL_DESCRIPTOR_LATENCY_MS).row())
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
