"""The graph under load: what /clock and sim time cost, and whether a busy machine loses trials.

``sim_time_cpu``: simulator + feature node + learner at time_scale 4, CPU from /proc over a
window, with the feature node and the learner on ``use_sim_time`` (/clock at its bounded
rate), as the graph ships (no node on sim time), and with /clock on every frame as before it
was bounded. ``busy_graph``: the graph at time_scale 4 with the bag recorder and a process
spinning a core (a busy loop that ends itself), explorations requested through the service
(each with a request_id, retried on a lost reply): how many of their descriptors arrive.
"""

# ruff: noqa: RUF001 -- the records are typeset (multiplication sign)

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from functools import partial
from typing import Any

from tactile_common.qos import EVENT_QOS

from bench.harness import DESCRIPTOR_TOPIC, Graph, measure
from experiments.records import Record, num, pct, verdict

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


def _start_graph(g: Graph, sim_extra: dict[str, object], node_params: dict[str, object]
                 ) -> dict[str, Any]:
    """Feature node and learner, then (once they subscribe) the simulator."""
    procs = {"feature_node": g.run("texture_features_node", **node_params),
             "learner": g.run("transfer_learner_node", **node_params)}
    g.client.wait_for_peers({"/rh/tactile": 1, DESCRIPTOR_TOPIC: 1}, "the nodes")
    procs["simulator"] = g.run("biotac_sim_node", **{**SIM, **sim_extra})
    return procs


def sim_time_cpu(g: Graph, window_s: float) -> dict[str, Any]:
    """CPU shares of the three nodes in each configuration over ``window_s`` of streaming."""
    from rosgraph_msgs.msg import Clock

    from tactile_interfaces.msg import TextureDescriptor

    def on_clock(kept: list[int]) -> Callable[[Any], None]:
        return lambda msg: kept.append(msg.clock.sec * 1_000_000_000 + msg.clock.nanosec)

    rows: list[dict[str, Any]] = []
    totals: dict[str, float] = {}
    exploring = {"explore_objects": ["rough ball", "spray", "soap", "apple"],
                 "trials_per_object": 1000}
    for key, label, sim_extra, node_params in CONFIGS:
        got: list[Any] = []
        clocks: list[int] = []
        with g.session():
            g.subscribe(TextureDescriptor, DESCRIPTOR_TOPIC, got.append, EVENT_QOS)
            g.subscribe(Clock, "/clock", on_clock(clocks), 10)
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
    from biotac_driver_sim.objects import prior_objects

    from tactile_interfaces.msg import TextureDescriptor
    from tactile_interfaces.srv import GetStatus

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
        got = g.by_trial(TextureDescriptor, DESCRIPTOR_TOPIC, lambda m: m)
        procs = _start_graph(g, {}, {})
        procs["bag_recorder"] = g.run("bag_recorder", use_sim_time=True,
                                       path=str(g.workdir / "busy.bag"))
        g.client.wait_for_peers({"/rh/tactile": 2, "/exploration/trial": 2},
                   "the feature node and the recorder")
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
        status = g.client.call(GetStatus, "/transfer_learner/get_status", timeout_s=10.0)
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


def run(quick: bool = False) -> dict[str, Any]:
    """Both measurements on one private domain."""
    return {"time_scale": TIME_SCALE, **measure({
        "sim_time": lambda g: sim_time_cpu(g, 5.0 if quick else 20.0),
        "busy": lambda g: busy_graph(g, 20 if quick else 100)})}
