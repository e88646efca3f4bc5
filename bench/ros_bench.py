"""The ROS sections of `make bench`, on bench.harness: ``run`` (the learner node's round
trips and memory, the simulator's stream, the feature node) and ``load`` (what sim time
costs the graph, and whether a busy machine loses trials); docs/performance.md says how.
"""

# ruff: noqa: RUF001 -- the records are typeset (multiplication sign, sigma)

from __future__ import annotations

import itertools
import sys
import time
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from biotac_driver_sim.objects import prior_objects
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger
from tactile_common.qos import EVENT_QOS
from tactile_common.topics import CLOCK, DESCRIPTORS, TACTILE, TRIAL
from texture_features.messages import stamp_to_ns
from texture_features.table import DescriptorTable
from transfer_learner.learner import TransferLearner
from transfer_learner.lssvm import LSSVMModel
from transfer_learner.store import save_state

from bench.common import contest, quantiles, ratio, rss_mb, timed
from bench.harness import TRIGGER_SERVICE, Graph, measure
from bench.learning import SIZES, Prepared, synthesise
from experiments.records import Record, num, pct, verdict
from tactile_interfaces import srv
from tactile_interfaces.msg import BiotacAll, ExplorationTrial, TextureDescriptor

LEARNER = "/transfer_learner/"
BLOCK = 25
"""classify and Trigger calls alternate in blocks of this many."""
GOAL_RATE_HZ, GOAL_RATE_TOLERANCE_HZ = 100.0, 2.0
GOAL_DESCRIPTOR_LATENCY_MS = 20.0
SCALES: tuple[float, ...] = (2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 50.0, 100.0)
"""time_scale values tried, in order, until two in a row are not sustained."""
NOGRACE_NODE = "texture_features_nograce"
EXPLORE = ("rough ball", "spray", "soap", "apple")
"""The objects the simulator explores while a stream or the graph is measured."""
STREAM_ROWS = {"rate_hz": "rate (Hz)", "interval_ms_std": "interval σ (ms)",
               "interval_ms_p99_abs_dev": "p99 of abs(interval − 10 ms) (ms)",
               "lateness_ms_p99": "receipt − stamp, p99 (ms)", "lost": "frames lost (stamp gaps)",
               "publisher_cpu_share": "publisher CPU (share of one core)",
               "subscriber_cpu_share": "bench subscriber CPU",
               "publisher_rss_mb": "publisher RSS (MB)"}
TIME_SCALE = 4.0
SIM: dict[str, object] = {"time_scale": TIME_SCALE, "sliding_duration_s": 1.0, "rest_s": 0.3}
"""Short trials (1.9 s of simulated time, 0.475 s of wall time each) so a run sees many."""
GOAL_CPU_SHARE = 0.8
CONFIGS: tuple[tuple[str, str, dict[str, object], dict[str, object]], ...] = (
    ("sim_time", "feature node and learner on use_sim_time, /clock at 40 Hz",
     {}, {"use_sim_time": True}),
    ("shipped", "as launched and in the demo: /clock at 40 Hz, no node on sim time", {}, {}),
    ("clock_every_frame", "/clock on every frame (400 Hz, as before the bound), feature node "
     "and learner on use_sim_time", {"clock_rate_hz": 400.0}, {"use_sim_time": True}),
)
BUSY_LOOP = "import time\nend = time.monotonic() + {s}\nwhile time.monotonic() < end:\n    pass\n"


def run(p: Prepared, quick: bool = False) -> dict[str, Any]:
    """The ROS section: the learner's round trips, the stream, the feature node."""
    trigger_ms: list[float] = []  # the learner part's Trigger p50, the floor of one hop

    def learner(g: Graph) -> dict[str, Any]:
        out = round_trips(g, p, 100 if quick else 500, synthesise(p, SIZES[-1]))
        trigger_ms.append(out["trigger_floor_ms"]["median"])
        return out

    return measure({
        "learner": learner,
        "stream": lambda g: simulator_stream(g, 4.0 if quick else 10.0),
        "time_scale": lambda g: time_scale_sweep(g, 3.0 if quick else 4.0),
        "descriptors": lambda g: descriptor_latency(
            g, 30.0 if quick else 45.0, 6 if quick else 15, next(iter(trigger_ms), None))})


def load(quick: bool = False) -> dict[str, Any]:
    """The load section: sim time's cost, then the busy machine, on one private domain."""
    return {"time_scale": TIME_SCALE, **measure({
        "sim_time": lambda g: sim_time_cpu(g, 5.0 if quick else 20.0),
        "busy": lambda g: busy_graph(g, 20 if quick else 100)})}


def save_big_learner(p: Prepared, model: LSSVMModel, directory: Path) -> dict[str, Any]:
    """A learner state with the big prior group (it extends the 10 priors on their support,
    kernel and C: `bench.learning.synthesise`), saved with the library's store."""
    learner = TransferLearner()
    learner.commit_priors(replace(p.priors, model=model,
                                  result=replace(p.priors.result, priors=model.classes)))
    save_s, _ = timed(lambda: save_state(learner.snapshot(), directory))
    arrays = (model.alpha, model.support, model.bias)
    return {"priors": model.n_classes, "save_s": save_s,
            "state_mb": sum(f.stat().st_size for f in directory.iterdir()) / 2**20,
            "bank_arrays_mb": sum(a.nbytes for a in arrays) / 2**20}


def round_trips(g: Graph, p: Prepared, calls: int, big: LSSVMModel) -> dict[str, Any]:
    """classify and add_sample latency vs Trigger (``calls``, a multiple of BLOCK, of each,
    interleaved in blocks); learner RSS at 10 and at ``big``'s many priors."""
    def task_stream() -> list[float]:
        """A new hybrid task, then the task stream through add_sample: ms per call."""
        g.client.call(srv.ResetTask, LEARNER + "reset_task", method="hybrid")
        return g.timed_calls(srv.AddSample, LEARNER + "add_sample", [srv.AddSample.Request(
            values=p.new.X[i].tolist(), names=list(p.names), label=p.labels[i])
            for i in range(len(p.labels))])

    classify = partial(g.timed_calls, srv.Classify, LEARNER + "classify")
    X = p.new.X_test
    creq = [srv.Classify.Request(values=X[i % X.shape[0]].tolist(), names=list(p.names))
            for i in range(calls)]
    blocks = (creq[s : s + BLOCK] for s in itertools.cycle(range(0, calls, BLOCK)))
    out: dict[str, Any] = {"calls": calls, "learner_openblas_num_threads":
                           g.env.get("OPENBLAS_NUM_THREADS", "unset")}
    with g.session():
        learner, trigger = g.run("transfer_learner_node"), g.helper("trigger")
        table = DescriptorTable.from_rows(p.prior.X, p.names, p.prior.y.tolist(), "bench")
        g.client.call(srv.TrainPriors, LEARNER + "train_priors",
                      descriptor_file=str(table.save(g.workdir / "priors.npz")))
        add_ms = quantiles(task_stream())
        _, q = contest({"classify": lambda: classify(next(blocks)), "trigger": lambda:
                        g.timed_calls(Trigger, TRIGGER_SERVICE, [Trigger.Request()] * BLOCK)},
                       calls // BLOCK)
        c, t = q["classify"], q["trigger"]
        out["classify_ms"], out["trigger_floor_ms"] = c, t
        mine, bare = rss_mb(learner.pid), rss_mb(trigger.pid)
        out["rss_mb"] = {"learner_10_priors": mine, "floor_trigger_node": bare}
        directory = g.workdir / "big-model"
        mp = out["many_priors"] = save_big_learner(p, big, directory)
        mp["load_models_s"] = timed(lambda: g.client.call(
            srv.LoadModels, LEARNER + "load_models", timeout_s=120.0, directory=str(directory)))[0]
        adds = task_stream()
        mp["add_sample_ms"], mp["first_repeat_add_sample_ms"] = quantiles(adds), adds[len(
            p.classes)]
        mp["classify_ms"] = quantiles(classify(creq[:100]))
        mp["rss_mb"], mp["peak_rss_mb"] = rss_mb(learner.pid), rss_mb(learner.pid, True)
    p50, p99 = ratio(c["median"], t["median"]), ratio(c["p99"], t["p99"])
    out["classify_over_floor_p50"], out["classify_over_floor_p99"] = p50, p99
    out["table"] = [{"call": label, "p50": q["median"], "p90": q["p90"], "p99": q["p99"]}
                    for label, q in (("classify", c), ("Trigger (floor, same executor type)", t),
                                     ("add_sample (the 120-sample task stream)", add_ms))]
    out["records"] = [
        Record("classify service round trip", "–",
               f"p50 {num(c['median'])} ms, p99 {num(c['p99'])} ms",
               f"Trigger p50 {num(t['median'])} ms, p99 {num(t['p99'])} ms",
               f"{num(p50)}× (p50), {num(p99)}× (p99)").row(),
        Record("Learner node memory, 10 priors", "–", f"{num(mine)} MB",
               f"bare rclpy node (Trigger) {num(bare)} MB", f"{num(mine / bare)}×").row(),
        Record(f"Learner node memory, {mp['priors']:,} priors (loaded via load_models)", "–",
               f"{num(mp['rss_mb'])} MB (peak {num(mp['peak_rss_mb'])} MB)",
               f"the bank's arrays: {num(mp['bank_arrays_mb'])} MB",
               f"{num(mp['rss_mb'] / mp['bank_arrays_mb'])}×").row()]
    return out


def _measure_stream(g: Graph, proc: Any, topic: str, window_s: float) -> dict[str, Any]:
    """After the first message and a 1 s warm-up, ``window_s`` of a sensor-QoS subscriber with
    the publisher's CPU: rate, jitter, lateness against the stamp, frames lost (stamp gaps)."""
    got: list[tuple[int, int, int]] = []  # (receipt monotonic, stamp, receipt wall) in ns
    with g.session():
        g.subscribe(BiotacAll, topic, lambda m: got.append(
            (time.monotonic_ns(), stamp_to_ns(m.header.stamp), time.time_ns())))
        g.client.spin_until(lambda: len(got) > 0, 60.0, f"first message on {topic}")
        g.client.spin_for(1.0, 0.005)
        got.clear()
        out = {**g.cpu_window({"publisher_cpu_share": proc, "subscriber_cpu_share": "self"},
                              window_s), "publisher_rss_mb": rss_mb(proc.pid)}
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


def _sim(g: Graph, scale: float, window_s: float) -> dict[str, Any]:
    """The simulator exploring at ``scale``, measured on /rh/tactile."""
    with g.session():
        sim = g.run("biotac_sim_node", explore_objects=EXPLORE[:3], trials_per_object=1000,
                    time_scale=scale)
        return _measure_stream(g, sim, TACTILE, window_s)


def simulator_stream(g: Graph, window_s: float) -> dict[str, Any]:
    """Rate, jitter and CPU of the simulator at time_scale 1 beside the trivial 100 Hz
    publisher (the floor)."""
    s = _sim(g, 1.0, window_s)
    with g.session():
        f = _measure_stream(g, g.helper("pub"), "/bench/tactile", window_s)
    cpu, jitter = (ratio(s[k], f[k]) for k in ("publisher_cpu_share", "interval_ms_std"))
    return {
        "simulator": {"window_s": window_s},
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
    """The highest time_scale below which every tested one was sustained (no stamp gaps, the
    stamps at >= 98 % of time_scale x wall time); stops after two misses in a row."""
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
    """Trial end → descriptor (the bench client's receipts of both) for the feature node as
    shipped and with grace_s 0, with CPU shares beside a do-nothing sensor-QoS subscriber;
    ``trigger_ms`` (a Trigger round trip) is the floor of one hop."""
    topics = {"shipped": DESCRIPTORS, "grace_0": f"/{NOGRACE_NODE}/descriptors"}

    def until_enough() -> None:
        g.client.spin_until(lambda: len(got["shipped"]) - first >= n_trials, max_wait_s,
                            "the descriptors", fail=False)
        g.client.spin_for(0.3, 0.005)

    with g.session():
        ends = g.by_trial(ExplorationTrial, TRIAL, lambda m: time.time_ns()
                          if m.phase == ExplorationTrial.PHASE_END else None)  # end receipts
        got = {k: g.by_trial(TextureDescriptor, t, lambda _m: time.time_ns())
               for k, t in topics.items()}
        procs = {"feature_node": g.run("texture_features_node"),
                 "feature_node_grace0": g.run("texture_features_node", "-r",
                                               f"__node:={NOGRACE_NODE}", grace_s=0.0),
                 "floor_sink": g.helper("sink")}
        g.client.wait_for_peers({TACTILE: 3}, "the feature nodes")
        g.client.wait_for_peers(dict.fromkeys(topics.values(), 1), "the feature nodes' publishers",
                                publishers=True)
        procs["simulator"] = g.run("biotac_sim_node", trials_per_object=100,
                                   explore_objects=EXPLORE, sliding_duration_s=1.0, rest_s=0.3)
        g.client.spin_until(lambda: len(got["shipped"]) >= 1, 60.0, "the first descriptor")
        first = len(got["shipped"])
        cpu = g.cpu_window(procs, until_enough)
        rss = {k: rss_mb(p.pid) for k, p in procs.items()}
    out: dict[str, Any] = {"window_s": cpu.pop("window_s"), "records": []}
    for which, label in (("shipped", "as shipped (grace_s 0.01)"), ("grace_0", "grace_s 0")):
        trials = [t for t in got[which] if ends.get(t)]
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


def _start_graph(g: Graph, sim_extra: dict[str, object], node_params: dict[str, object]
                 ) -> dict[str, Any]:
    """Feature node and learner, then (once they subscribe) the simulator."""
    procs = {"feature_node": g.run("texture_features_node", **node_params),
             "learner": g.run("transfer_learner_node", **node_params)}
    g.client.wait_for_peers({TACTILE: 1, DESCRIPTORS: 1}, "the nodes")
    procs["simulator"] = g.run("biotac_sim_node", **{**SIM, **sim_extra})
    return procs


def _clock_ns(kept: list[int], msg: Any) -> None:
    kept.append(msg.clock.sec * 1_000_000_000 + msg.clock.nanosec)


def sim_time_cpu(g: Graph, window_s: float) -> dict[str, Any]:
    """CPU shares of the three nodes in each configuration over ``window_s`` of streaming."""
    rows: list[dict[str, Any]] = []
    totals: dict[str, float] = {}
    exploring = {"explore_objects": EXPLORE, "trials_per_object": 1000}
    for key, label, sim_extra, node_params in CONFIGS:
        got: list[Any] = []
        clocks: list[int] = []
        with g.session():
            g.subscribe(TextureDescriptor, DESCRIPTORS, got.append, EVENT_QOS)
            g.subscribe(Clock, CLOCK, partial(_clock_ns, clocks), 10)
            procs = _start_graph(g, {**sim_extra, **exploring}, node_params)
            g.client.spin_until(lambda got=got: len(got) > 0, 60.0, "the first descriptor")
            g.client.spin_for(2.0, 0.005)
            n0, k0 = len(got), len(clocks)
            cpu = g.cpu_window(procs, window_s)
        wall = cpu.pop("window_s")
        sim_s = (clocks[-1] - clocks[k0]) / 1e9 if len(clocks) > k0 + 1 else 0.0
        totals[key] = sum(cpu.values())
        rows.append({"configuration": label, "simulator": pct(cpu["simulator"]),
                     "feature node": pct(cpu["feature_node"]), "learner": pct(cpu["learner"]),
                     "total": f"**{pct(totals[key])}**",
                     "/clock Hz received": (len(clocks) - k0) / wall,
                     "sim s per wall s": sim_s / wall, "descriptors (with lost frames)":
                     f"{len(got) - n0} ({sum(d.missing_fraction > 0 for d in got[n0:])})"})
    return {"window_s": wall, "goal_cpu_share": GOAL_CPU_SHARE, "table": rows, "records": [
        Record(f"Graph CPU at time_scale {num(TIME_SCALE)}, {label}",
               f"< {pct(GOAL_CPU_SHARE)} of one core", pct(totals[key]),
               f"/clock every frame: {pct(totals['clock_every_frame'])}",
               f"{num(totals[key] / totals['shipped'])}× as shipped",
               totals[key] < GOAL_CPU_SHARE).row() for key, label, *_ in CONFIGS[:2]]}


def busy_graph(g: Graph, n_explorations: int, in_flight: int = 3) -> dict[str, Any]:
    """Explorations on a loaded machine: requested ``in_flight`` at a time, each one trial of
    a labelled prior object; counts descriptors received and replies lost."""
    objects = prior_objects()
    budget_s = n_explorations * (1.0 + 0.3 + 0.6) / TIME_SCALE + 60.0
    ids: list[int] = []
    counts = {"lost": 0, "refused": 0}

    def explore_all() -> None:
        deadline = time.monotonic() + budget_s
        while len(ids) + counts["refused"] < n_explorations and time.monotonic() < deadline:
            if sum(i not in got for i in ids) >= in_flight:
                g.client.executor.spin_once(timeout_sec=0.02)
                continue
            res, lost = g.client.explore(objects[len(ids) % len(objects)], 1, True)
            counts["lost"] += lost
            if res.success:
                ids.extend(res.trial_ids)
            else:
                counts["refused"] += 1
        g.client.spin_until(lambda: all(i in got for i in ids),
                            max(1.0, deadline - time.monotonic()), "the descriptors", fail=False)

    with g.session():
        got = g.by_trial(TextureDescriptor, DESCRIPTORS, lambda m: m)
        procs = _start_graph(g, {}, {})
        procs["bag_recorder"] = g.run("bag_recorder", use_sim_time=True,
                                       path=str(g.workdir / "busy.bag"))
        g.client.wait_for_peers({TACTILE: 2, TRIAL: 2}, "the feature node and the recorder")
        for _ in range(5):  # warm-up: the graph has matched end to end (not counted)
            first = int(g.client.explore("spray", 1, False)[0].trial_ids[0])
            g.client.spin_until(partial(got.__contains__, first), 15.0, "a warm-up descriptor",
                                fail=False)
            if first in got:
                break
        got.clear()
        procs["busy_loop"] = g.start([sys.executable, "-c", BUSY_LOOP.format(s=budget_s)],
                                     "busy-loop")
        cpu = g.cpu_window(procs, explore_all)
        status = g.client.call(srv.GetStatus, "/transfer_learner/get_status", timeout_s=10.0)
    received = [i for i in ids if i in got]
    lost = n_explorations - len(received)
    return {
        "explorations_requested": n_explorations, "descriptors_received": len(received),
        "lost_trials": lost,
        "descriptors_with_lost_frames": sum(got[i].missing_fraction > 0 for i in received),
        "replies_lost_and_retried": counts["lost"], "refused": counts["refused"],
        "learner_prior_samples": int(status.n_prior_samples), "wall_s": cpu.pop("window_s"),
        "cpu": ", ".join(f"{k.replace('_', ' ')} {pct(v)}" for k, v in cpu.items()),
        "verdict": verdict(lost == 0), "records": [Record(
            "Trials lost on a busy machine (recorder + a core spinning)", "0",
            f"{lost} of {n_explorations}", f"{counts['lost']} replies lost and retried", "–",
            lost == 0).row()]}
