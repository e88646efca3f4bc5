"""ROS 2 round trips of the real node executables, each beside a trivial node as its floor.

Every node runs as its own process (the installed executables, as `ros2 run` would start
them) on a private ROS_DOMAIN_ID in 90-99 with discovery limited to this machine; the
bench process hosts one rclpy client node. CPU shares come from /proc/<pid>/stat
(utime + stime over a wall-clock window), memory from /proc/<pid>/status (VmRSS).
Every wait is bounded, so a node that does not come up costs seconds, not the run.
"""

from __future__ import annotations

import contextlib
import gc
import os
import shutil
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

import numpy as np
from tactile_bringup.bringup import executable

from bench import BLAS_THREADS_FROM_USER
from bench.common import ROOT, cpu_seconds, profile, quantiles, ratio, rss_mb

if TYPE_CHECKING:  # the learning benchmarks import the learner; the graph client does not
    from bench.learning import Prepared

FRAME_NS = 10_000_000
SCALES: tuple[float, ...] = (2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 50.0, 100.0)
"""time_scale values tried, in order, until two in a row are not sustained."""
GOAL_DESCRIPTOR_LATENCY_MS = 20.0
DESCRIPTOR_TOPIC = "/texture_features/descriptors"
NOGRACE_NODE = "texture_features_nograce"


def _param(name: str, value: object) -> list[str]:
    if isinstance(value, list):
        text = "[" + ", ".join(f"'{v}'" for v in value) + "]"
    elif isinstance(value, bool):
        text = "true" if value else "false"
    else:
        text = str(value)
    return ["-p", f"{name}:={text}"]


@dataclass
class Graph:
    """Node processes on one private domain, plus the in-process rclpy client."""

    domain: int
    workdir: Path
    procs: list[subprocess.Popen[bytes]] = field(default_factory=list)
    context: Any = None
    client: Any = None
    node: Any = None
    executor: Any = None

    def env(self, overrides: dict[str, str] | None = None) -> dict[str, str]:
        """Environment of node processes: private domain, localhost, the user's BLAS setting."""
        env = dict(os.environ)
        env.update(ROS_DOMAIN_ID=str(self.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                   ROS_LOG_DIR=str(self.workdir / "ros_log"), PYTHONUNBUFFERED="1")
        if BLAS_THREADS_FROM_USER is None:
            env.pop("OPENBLAS_NUM_THREADS", None)
        else:
            env["OPENBLAS_NUM_THREADS"] = BLAS_THREADS_FROM_USER
        env.update(overrides or {})
        return env

    def start(self, argv: list[str], label: str, overrides: dict[str, str] | None = None
              ) -> subprocess.Popen[bytes]:
        """Start a process; its output goes to a log file in the work directory."""
        log = open(self.workdir / f"{label}-{len(self.procs)}.log", "wb")  # noqa: SIM115
        proc = subprocess.Popen(argv, env=self.env(overrides), stdout=log,
                                stderr=subprocess.STDOUT, cwd=ROOT)
        self.procs.append(proc)
        return proc

    def node_proc(self, package: str, exe: str, params: dict[str, object],
                  extra: tuple[str, ...] = (), overrides: dict[str, str] | None = None
                  ) -> subprocess.Popen[bytes]:
        """Start an installed node executable with parameters."""
        args = [a for k, v in params.items() for a in _param(k, v)]
        return self.start([executable(package, exe), "--ros-args", *args, *extra], exe,
                          overrides)

    def helper(self, *args: str) -> subprocess.Popen[bytes]:
        """Start one of bench.ros_helpers' trivial nodes."""
        return self.start([sys.executable, "-m", "bench.ros_helpers", *args], "helper-" + args[0])

    def stop(self, proc: subprocess.Popen[bytes]) -> None:
        """SIGINT, then kill after 10 s."""
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()

    def open_client(self) -> None:
        import rclpy
        from rclpy.context import Context
        from tactile_common.client import SyncClient

        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain)
        self.client = SyncClient("bench_client", self.context, step_s=0.02)
        self.node, self.executor = self.client.node, self.client.executor

    def close(self) -> None:
        for proc in self.procs:
            self.stop(proc)
        if self.client is not None:
            self.client.close()
            self.context.try_shutdown()

    # -- client helpers ----------------------------------------------------------------
    def spin_until(self, condition: Callable[[], bool], timeout_s: float, what: str,
                   fail: bool = True) -> None:
        """Spin until condition() holds; on timeout raise (or, with fail=False, return)."""
        self.client.spin_until(condition, timeout_s, what, fail)

    def spin_for(self, seconds: float) -> None:
        self.client.spin_for(seconds, 0.005)

    def call(self, srv_type: Any, name: str, timeout_s: float = 60.0, **fields: Any) -> Any:
        """One service call, waiting for the service first; raises on timeout."""
        response, _ = self.client.call_service(
            self._client(srv_type, name, timeout_s), srv_type.Request(**fields), timeout_s)
        return response

    def explore(self, object_name: str, n_trials: int, publish_label: bool = True,
                timeout_s: float = 10.0, attempts: int = 3) -> tuple[Any, int]:
        """/biotac_sim/explore with a request_id, sent again (same id) when the reply is
        lost, so the trials are queued once; returns (response, attempts that timed out)."""
        from tactile_interfaces.srv import Explore

        request = Explore.Request(object_name=object_name, n_trials=n_trials,
                                  publish_label=publish_label, request_id=uuid.uuid4().hex)
        return self.client.call_service(  # type: ignore[no-any-return]
            self._client(Explore, "/biotac_sim/explore", 60.0), request, timeout_s, attempts)

    def _client(self, srv_type: Any, name: str, timeout_s: float) -> Any:
        client = self.client.client(srv_type, name)
        self.client.wait_for_service(client, timeout_s)
        return client

    def timed_calls(self, srv_type: Any, name: str, requests: list[Any]) -> list[float]:
        """Round-trip seconds of each request, sent one after the other."""
        client = self._client(srv_type, name, 60.0)
        out = []
        for req in requests:
            t0 = time.perf_counter()
            response, _ = self.client.call_service(client, req, 10.0)
            dt = time.perf_counter() - t0
            if not getattr(response, "success", True):
                raise RuntimeError(f"{name} failed: {getattr(response, 'message', '')}")
            out.append(dt)
        return out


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


# -- the tactile stream ------------------------------------------------------------------
@dataclass
class StreamRecorder:
    """Receipt times and header stamps of a BiotacAll topic (sensor QoS)."""

    recv_mono_ns: list[int] = field(default_factory=list)
    recv_wall_ns: list[int] = field(default_factory=list)
    stamp_ns: list[int] = field(default_factory=list)

    def __call__(self, msg: Any) -> None:
        self.recv_mono_ns.append(time.monotonic_ns())
        self.recv_wall_ns.append(time.time_ns())
        self.stamp_ns.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)

    def clear(self) -> None:
        self.recv_mono_ns.clear()
        self.recv_wall_ns.clear()
        self.stamp_ns.clear()


def stream_stats(rec: StreamRecorder, nominal_hz: float) -> dict[str, float]:
    """Rate, receipt jitter, lateness against the stamp, and frames lost (stamp gaps)."""
    recv = np.asarray(rec.recv_mono_ns, dtype=np.int64)
    stamps = np.asarray(rec.stamp_ns, dtype=np.int64)
    n = recv.size
    if n < 3:
        return {"received": float(n), "rate_hz": 0.0, "lost": float("nan")}
    wall = (recv[-1] - recv[0]) / 1e9
    dt = np.diff(recv) / 1e6
    ds = np.diff(stamps)
    step = 1e9 / 100.0  # stamps advance 10 ms of simulated time per frame
    gaps = np.rint(ds[ds > 0] / step) - 1
    lost = float(np.sum(np.maximum(gaps, 0)))
    late = (np.asarray(rec.recv_wall_ns, dtype=np.int64) - stamps) / 1e6
    return {
        "received": float(n),
        "window_s": wall,
        "rate_hz": (n - 1) / wall,
        "rate_over_nominal": (n - 1) / wall / nominal_hz,
        "interval_ms_median": float(np.median(dt)),
        "interval_ms_std": float(np.std(dt)),
        "interval_ms_p99_abs_dev": float(np.percentile(np.abs(dt - 1e3 / nominal_hz), 99)),
        "lateness_ms_median": float(np.median(late)),
        "lateness_ms_p99": float(np.percentile(late, 99)),
        "sim_seconds_per_wall_second": float((stamps[-1] - stamps[0]) / 1e9 / wall),
        "lost": lost,
        "lost_fraction": lost / (lost + n),
        "out_of_order_or_duplicate": float(np.sum(ds <= 0)),
    }


def _measure_stream(g: Graph, proc: subprocess.Popen[bytes], topic: str, nominal_hz: float,
                    warmup_s: float, window_s: float, reliable_probe: bool = False
                    ) -> dict[str, Any]:
    """Subscribe ``topic``, wait for data, then record a window with the publisher's CPU."""
    from rclpy.event_handler import SubscriptionEventCallbacks
    from tactile_common.qos import SENSOR_STREAM_QOS

    from tactile_interfaces.msg import BiotacAll

    rec = StreamRecorder()
    sub = g.node.create_subscription(BiotacAll, topic, rec, SENSOR_STREAM_QOS)
    probe: dict[str, int] = {"received": 0, "incompatible_qos_events": 0}
    psub = None
    if reliable_probe:
        def on_probe(_msg: Any) -> None:
            probe["received"] += 1

        def on_incompatible(info: Any) -> None:
            probe["incompatible_qos_events"] = int(info.total_count)

        psub = g.node.create_subscription(
            BiotacAll, topic, on_probe, reliable_qos(1000),
            event_callbacks=SubscriptionEventCallbacks(incompatible_qos=on_incompatible))
    try:
        g.spin_until(lambda: len(rec.stamp_ns) > 0, 60.0, f"first message on {topic}")
        g.spin_for(warmup_s)
        rec.clear()
        probe["received"] = 0
        c0, cc0, t0 = cpu_seconds(proc.pid), time.process_time(), time.monotonic()
        g.spin_for(window_s)
        c1, cc1, t1 = cpu_seconds(proc.pid), time.process_time(), time.monotonic()
    finally:
        g.node.destroy_subscription(sub)
        if psub is not None:
            g.node.destroy_subscription(psub)
    out: dict[str, Any] = stream_stats(rec, nominal_hz)
    out["publisher_cpu_share"] = (c1 - c0) / (t1 - t0)
    out["subscriber_cpu_share"] = (cc1 - cc0) / (t1 - t0)
    out["publisher_rss_mb"] = rss_mb(proc.pid)
    if reliable_probe:
        out["reliable_subscriber"] = probe
    return out


def simulator_stream(g: Graph, window_s: float) -> dict[str, Any]:
    """The simulator at time_scale 1 beside the trivial 100 Hz publisher (the floor)."""
    sim_params: dict[str, object] = {"explore_objects": ["rough ball", "spray", "soap"],
                                     "trials_per_object": 1000}
    sim = g.node_proc("biotac_driver_sim", "biotac_sim_node", sim_params)
    try:
        s = _measure_stream(g, sim, "/rh/tactile", 100.0, 1.0, window_s, reliable_probe=True)
    finally:
        g.stop(sim)
    floor_proc = g.helper("pub", "--rate", "100")
    try:
        f = _measure_stream(g, floor_proc, "/bench/tactile", 100.0, 1.0, window_s)
    finally:
        g.stop(floor_proc)
    return {"simulator": s, "floor_trivial_publisher": f,
            "cpu_over_floor": ratio(s["publisher_cpu_share"], f["publisher_cpu_share"]),
            "jitter_over_floor": ratio(s["interval_ms_std"], f["interval_ms_std"])}


def time_scale_sweep(g: Graph, scales: tuple[float, ...], window_s: float) -> dict[str, Any]:
    """Delivery to a sensor-QoS subscriber at each time_scale; highest without loss."""
    rows: list[dict[str, Any]] = []
    for scale in scales:
        if len(rows) >= 2 and not rows[-1]["sustained"] and not rows[-2]["sustained"]:
            break
        sim = g.node_proc("biotac_driver_sim", "biotac_sim_node", {
            "explore_objects": ["rough ball", "spray", "soap"], "trials_per_object": 1000,
            "time_scale": scale})
        try:
            r = _measure_stream(g, sim, "/rh/tactile", 100.0 * scale, 1.0, window_s)
        finally:
            g.stop(sim)
        r["time_scale"] = scale
        r["sustained"] = bool(r["lost"] == 0 and r["sim_seconds_per_wall_second"]
                              >= 0.98 * scale)
        rows.append(r)
    ok = [r["time_scale"] for r in rows if r["sustained"]]
    highest = 0.0
    for r in rows:  # the highest scale below which every tested scale was sustained
        if not r["sustained"]:
            break
        highest = r["time_scale"]
    return {"rows": rows, "highest_sustained": highest, "sustained_scales": ok}


# -- descriptors --------------------------------------------------------------------------
def descriptor_latency(g: Graph, max_wait_s: float, n_trials: int) -> dict[str, Any]:
    """Trial end → descriptor, for the feature node as shipped and with grace_s 0; CPU shares.

    The simulator runs short trials (1 s slides, 0.3 s rest) at time_scale 1; the
    do-nothing sensor-QoS subscriber beside them is the CPU floor of reading the stream.
    """

    from tactile_interfaces.msg import ExplorationTrial, TextureDescriptor

    reliable = reliable_qos(100)
    ends: dict[int, tuple[int, int, int]] = {}
    got: dict[str, dict[int, tuple[int, int]]] = {"shipped": {}, "grace_0": {}}

    def on_trial(msg: Any) -> None:
        if msg.phase == ExplorationTrial.PHASE_END:
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            ends[int(msg.trial_id)] = (time.monotonic_ns(), time.time_ns(), stamp)

    def on_desc(which: str) -> Callable[[Any], None]:
        def cb(msg: Any) -> None:
            got[which][int(msg.trial_id)] = (time.monotonic_ns(), time.time_ns())
        return cb

    subs = [g.node.create_subscription(ExplorationTrial, "/exploration/trial", on_trial, reliable),
            g.node.create_subscription(TextureDescriptor, DESCRIPTOR_TOPIC,
                                       on_desc("shipped"), reliable),
            g.node.create_subscription(TextureDescriptor, f"/{NOGRACE_NODE}/descriptors",
                                       on_desc("grace_0"), reliable)]
    feat = g.node_proc("texture_features", "texture_features_node", {})
    feat0 = g.node_proc("texture_features", "texture_features_node", {"grace_s": 0.0},
                        ("-r", f"__node:={NOGRACE_NODE}"))
    sink = g.helper("sink", "--topic", "/rh/tactile")
    sim = None
    try:
        g.spin_until(lambda: g.node.count_publishers(DESCRIPTOR_TOPIC) >= 1
                     and g.node.count_publishers(f"/{NOGRACE_NODE}/descriptors") >= 1,
                     60.0, "the feature nodes")
        g.spin_until(lambda: g.node.count_subscribers("/rh/tactile") >= 2, 60.0,
                     "the feature nodes' subscriptions")
        sim = g.node_proc("biotac_driver_sim", "biotac_sim_node", {
            "explore_objects": ["rough ball", "spray", "soap", "apple"],
            "trials_per_object": 100, "sliding_duration_s": 1.0, "rest_s": 0.3})
        g.spin_until(lambda: len(got["shipped"]) >= 1, 60.0, "the first descriptor")
        pids = {"feature_node": feat.pid, "feature_node_grace0": feat0.pid,
                "floor_sink": sink.pid, "simulator": sim.pid}
        c0 = {k: cpu_seconds(p) for k, p in pids.items()}
        t0 = time.monotonic()
        first = len(got["shipped"])
        deadline = t0 + max_wait_s
        while len(got["shipped"]) - first < n_trials and time.monotonic() < deadline:
            g.executor.spin_once(timeout_sec=0.005)
        g.spin_for(0.3)
        wall = time.monotonic() - t0
        cpu = {k: (cpu_seconds(p) - c0[k]) / wall for k, p in pids.items()}
        rss = {k: rss_mb(p) for k, p in pids.items()}
    finally:
        for s in subs:
            g.node.destroy_subscription(s)
        for proc in (sim, feat, feat0, sink):
            if proc is not None:
                g.stop(proc)
    out: dict[str, Any] = {"window_s": wall, "cpu_share": cpu, "rss_mb": rss,
                           "feature_cpu_over_floor": ratio(cpu["feature_node"],
                                                           cpu["floor_sink"])}
    for which, table in got.items():
        recv = [(table[t][0] - ends[t][0]) / 1e6 for t in table if t in ends]
        stamp = [(table[t][1] - ends[t][2]) / 1e6 for t in table if t in ends]
        transit = [(ends[t][1] - ends[t][2]) / 1e6 for t in table if t in ends]
        if not recv:
            out[which] = {"trials": 0}
            continue
        out[which] = {"trials": len(recv), "from_end_event_receipt_ms": quantiles(recv),
                      "from_end_stamp_ms": quantiles(stamp),
                      "end_event_transit_ms": quantiles(transit)}
    for which in got:
        if out[which].get("trials"):
            med = out[which]["from_end_event_receipt_ms"]["median"]
            out[which]["goal_met"] = med <= GOAL_DESCRIPTOR_LATENCY_MS
    out["goal_ms"] = GOAL_DESCRIPTOR_LATENCY_MS
    return out


# -- the learner --------------------------------------------------------------------------
def _table_file(p: Prepared, directory: Path) -> str:
    from texture_features.table import DescriptorTable

    X = p.data.prior.X_train
    n = X.shape[0]
    table = DescriptorTable(
        values=X, names=p.data.names, blocks=p.data.names,
        labels=tuple(str(v) for v in p.data.prior.y_train), trial_ids=np.arange(n),
        fingers=("ff,mf",) * n, missing_fraction=np.zeros(n), sources=("bench",) * n)
    return str(table.save(directory / "priors.npz"))


def save_big_learner(p: Prepared, model: Any, directory: Path) -> dict[str, Any]:
    """A learner state with the big synthetic prior group, saved with the library's store.

    The façade trains its 10 priors on the same standardised data as the synthetic
    group, so its support, kernel and C are the group's; its prior arrays are replaced
    by the group's and the state goes through the store's decoder (validated).
    """
    from transfer_learner.codec import decode, encode
    from transfer_learner.learner import TransferLearner
    from transfer_learner.store import save_state

    learner = TransferLearner()
    learner.train_priors(p.data.prior.X_train, [str(v) for v in p.data.prior.y_train],
                         names=p.data.names)
    arrays, meta = encode(learner.snapshot())
    if not (np.allclose(arrays["priors.support"], model.support)
            and np.isclose(meta["priors"]["gamma"], model.kernel.gamma)
            and np.isclose(meta["priors"]["C"], model.C)):
        raise RuntimeError("the synthetic prior group does not share the façade's priors")
    arrays.update({"priors.alpha": model.alpha, "priors.bias": model.bias,
                   "priors.classes": np.asarray(model.classes, dtype=np.str_),
                   "priors.loo_auc": model.loo_auc, "priors.loo_auc_z": model.loo_auc_z})
    meta["priors"]["result"]["priors"] = list(model.classes)
    t0 = time.perf_counter()
    save_state(decode(arrays, meta), directory)
    return {"priors": model.n_classes, "save_s": time.perf_counter() - t0,
            "state_mb": sum(f.stat().st_size for f in directory.iterdir()) / 2**20}


def learner_round_trips(g: Graph, p: Prepared, calls: int, big: Any | None,
                        blas_threads: str | None = None) -> dict[str, Any]:
    """classify and add_sample latency vs Trigger; learner RSS at 10 and (given big) many priors.

    ``blas_threads`` sets OPENBLAS_NUM_THREADS for the learner node (None: as the user
    has it). The library's own classify time on the same descriptors, in this process,
    splits the round trip into learning and ROS.
    """
    from std_srvs.srv import Trigger

    from bench.ros_helpers import TRIGGER_SERVICE
    from tactile_interfaces.srv import Classify, TrainPriors

    overrides = None if blas_threads is None else {"OPENBLAS_NUM_THREADS": blas_threads}
    learner = g.node_proc("transfer_learner", "transfer_learner_node", {}, overrides=overrides)
    trigger = g.helper("trigger")
    names = list(p.data.names)
    raw_test = p.data.new.X_test
    out: dict[str, Any] = {"calls": calls, "learner_openblas_num_threads":
                           g.env(overrides).get("OPENBLAS_NUM_THREADS", "unset")}
    try:
        res = g.call(TrainPriors, "/transfer_learner/train_priors",
                     descriptor_file=_table_file(p, g.workdir))
        if not res.success:
            raise RuntimeError(f"train_priors failed: {res.message}")
        out["add_sample_ms"] = quantiles([1e3 * v for v in _task_stream(g, p)])
        creq = [Classify.Request(values=raw_test[i % raw_test.shape[0]].tolist(), names=names)
                for i in range(calls)]
        treq = [Trigger.Request() for _ in range(calls)]
        g.timed_calls(Classify, "/transfer_learner/classify", creq[:20])  # warm-up
        g.timed_calls(Trigger, TRIGGER_SERVICE, treq[:20])
        cls_t: list[float] = []
        trg_t: list[float] = []
        for start in range(0, calls, 25):  # interleaved blocks: both see the same load
            cls_t += g.timed_calls(Classify, "/transfer_learner/classify",
                                   creq[start : start + 25])
            trg_t += g.timed_calls(Trigger, TRIGGER_SERVICE, treq[start : start + 25])
        out["classify_ms"] = quantiles([1e3 * v for v in cls_t])
        out["trigger_floor_ms"] = quantiles([1e3 * v for v in trg_t])
        out["classify_over_floor_p50"] = ratio(out["classify_ms"]["median"],
                                               out["trigger_floor_ms"]["median"])
        out["classify_over_floor_p99"] = ratio(out["classify_ms"]["p99"],
                                               out["trigger_floor_ms"]["p99"])
        out["library_classify_ms"] = _library_classify_ms(p, names)
        out["rss_mb"] = {"learner_10_priors": rss_mb(learner.pid),
                         "floor_trigger_node": rss_mb(trigger.pid)}
        if big is not None:
            out["many_priors"] = _learner_many_priors(g, p, big, learner.pid, creq)
    finally:
        g.stop(learner)
        g.stop(trigger)
    return out


def _task_stream(g: Graph, p: Prepared) -> list[float]:
    """A new hybrid task, then the task stream through add_sample: seconds per call."""
    from tactile_interfaces.srv import AddSample, ResetTask

    names = list(p.data.names)
    X, labels = p.data.new.X_train, [str(v) for v in p.data.new.y_train]
    g.call(ResetTask, "/transfer_learner/reset_task", method="hybrid")
    return g.timed_calls(AddSample, "/transfer_learner/add_sample", [
        AddSample.Request(values=X[i].tolist(), names=names, label=labels[i])
        for i in p.stream])


def _library_classify_ms(p: Prepared, names: list[str]) -> dict[str, float]:
    """TransferLearner.classify in this process, after the same task stream (ms per call)."""
    from transfer_learner.learner import TransferLearner

    learner = TransferLearner()
    learner.train_priors(p.data.prior.X_train, [str(v) for v in p.data.prior.y_train],
                         names=p.data.names)
    learner.reset_task("hybrid")
    for i in p.stream:
        learner.add_sample(p.data.new.X_train[i], str(p.data.new.y_train[i]), names)
    X = p.data.new.X_test
    times = []
    for i in range(200):
        t0 = time.perf_counter()
        learner.classify(X[i % X.shape[0]], names)
        times.append(1e3 * (time.perf_counter() - t0))
    return quantiles(times)


def _learner_many_priors(g: Graph, p: Prepared, big: Any, pid: int,
                         creq: list[Any]) -> dict[str, Any]:
    """Load the big prior bank into the running node (load_models) and measure it there."""
    from tactile_interfaces.srv import Classify, LoadModels

    directory = g.workdir / "big-model"
    info = save_big_learner(p, big, directory)
    t0 = time.perf_counter()
    res = g.call(LoadModels, "/transfer_learner/load_models", timeout_s=120.0,
                 directory=str(directory))
    info["load_models_s"] = time.perf_counter() - t0
    if not res.success:
        raise RuntimeError(f"load_models failed: {res.message}")
    adds = _task_stream(g, p)
    info["add_sample_ms"] = quantiles([1e3 * v for v in adds])
    info["first_repeat_add_sample_ms"] = 1e3 * adds[len(p.classes)]
    cls = g.timed_calls(Classify, "/transfer_learner/classify", creq[:100])
    info["classify_ms"] = quantiles([1e3 * v for v in cls])
    info["rss_mb"] = rss_mb(pid)
    info["peak_rss_mb"] = rss_mb(pid, peak=True)
    shutil.rmtree(directory, ignore_errors=True)
    return info


def node_profiles(domain: int, ticks: int, p: Prepared | None = None) -> dict[str, Any]:
    """cProfile of the simulator's and the feature node's per-frame work, in this process.

    The node classes are built on this process's default rclpy context (a private
    domain, nobody subscribed); the simulator's publishers are wrapped to keep the
    messages, which then feed the feature node's callbacks. This splits a node's CPU
    into library work, message conversion and rclpy.
    """
    import rclpy
    from biotac_driver_sim.node import BiotacSimNode
    from texture_features.node import TextureFeaturesNode

    from tactile_interfaces.msg import ExplorationTrial

    class Keep:
        """Publisher stand-in that forwards every message and keeps it, in order."""

        def __init__(self, inner: Any, kept: list[Any]) -> None:
            self.inner, self.kept = inner, kept

        def publish(self, msg: Any) -> None:
            self.inner.publish(msg)
            self.kept.append(msg)

    rclpy.init(domain_id=domain)
    try:
        sim: Any = BiotacSimNode()
        sched = sim._scheduler
        for name in ("rough ball", "spray", "soap", "apple") * 5:
            sched.request(name, 1)
        for _ in range(50):
            sched.tick()
        t0 = time.perf_counter()
        for _ in range(ticks):
            sched.tick()
        lib_us = 1e6 * (time.perf_counter() - t0) / ticks
        t0 = time.perf_counter()
        for _ in range(ticks):
            sim._publish(sched.tick())
        total_us = 1e6 * (time.perf_counter() - t0) / ticks
        sim_prof = profile(lambda: sim._publish(sched.tick()), ticks, "biotac_driver_sim/")
        kept: list[Any] = []
        sim._tactile_pub = Keep(sim._tactile_pub, kept)
        sim._trial_pub = Keep(sim._trial_pub, kept)
        for _ in range(2 * ticks):
            sim._publish(sched.tick())
        sim.destroy_node()
        # The kept messages are many live objects: keep them out of the garbage
        # collector's scans, or its passes would be charged to the feature node.
        gc.collect()
        gc.freeze()

        def feed(node: Any, msgs: list[Any]) -> Callable[[], None]:
            queue = iter(msgs)

            def one() -> None:
                msg = next(queue)
                if isinstance(msg, ExplorationTrial):
                    node._on_event(msg)
                else:
                    node._on_frame(msg)
            return one

        n_frames = sum(1 for m in kept if not isinstance(m, ExplorationTrial))
        feat: Any = TextureFeaturesNode()
        step = feed(feat, kept)
        t0 = time.perf_counter()
        for _ in kept:
            step()
        feat_us = 1e6 * (time.perf_counter() - t0) / max(1, n_frames)
        descriptors = feat._published
        feat.destroy_node()
        feat = TextureFeaturesNode()
        feat_prof = profile(feed(feat, kept), len(kept), "texture_features/")
        feat.destroy_node()
        learner = _classify_handler(p) if p is not None else None
    finally:
        gc.unfreeze()
        rclpy.try_shutdown()
    return {
        "simulator": {"ticks": ticks, "library_tick_us": lib_us, "tick_and_publish_us": total_us,
                      "max_time_scale_one_core": 1e4 / total_us, "profile": sim_prof},
        "feature_node": {"frames": n_frames, "trial_events": len(kept) - n_frames,
                         "descriptors": descriptors, "us_per_frame": feat_us,
                         "profile": feat_prof},
        "learner_classify_handler": learner,
    }


def _classify_handler(p: Prepared, calls: int = 300) -> dict[str, Any]:
    """The learner node's classify handler called directly (no transport), after the stream."""
    from transfer_learner.node import TransferLearnerNode

    from tactile_interfaces.srv import Classify

    node: Any = TransferLearnerNode()
    try:
        names = list(p.data.names)
        lib = node._learner
        lib.train_priors(p.data.prior.X_train, [str(v) for v in p.data.prior.y_train],
                         names=names)
        lib.reset_task("hybrid")
        for i in p.stream:
            lib.add_sample(p.data.new.X_train[i], str(p.data.new.y_train[i]), names)
        serve = node._guard(node._classify, Classify.Response)
        X = p.data.new.X_test
        reqs = [Classify.Request(values=X[i % X.shape[0]].tolist(), names=names)
                for i in range(calls)]
        times = []
        for req in reqs:
            t0 = time.perf_counter()
            res = serve(req, Classify.Response())
            times.append(1e3 * (time.perf_counter() - t0))
            if not res.success:
                raise RuntimeError(f"classify handler failed: {res.message}")
        t0 = time.perf_counter()
        for i in range(calls):
            Classify.Request(values=X[i % X.shape[0]].tolist(), names=names)
        build_ms = 1e3 * (time.perf_counter() - t0) / calls
        return {"handler_ms": quantiles(times), "build_request_ms": build_ms,
                "profile": profile(lambda: serve(reqs[0], Classify.Response()), calls,
                                   "transfer_learner/")}
    finally:
        node.destroy_node()


IMPORT_SETS: tuple[tuple[str, str], ...] = (
    ("rclpy", "import rclpy"),
    ("rclpy + numpy", "import rclpy, numpy"),
    ("rclpy + numpy + scipy.optimize", "import rclpy, numpy, scipy.optimize"),
    ("rclpy + numpy + scipy.stats", "import rclpy, numpy, scipy.stats"),
    ("transfer_learner.node (all the learner node imports)",
     "import rclpy, transfer_learner.node"),
)


def import_rss() -> dict[str, float]:
    """RSS (MB) of a fresh Python process after each set of imports: where node memory goes."""
    out = {}
    for label, stmt in IMPORT_SETS:
        code = (f"{stmt}\nfrom pathlib import Path\nprint(next(l.split()[1] for l in "
                "Path('/proc/self/status').read_text().splitlines() if l.startswith('VmRSS')))")
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             timeout=60, check=True, cwd=ROOT)
        out[label] = int(res.stdout.strip()) / 1024.0
    return out


def in_process_memory(big: Any) -> dict[str, Any]:
    """RSS of this process with the big bank, and the bank's array bytes (the floor)."""
    return {"priors": big.n_classes, "rss_mb": rss_mb(),
            "bank_arrays_mb": (big.alpha.nbytes + big.support.nbytes + big.bias.nbytes) / 2**20}


def run(p: Prepared, big: Any | None, quick: bool = False) -> dict[str, Any]:
    """All ROS measurements on one private domain; each part timed (seconds)."""
    domain = pick_domain()
    window = 4.0 if quick else 10.0
    calls = 100 if quick else 500
    out: dict[str, Any] = {"domain_id": domain}
    parts: list[tuple[str, Callable[[Graph], dict[str, Any]]]] = [
        ("learner", lambda g: learner_round_trips(g, p, calls, big)),
        ("stream", lambda g: simulator_stream(g, window)),
        ("time_scale", lambda g: time_scale_sweep(g, SCALES, 3.0 if quick else 4.0)),
        ("descriptors", lambda g: descriptor_latency(g, 30.0 if quick else 45.0,
                                                     6 if quick else 15)),
    ]
    if BLAS_THREADS_FROM_USER != "1":  # also measure the node as scripts/env.sh would run it
        parts.insert(1, ("learner_blas1", lambda g: learner_round_trips(g, p, calls, None, "1")))
    with graph(domain) as g:
        for name, fn in parts:
            t = time.monotonic()
            try:
                out[name] = fn(g)
            except (RuntimeError, TimeoutError, OSError) as exc:
                out[name] = {"error": f"{type(exc).__name__}: {exc}"}
            out[name]["seconds"] = time.monotonic() - t
    out["import_rss_mb"] = import_rss()
    t = time.monotonic()
    try:
        out["node_profiles"] = node_profiles(domain, 300 if quick else 1000, p)
    except (RuntimeError, OSError) as exc:
        out["node_profiles"] = {"error": f"{type(exc).__name__}: {exc}"}
    out["node_profiles"]["seconds"] = time.monotonic() - t
    return out
