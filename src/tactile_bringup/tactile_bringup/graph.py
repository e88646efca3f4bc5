"""Node processes and a client of them on one private ROS 2 domain, every wait bounded.

The benchmarks, the live real-data experiment, the demo and the cross-package tests run
the graph the same way, written here once. `NodeGraph`: each node is its installed
executable (found as `ros2 run` finds it) in a process and session of its own, its output
in a log file, all on a ROS_DOMAIN_ID the caller chose so that no other run sees them,
with discovery kept on this machine; they stop as the supervisor stops its children
(SIGINT, SIGKILL after a grace period). `private_client`: the caller's client node
(`NodeClient`: service calls, the explore request, waiting for peers) on an rclpy Context
of its own, not rclpy's global one, so one process may hold several and shut each down
alone.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import uuid
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from rclpy.client import Client
from rclpy.context import Context
from tactile_common.client import SyncClient

from tactile_bringup.bringup import executable
from tactile_bringup.supervisor import stop_processes


def domain_env(domain: int, log_dir: Path) -> dict[str, str]:
    """The variables that put a process on ``domain``, discovering only this machine, with
    its ROS logs in ``log_dir`` and its Python output unbuffered (so a log file shows what a
    process did up to the moment it was stopped)."""
    return {"ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
            "ROS_LOG_DIR": str(log_dir), "PYTHONUNBUFFERED": "1"}


def param_args(params: Mapping[str, object]) -> list[str]:
    """``-p name:=value`` for each parameter, as a node's ``--ros-args`` take it: a list or
    tuple becomes a YAML list of strings, a bool ``true``/``false``."""
    def text(value: object) -> str:
        if isinstance(value, list | tuple):
            return "[" + ", ".join(f"'{v}'" for v in value) + "]"
        return str(value).lower() if isinstance(value, bool) else str(value)

    return [a for name, value in params.items() for a in ("-p", f"{name}:={text(value)}")]


class NodeGraph:
    """Processes on one private domain, started one at a time and stopped together or some
    of them (a benchmark stops a part's nodes before the next part starts its own).

    ``env`` changes the caller's environment for the processes (a value None removes the
    variable). A context manager: leaving it stops every process.
    """

    def __init__(self, domain: int, workdir: Path, env: Mapping[str, str | None] | None = None,
                 grace_s: float = 10.0) -> None:
        merged = {**os.environ, **domain_env(domain, workdir / "ros_log")}
        for key, value in (env or {}).items():
            if value is None:
                merged.pop(key, None)
            else:
                merged[key] = value
        self.domain, self.workdir, self.grace_s = domain, workdir, grace_s
        self.env: dict[str, str] = merged
        """The environment every process of the graph starts with."""
        self.procs: dict[str, subprocess.Popen[bytes]] = {}
        """The processes started so far, by label and start index (``feature_node-2``)."""

    def __enter__(self) -> NodeGraph:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.stop()

    def start(self, argv: Sequence[str], label: str, cwd: Path | None = None
              ) -> subprocess.Popen[bytes]:
        """Start a process in a session of its own (a signal for it reaches it alone); its
        output goes to ``<workdir>/<label>-<n>.log``."""
        name = f"{label}-{len(self.procs)}"
        with open(self.workdir / f"{name}.log", "wb") as log:
            proc = subprocess.Popen(list(argv), env=self.env, cwd=cwd, stdout=log,
                                    stderr=subprocess.STDOUT, start_new_session=True)
        self.procs[name] = proc
        return proc

    def node(self, package: str, exe: str, *ros_args: str, cli: Sequence[str] = (),
             params: Mapping[str, object] | None = None) -> subprocess.Popen[bytes]:
        """Start an installed node executable: ``cli`` are its own arguments, then
        ``--ros-args`` with the parameters and ``ros_args`` (remappings, a params file).
        FileNotFoundError when the executable is not installed."""
        args = [*param_args(params or {}), *ros_args]
        return self.start([executable(package, exe), *cli, *(["--ros-args", *args] if args
                                                              else [])], exe)

    def poll(self) -> dict[str, int | None]:
        """Exit code of each process by its name; None while it runs."""
        return {name: proc.poll() for name, proc in self.procs.items()}

    def tail(self, name: str, lines: int = 5) -> str:
        """The last ``lines`` lines of process ``name``'s log joined by " | ", for an error
        message (the work directory may be a temporary one, gone once the run ends)."""
        text = (self.workdir / f"{name}.log").read_text(errors="replace")
        return " | ".join(text.strip().splitlines()[-lines:]) or "no output"

    def stop(self, procs: Sequence[subprocess.Popen[bytes]] | None = None) -> None:
        """Stop the given processes (None: every one): SIGINT, then SIGKILL what is still
        running ``grace_s`` later."""
        stop_processes(self.procs.values() if procs is None else procs, self.grace_s)


class RefusedError(RuntimeError):
    """A service answered, and its reply says it refused the request (success false)."""


class NodeClient(SyncClient):
    """The calls every driver of the graph makes, on `SyncClient`'s bounded waits."""

    def ready(self, srv_type: Any, name: str, timeout_s: float = 60.0) -> Client:
        """The client of service ``name``, once the service has appeared (TimeoutError
        after ``timeout_s``)."""
        client = self.client(srv_type, name)
        self.wait_for_service(client, timeout_s)
        return client

    def send(self, client: Client, request: Any, timeout_s: float, attempts: int = 1) -> Any:
        """The reply to ``request``, each attempt waiting ``timeout_s`` (only an idempotent
        request may take several); TimeoutError when none came, RefusedError when the reply
        has success false."""
        response, _ = self.call_service(client, request, timeout_s, attempts)
        if not getattr(response, "success", True):
            raise RefusedError(f"{client.srv_name} refused: {response.message}")
        return response

    def call(self, srv_type: Any, name: str, timeout_s: float = 60.0, attempts: int = 1,
             **fields: Any) -> Any:
        """`send` of a request made of ``fields`` to service ``name``, waiting ``timeout_s``
        for the service to appear first."""
        return self.send(self.ready(srv_type, name, timeout_s), srv_type.Request(**fields),
                         timeout_s, attempts)

    def explore(self, object_name: str, n_trials: int, publish_label: bool = True,
                timeout_s: float = 10.0, attempts: int = 3) -> tuple[Any, int]:
        """/biotac_sim/explore with a request_id, sent again (same id) when the reply is
        lost, so the trials are queued once; returns (response, attempts that timed out)."""
        from tactile_interfaces.srv import Explore

        request = Explore.Request(object_name=object_name, n_trials=n_trials,
                                  publish_label=publish_label, request_id=uuid.uuid4().hex)
        return self.call_service(self.ready(Explore, "/biotac_sim/explore"), request,
                                 timeout_s, attempts)

    def wait_for_peers(self, counts: Mapping[str, int], what: str, publishers: bool = False,
                       timeout_s: float = 60.0) -> None:
        """Spin until each topic has at least its count of subscribers (or publishers): a
        message published before its subscriber matched would be lost to it."""
        count = self.node.count_publishers if publishers else self.node.count_subscribers
        self.spin_until(lambda: all(count(t) >= n for t, n in counts.items()), timeout_s, what)


@contextlib.contextmanager
def private_context(domain: int, signal_handlers: bool = True) -> Iterator[Context]:
    """An initialised rclpy Context on ``domain``, discovery on this machine, shut down on
    leaving. With ``signal_handlers`` False rclpy installs no SIGINT handler, so Ctrl-C
    raises KeyboardInterrupt in the caller (rclpy's handler only shuts the context down and
    would leave a caller's loop spinning until its timeout)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # rmw reads it at init
    context = Context()
    rclpy.init(context=context, domain_id=domain,
               signal_handler_options=None if signal_handlers else SignalHandlerOptions.NO)
    try:
        yield context
    finally:
        context.try_shutdown()


@contextlib.contextmanager
def private_client(name: str, domain: int, step_s: float = 0.05,
                   signal_handlers: bool = True) -> Iterator[NodeClient]:
    """A NodeClient on a `private_context` of ``domain``, closed, then its context shut
    down, on leaving."""
    with private_context(domain, signal_handlers) as context:
        client = NodeClient(name, context, step_s)
        try:
            yield client
        finally:
            client.close()
