"""ROS 2 benchmarks' plumbing: node processes on a private domain, one client node, floors.

Every node runs as its own process (the installed executables, as `ros2 run` starts them)
on a private ROS_DOMAIN_ID in 90-99, discovery limited to this machine; the bench process
hosts one `tactile_common.client.SyncClient`; CPU and memory come from /proc. Every wait
is bounded. The floors are trivial nodes (``python -m bench.ros_bench MODE``): ``trigger``
a Trigger service on the learner's executor type (round trip and memory floor), ``sink``
a do-nothing sensor-QoS subscriber, ``pub`` a BiotacAll at 100 Hz, published as CDR bytes
by the simulator's encoder.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import tempfile
import time
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tactile_bringup.bringup import executable
from tactile_common.client import SyncClient
from tactile_common.qos import SENSOR_STREAM_QOS

from bench import BLAS_THREADS_FROM_USER
from bench.common import ROOT, cpu_seconds, timed_each

if TYPE_CHECKING:
    from bench.learning import Prepared

DESCRIPTOR_TOPIC = "/texture_features/descriptors"
TRIGGER_SERVICE = "/bench/trigger"


@dataclass
class Graph:
    """Node processes on one private domain, plus the in-process client node."""

    domain: int
    workdir: Path
    procs: list[subprocess.Popen[bytes]] = field(default_factory=list)
    subs: list[Any] = field(default_factory=list)
    context: Any = None
    client: Any = None

    @property
    def node(self) -> Any:
        return self.client.node

    def env(self) -> dict[str, str]:
        """Environment of node processes: private domain, localhost, the user's BLAS setting."""
        env = dict(os.environ, ROS_DOMAIN_ID=str(self.domain), PYTHONUNBUFFERED="1",
                   ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                   ROS_LOG_DIR=str(self.workdir / "ros_log"))
        env.pop("OPENBLAS_NUM_THREADS", None)
        return env | ({} if BLAS_THREADS_FROM_USER is None
                      else {"OPENBLAS_NUM_THREADS": BLAS_THREADS_FROM_USER})

    def start(self, argv: list[str], label: str) -> subprocess.Popen[bytes]:
        """Start a process; its output goes to a log file in the work directory."""
        log = open(self.workdir / f"{label}-{len(self.procs)}.log", "wb")  # noqa: SIM115
        self.procs.append(subprocess.Popen(argv, env=self.env(), stdout=log, cwd=ROOT,
                                           stderr=subprocess.STDOUT))
        return self.procs[-1]

    def node_proc(self, package: str, exe: str, params: dict[str, object],
                  *extra: str) -> subprocess.Popen[bytes]:
        """Start an installed node executable with parameters (lists of strings, bools)."""
        def text(v: object) -> str:
            return ("[" + ", ".join(f"'{x}'" for x in v) + "]" if isinstance(v, list)
                    else str(v).lower() if isinstance(v, bool) else str(v))
        args = [a for k, v in params.items() for a in ("-p", f"{k}:={text(v)}")]
        return self.start([executable(package, exe), "--ros-args", *args, *extra], exe)

    def helper(self, *args: str) -> subprocess.Popen[bytes]:
        """Start one of the trivial floor nodes of this module."""
        return self.start([sys.executable, "-m", "bench.ros_bench", *args], "helper-" + args[0])

    def subscribe(self, msg_type: Any, topic: str, callback: Callable[[Any], object],
                  qos: Any = SENSOR_STREAM_QOS, **kwargs: Any) -> None:
        """A subscription of the client node, destroyed when the enclosing `session` ends."""
        self.subs.append(self.node.create_subscription(msg_type, topic, callback, qos, **kwargs))

    @contextlib.contextmanager
    def session(self) -> Iterator[None]:
        """On exit, destroy the subscriptions and stop the processes made inside it."""
        n_procs, n_subs = len(self.procs), len(self.subs)
        try:
            yield
        finally:
            while len(self.subs) > n_subs:
                self.node.destroy_subscription(self.subs.pop())
            self.stop(*self.procs[n_procs:])

    @staticmethod
    def stop(*procs: subprocess.Popen[bytes] | None) -> None:
        """SIGINT, then kill after 10 s."""
        for proc in procs:
            if proc is not None and proc.poll() is None:
                proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()

    def open_client(self) -> None:
        """rclpy on a private context and domain, and the client node."""
        import rclpy
        from rclpy.context import Context

        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain)
        self.client = SyncClient("bench_client", self.context, step_s=0.02)

    def close(self) -> None:
        """Stop every process, then the client."""
        self.stop(*self.procs)
        if self.client is not None:
            self.client.close()
            self.context.try_shutdown()

    def _client(self, srv_type: Any, name: str, timeout_s: float = 60.0) -> Any:
        client = self.client.client(srv_type, name)
        self.client.wait_for_service(client, timeout_s)
        return client

    def call(self, srv_type: Any, name: str, timeout_s: float = 60.0, **fields: Any) -> Any:
        """One service call, waiting for the service first; raises on timeout or failure."""
        res = self.client.call_service(self._client(srv_type, name, timeout_s),
                                       srv_type.Request(**fields), timeout_s)[0]
        if not getattr(res, "success", True):
            raise RuntimeError(f"{name} failed: {res.message}")
        return res

    def explore(self, object_name: str, n_trials: int, publish_label: bool = True,
                timeout_s: float = 10.0, attempts: int = 3) -> tuple[Any, int]:
        """/biotac_sim/explore with a request_id, sent again (same id) when the reply is
        lost, so the trials are queued once; returns (response, attempts that timed out)."""
        from tactile_interfaces.srv import Explore

        request = Explore.Request(object_name=object_name, n_trials=n_trials,
                                  publish_label=publish_label, request_id=uuid.uuid4().hex)
        return self.client.call_service(  # type: ignore[no-any-return]
            self._client(Explore, "/biotac_sim/explore"), request, timeout_s, attempts)

    def timed_calls(self, srv_type: Any, name: str, requests: list[Any]) -> list[float]:
        """Round-trip ms of each request, sent one after the other; raises on a failure."""
        client = self._client(srv_type, name)

        def one(req: Any) -> None:
            response, _ = self.client.call_service(client, req, 10.0)
            if not getattr(response, "success", True):
                raise RuntimeError(f"{name} failed: {getattr(response, 'message', '')}")
        return [1e3 * t for t in timed_each(one, requests)]

    def cpu_window(self, procs: dict[str, Any], run: Callable[[], None]) -> dict[str, float]:
        """CPU share of each process (of one core) while ``run`` spins; "window_s" the wall."""
        c0, t0 = {k: cpu_seconds(p.pid) for k, p in procs.items()}, time.monotonic()
        run()
        wall = time.monotonic() - t0
        return {"window_s": wall,
                **{k: (cpu_seconds(p.pid) - c0[k]) / wall for k, p in procs.items()}}

    def wait_subscribers(self, counts: dict[str, int], what: str, publishers: bool = False
                         ) -> None:
        """Spin until each topic has at least its count of subscribers (or publishers)."""
        count = self.node.count_publishers if publishers else self.node.count_subscribers
        self.client.spin_until(lambda: all(count(t) >= n for t, n in counts.items()), 60.0, what)


def measure(parts: dict[str, Callable[[Graph], dict[str, Any]]]) -> dict[str, Any]:
    """Run each part on one graph, on a domain that varies with the process id (to dodge a
    concurrent run); one that fails is recorded with its error, the rest still run; the
    parts' records are collected in order."""
    out: dict[str, Any] = {"domain_id": 90 + os.getpid() % 10}
    with tempfile.TemporaryDirectory(prefix="bench-ros-") as tmp:
        g = Graph(out["domain_id"], Path(tmp))
        try:
            g.open_client()
            for name, fn in parts.items():
                t = time.monotonic()
                try:
                    out[name] = fn(g)
                except (RuntimeError, TimeoutError, OSError) as exc:
                    out[name] = {"error": f"{type(exc).__name__}: {exc}"}
                out[name]["seconds"] = time.monotonic() - t
        finally:
            g.close()
    out["records"] = [r for name in parts for r in out[name].pop("records", [])]
    return out


def run(p: Prepared, big: Any | None, quick: bool = False) -> dict[str, Any]:
    """The ROS section: the learner's round trips, the stream, the feature node."""
    from bench import ros_learner, ros_stream

    state: dict[str, float | None] = {}

    def learner(g: Graph) -> dict[str, Any]:
        out = ros_learner.round_trips(g, p, 100 if quick else 500, big)
        state["trigger_ms"] = out["trigger_floor_ms"]["median"]
        return out

    return measure({
        "learner": learner,
        "stream": lambda g: ros_stream.simulator_stream(g, 4.0 if quick else 10.0),
        "time_scale": lambda g: ros_stream.time_scale_sweep(g, 3.0 if quick else 4.0),
        "descriptors": lambda g: ros_stream.descriptor_latency(
            g, 30.0 if quick else 45.0, 6 if quick else 15, state.get("trigger_ms"))})


def _floor_node(mode: str) -> Any:
    """One of the trivial floor nodes (see the module's docstring)."""
    import numpy as np
    import rclpy
    from std_srvs.srv import Trigger
    from tactile_common.messages import biotac_all_to_cdr

    from tactile_interfaces.msg import BiotacAll

    node = rclpy.create_node(f"bench_{mode}")
    if mode == "trigger":
        def serve(_req: Any, res: Any) -> Any:
            res.success, res.message = True, "ok"
            return res
        node.create_service(Trigger, TRIGGER_SERVICE, serve)
    elif mode == "sink":
        node.create_subscription(BiotacAll, "/rh/tactile", lambda _msg: None, SENSOR_STREAM_QOS)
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
        raise SystemExit("usage: python -m bench.ros_bench {trigger,sink,pub}")
    run_node(lambda: _floor_node(MODE), "bench helper: ", executor=(
        lambda: MultiThreadedExecutor(num_threads=4)) if MODE == "trigger" else None)
