"""Start several node executables as separate processes and stop them together.

Here there is no `ros2 launch`; this is the small part of it the project needs: each node
runs in its own process group, a Ctrl-C or SIGTERM to the supervisor is forwarded to every
child, and a child that does not exit within the grace period is killed. If any child dies,
the others are stopped too, so a broken graph never keeps running half-alive.
A child inherits an ignored SIGINT (a background job of a non-interactive shell has
one) unless it installs its own handler, as every rclpy node does; such a child is killed
after the grace period.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field


@dataclass(frozen=True)
class ProcessSpec:
    """One process of the graph: a display name and its command line."""

    name: str
    argv: tuple[str, ...]
    env: Mapping[str, str] = field(default_factory=dict)


class Supervisor:
    """Owns the child processes of a graph; use as a context manager."""

    def __init__(self, specs: Sequence[ProcessSpec], grace_s: float = 5.0) -> None:
        if not specs:
            raise ValueError("a graph needs at least one process")
        names = [s.name for s in specs]
        if len(set(names)) != len(names):
            raise ValueError(f"process names must be unique, got {names}")
        if grace_s <= 0:
            raise ValueError("grace_s must be positive")
        self._specs = tuple(specs)
        self._grace_s = grace_s
        self._procs: dict[str, subprocess.Popen[bytes]] = {}

    def __enter__(self) -> Supervisor:
        self.start()
        return self

    def __exit__(self, *_exc: object) -> None:
        self.stop()

    def start(self) -> None:
        """Start every process, each in a new session so signals reach it alone."""
        for spec in self._specs:
            env = {**os.environ, **spec.env}
            self._procs[spec.name] = subprocess.Popen(
                list(spec.argv), env=env, start_new_session=True
            )

    def pids(self) -> dict[str, int]:
        """Process ids by name."""
        return {name: p.pid for name, p in self._procs.items()}

    def poll(self) -> dict[str, int | None]:
        """Exit code by name; None while a process runs."""
        return {name: p.poll() for name, p in self._procs.items()}

    def wait_any(self, timeout_s: float | None = None, period_s: float = 0.1) -> str | None:
        """Block until a process exits (returns its name) or the timeout passes (None)."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while deadline is None or time.monotonic() < deadline:
            for name, code in self.poll().items():
                if code is not None:
                    return name
            time.sleep(period_s)
        return None

    def stop(self) -> dict[str, int]:
        """SIGINT every running child, then SIGKILL what outlives the grace period."""
        stop_processes(self._procs.values(), self._grace_s)
        return {name: int(p.returncode) for name, p in self._procs.items()}


def stop_processes(procs: Iterable[subprocess.Popen[bytes]], grace_s: float) -> None:
    """SIGINT the process group of each running process, then SIGKILL the groups of those
    still running once ``grace_s`` has passed (one deadline for all, so stopping a graph
    takes at most the grace period, not one per process). Each process must lead its own
    group (started with ``start_new_session``), or another group would be signalled."""
    procs = list(procs)
    for proc in procs:
        if proc.poll() is None:
            _signal_group(proc, signal.SIGINT)
    deadline = time.monotonic() + grace_s
    for proc in procs:
        try:
            proc.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            _signal_group(proc, signal.SIGKILL)
            proc.wait()


def _signal_group(proc: subprocess.Popen[bytes], sig: signal.Signals) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, sig)
