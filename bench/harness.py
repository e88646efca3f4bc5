"""The harness of every ROS 2 benchmark: one private graph (tactile_bringup.graph: each node
its installed executable in a process, on a ROS_DOMAIN_ID in 90-99, every wait bounded), its
bench client, the floors: trivial nodes (``python -m bench.harness MODE``), ``trigger`` a
Trigger service on the learner's executor type (round trip and memory floor), ``sink`` a
do-nothing sensor-QoS subscriber, ``pub`` a BiotacAll at 100 Hz as the simulator encodes it.
"""

from __future__ import annotations

# The floor nodes run this module: what only the measurements need is imported where used.
import contextlib
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
from tactile_bringup.bringup import NODES
from tactile_bringup.graph import NodeClient, NodeGraph, private_client
from tactile_common.qos import EVENT_QOS, SENSOR_STREAM_QOS
from tactile_common.topics import TACTILE

from bench import BLAS_THREADS_FROM_USER
from bench.common import ROOT, cpu_seconds, timed_each

TRIGGER_SERVICE = "/bench/trigger"
PACKAGES = {exe: package for package, exe in (*NODES, ("tactile_bags", "bag_recorder"))}
"""The package of each node executable the benchmarks start."""


class Graph(NodeGraph):
    """The node processes of one private domain, and the bench process's client node."""

    def __init__(self, domain: int, workdir: Path, client: NodeClient) -> None:
        # Importing bench pinned OpenBLAS to one thread; the nodes get the caller's setting.
        super().__init__(domain, workdir, {"OPENBLAS_NUM_THREADS": BLAS_THREADS_FROM_USER})
        self.client: Any = client
        self.subs: list[Any] = []

    def run(self, exe: str, *ros_args: str, **params: object) -> subprocess.Popen[bytes]:
        """Start an installed node executable with parameters (lists of strings, bools)."""
        return self.node(PACKAGES[exe], exe, *ros_args, params=params)

    def helper(self, mode: str) -> subprocess.Popen[bytes]:
        """Start one of the trivial floor nodes of this module."""
        return self.start([sys.executable, "-m", "bench.harness", mode], "helper-" + mode,
                          cwd=ROOT)

    def subscribe(self, msg_type: Any, topic: str, callback: Callable[[Any], object],
                  qos: Any = SENSOR_STREAM_QOS) -> None:
        """A subscription of the client node, destroyed when the enclosing `session` ends."""
        self.subs.append(self.client.node.create_subscription(msg_type, topic, callback, qos))

    def by_trial(self, msg_type: Any, topic: str, value: Callable[[Any], Any]) -> dict[int, Any]:
        """``value(msg)`` of each message on ``topic`` by its trial id, as they arrive."""
        got: dict[int, Any] = {}
        self.subscribe(msg_type, topic, lambda m: got.__setitem__(int(m.trial_id), value(m)),
                       EVENT_QOS)
        return got

    @contextlib.contextmanager
    def session(self) -> Iterator[None]:
        """On exit, destroy the subscriptions and stop the processes made inside it."""
        n_procs, n_subs = len(self.procs), len(self.subs)
        try:
            yield
        finally:
            while len(self.subs) > n_subs:
                self.client.node.destroy_subscription(self.subs.pop())
            self.stop(list(self.procs.values())[n_procs:])

    def timed_calls(self, srv_type: Any, name: str, requests: list[Any]) -> list[float]:
        """Round-trip ms of each request, sent one after the other; raises on a failure."""
        client = self.client.ready(srv_type, name)
        return [1e3 * t for t in timed_each(lambda r: self.client.send(client, r, 10.0),
                                            requests)]

    def cpu_window(self, procs: dict[str, Any], run: Callable[[], None] | float
                   ) -> dict[str, float]:
        """CPU share of each process (of one core; "self" is the bench) while ``run`` runs (a
        number: while the client spins that long); "window_s" is the wall time."""
        pids = {k: p if p == "self" else int(p.pid) for k, p in procs.items()}
        c0, t0 = {k: cpu_seconds(pid) for k, pid in pids.items()}, time.monotonic()
        run() if callable(run) else self.client.spin_for(run, 0.005)
        wall = time.monotonic() - t0
        return {"window_s": wall, **{k: (cpu_seconds(pid) - c0[k]) / wall
                                     for k, pid in pids.items()}}


@contextlib.contextmanager
def graph(domain: int, workdir: Path) -> Iterator[Graph]:
    """A Graph and its client node (own rclpy context); on leaving, every process stops."""
    with private_client("bench_client", domain, step_s=0.02) as client:
        g = Graph(domain, workdir, client)
        with g:
            yield g


def measure(parts: dict[str, Callable[[Graph], dict[str, Any]]]) -> dict[str, Any]:
    """Run each part on one graph (the domain varies with the process id, to dodge a
    concurrent run); a part that fails is recorded with its error, the rest still run."""
    out: dict[str, Any] = {"domain_id": 90 + os.getpid() % 10}
    with tempfile.TemporaryDirectory(prefix="bench-ros-") as tmp, graph(
            out["domain_id"], Path(tmp)) as g:
        for name, fn in parts.items():
            t = time.monotonic()
            try:
                out[name] = fn(g)
            except (RuntimeError, TimeoutError, OSError) as exc:
                out[name] = {"error": f"{type(exc).__name__}: {exc}"}
            out[name]["seconds"] = time.monotonic() - t
    out["records"] = [r for name in parts for r in out[name].pop("records", [])]
    return out


def _floor_node(mode: str) -> Any:
    """One of the trivial floor nodes (see the module's docstring)."""
    import rclpy
    from std_srvs.srv import Trigger
    from tactile_common.messages import biotac_all_to_cdr

    from tactile_interfaces.msg import BiotacAll

    node = rclpy.create_node(f"bench_{mode}")
    if mode == "trigger":
        node.create_service(Trigger, TRIGGER_SERVICE,
                            lambda _req, res: Trigger.Response(success=True, message="ok"))
    elif mode == "sink":
        node.create_subscription(BiotacAll, TACTILE, lambda _msg: None, SENSOR_STREAM_QOS)
    else:
        pub = node.create_publisher(BiotacAll, "/bench/tactile", SENSOR_STREAM_QOS)
        t0, epoch, sent, frame = time.monotonic(), time.time_ns(), [0], np.zeros((5, 44), np.int16)

        def tick() -> None:  # catches up after a late wake-up, as the simulator does
            while sent[0] < int((time.monotonic() - t0) * 100.0):
                pub.publish(biotac_all_to_cdr(epoch + sent[0] * 10_000_000, frame, "rh_distal"))
                sent[0] += 1
        node.create_timer(0.01, tick)
    return node


if __name__ == "__main__":
    from rclpy.executors import MultiThreadedExecutor
    from tactile_common.node import run_node

    MODE = sys.argv[1]
    if MODE not in ("trigger", "sink", "pub"):
        raise SystemExit("usage: python -m bench.harness {trigger,sink,pub}")
    run_node(lambda: _floor_node(MODE), "bench helper: ", executor=(
        lambda: MultiThreadedExecutor(num_threads=4)) if MODE == "trigger" else None)
