"""Fixtures for the cross-package tests: isolated ROS 2 domains and node processes."""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
DATASET = SHARED / "datasets" / "biotac_slide_20_50" / "biotac_slide_20_50.npz"
_domains = itertools.count((os.getpid() * 7) % 60)


def _ros_available() -> bool:
    try:
        import rclpy  # noqa: F401

        import tactile_interfaces.msg  # noqa: F401
    except ImportError:
        return False
    return True


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Tests marked `ros` need the built workspace; skip them with a reason without it."""
    if _ros_available():
        return
    skip = pytest.mark.skip(reason="rclpy/tactile_interfaces not importable: run `make build`")
    for item in items:
        if "ros" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def domain_id() -> int:
    """A ROS_DOMAIN_ID no other test of this run uses (1..100)."""
    return 1 + next(_domains) % 100


@pytest.fixture
def ros_env(domain_id: int, tmp_path: Path) -> dict[str, str]:
    """Environment for node processes: isolated domain, localhost discovery, own log dir."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_LOG_DIR"] = str(tmp_path / "ros_log")
    env["PYTHONUNBUFFERED"] = "1"
    return env


def node_executable(package: str, name: str) -> str:
    """The installed executable, where `ros2 run` looks for it (found as `bringup` does)."""
    from tactile_bringup.bringup import executable

    try:
        return executable(package, name)
    except FileNotFoundError as exc:
        pytest.fail(str(exc))


@pytest.fixture
def start_node(
    ros_env: dict[str, str], tmp_path: Path
) -> Iterator[Callable[..., subprocess.Popen[bytes]]]:
    """Start node executables in the test's domain; all are stopped (SIGINT) at teardown."""
    procs: list[subprocess.Popen[bytes]] = []

    def _start(
        package: str, exe: str, *ros_args: str, cli: tuple[str, ...] = ()
    ) -> subprocess.Popen[bytes]:
        argv = [node_executable(package, exe), *cli]
        if ros_args:
            argv += ["--ros-args", *ros_args]
        log = open(tmp_path / f"{exe}-{len(procs)}.log", "wb")  # noqa: SIM115
        proc = subprocess.Popen(argv, env=ros_env, stdout=log, stderr=subprocess.STDOUT)
        procs.append(proc)
        return proc

    yield _start
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    deadline = time.monotonic() + 10.0
    for proc in procs:
        try:
            proc.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture
def rclpy_context(domain_id: int) -> Iterator[object]:
    """An initialised rclpy context on the test's domain, shut down afterwards."""
    import rclpy
    from rclpy.context import Context

    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    yield context
    context.try_shutdown()


@pytest.fixture
def client(rclpy_context: object) -> Iterator[object]:
    """A test-side ROS client (tests/ros_client.py) on the test's context, closed afterwards."""
    from ros_client import RosClient

    c = RosClient(rclpy_context)
    yield c
    c.close()
