"""ROS 2 benchmarks' plumbing: node processes on a private domain and one client node.

Every node runs as its own process (the installed executables, as `ros2 run` would start
them) on a private ROS_DOMAIN_ID in 90-99 with discovery limited to this machine; the
bench process hosts one `tactile_common.client.SyncClient`. CPU shares come from
/proc/<pid>/stat over a wall-clock window, memory from /proc/<pid>/status. Every wait is
bounded, so a node that does not come up costs seconds, not the run.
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

from bench import BLAS_THREADS_FROM_USER
from bench.common import ROOT, cpu_seconds

if TYPE_CHECKING:
    from bench.learning import Prepared

DESCRIPTOR_TOPIC = "/texture_features/descriptors"


def _param(name: str, value: object) -> list[str]:
    if isinstance(value, list):
        text = "[" + ", ".join(f"'{v}'" for v in value) + "]"
    else:
        text = str(value).lower() if isinstance(value, bool) else str(value)
    return ["-p", f"{name}:={text}"]


@dataclass
class Graph:
    """Node processes on one private domain, plus the in-process client node."""

    domain: int
    workdir: Path
    procs: list[subprocess.Popen[bytes]] = field(default_factory=list)
    context: Any = None
    client: Any = None

    @property
    def node(self) -> Any:
        return self.client.node

    def env(self, overrides: dict[str, str] | None = None) -> dict[str, str]:
        """Environment of node processes: private domain, localhost, the user's BLAS setting."""
        env = dict(os.environ)
        env.update(ROS_DOMAIN_ID=str(self.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                   ROS_LOG_DIR=str(self.workdir / "ros_log"), PYTHONUNBUFFERED="1")
        env.pop("OPENBLAS_NUM_THREADS", None)
        if BLAS_THREADS_FROM_USER is not None:
            env["OPENBLAS_NUM_THREADS"] = BLAS_THREADS_FROM_USER
        return env | (overrides or {})

    def start(self, argv: list[str], label: str) -> subprocess.Popen[bytes]:
        """Start a process; its output goes to a log file in the work directory."""
        log = open(self.workdir / f"{label}-{len(self.procs)}.log", "wb")  # noqa: SIM115
        proc = subprocess.Popen(argv, env=self.env(), stdout=log, stderr=subprocess.STDOUT,
                                cwd=ROOT)
        self.procs.append(proc)
        return proc

    def node_proc(self, package: str, exe: str, params: dict[str, object],
                  *extra: str) -> subprocess.Popen[bytes]:
        """Start an installed node executable with parameters."""
        args = [a for k, v in params.items() for a in _param(k, v)]
        return self.start([executable(package, exe), "--ros-args", *args, *extra], exe)

    def helper(self, *args: str) -> subprocess.Popen[bytes]:
        """Start one of bench.ros_helpers' trivial nodes."""
        return self.start([sys.executable, "-m", "bench.ros_helpers", *args], "helper-" + args[0])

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
        """One service call, waiting for the service first; raises on timeout."""
        return self.client.call_service(self._client(srv_type, name, timeout_s),
                                        srv_type.Request(**fields), timeout_s)[0]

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
        """Round-trip seconds of each request, sent one after the other."""
        client = self._client(srv_type, name)
        out = []
        for req in requests:
            t0 = time.perf_counter()
            response, _ = self.client.call_service(client, req, 10.0)
            out.append(time.perf_counter() - t0)
            if not getattr(response, "success", True):
                raise RuntimeError(f"{name} failed: {getattr(response, 'message', '')}")
        return out

    def cpu_window(self, pids: dict[str, int], run: Callable[[], None]) -> dict[str, float]:
        """CPU share of each process (of one core) while ``run`` spins; "window_s" the wall."""
        c0, t0 = {k: cpu_seconds(p) for k, p in pids.items()}, time.monotonic()
        run()
        wall = time.monotonic() - t0
        return {"window_s": wall, **{k: (cpu_seconds(p) - c0[k]) / wall for k, p in pids.items()}}


@contextlib.contextmanager
def graph(domain: int) -> Iterator[Graph]:
    """A Graph on ``domain`` with its client open; every process is stopped on exit."""
    with tempfile.TemporaryDirectory(prefix="bench-ros-") as tmp:
        g = Graph(domain, Path(tmp))
        try:
            g.open_client()
            yield g
        finally:
            g.close()


def reliable_qos(depth: int) -> Any:
    """A RELIABLE keep-last profile (events, descriptors, the probe of the sensor stream)."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    make: Any = QoSProfile
    return make(depth=depth, reliability=ReliabilityPolicy.RELIABLE)


def pick_domain() -> int:
    """A ROS_DOMAIN_ID in 90-99 (varies with the process id, to dodge a concurrent run)."""
    return 90 + os.getpid() % 10


def parts(out: dict[str, Any], g: Graph, jobs: dict[str, Callable[[Graph], dict[str, Any]]]
          ) -> None:
    """Run each measurement; one that fails is recorded with its error, the rest still run."""
    for name, fn in jobs.items():
        t = time.monotonic()
        try:
            out[name] = fn(g)
        except (RuntimeError, TimeoutError, OSError) as exc:
            out[name] = {"error": f"{type(exc).__name__}: {exc}"}
        out[name]["seconds"] = time.monotonic() - t


def run(p: Prepared, big: Any | None, quick: bool = False) -> dict[str, Any]:
    """The ROS section: the learner's round trips, the stream, the feature node."""
    from bench import ros_learner, ros_stream

    out: dict[str, Any] = {"domain_id": pick_domain()}

    def trigger_ms() -> float | None:
        return out["learner"].get("trigger_floor_ms", {}).get("median")  # type: ignore[no-any-return]

    with graph(out["domain_id"]) as g:
        parts(out, g, {
            "learner": lambda g: ros_learner.round_trips(g, p, 100 if quick else 500, big),
            "stream": lambda g: ros_stream.simulator_stream(g, 4.0 if quick else 10.0),
            "time_scale": lambda g: ros_stream.time_scale_sweep(g, 3.0 if quick else 4.0),
            "descriptors": lambda g: ros_stream.descriptor_latency(
                g, 30.0 if quick else 45.0, 6 if quick else 15, trigger_ms())})
    out["records"] = [r for part in ("learner", "stream", "time_scale", "descriptors")
                      for r in out[part].pop("records", [])]
    return out
