"""Fixtures for the cross-package tests: isolated ROS 2 domains and node processes."""

from __future__ import annotations

import itertools
import os
import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:
    from tactile_bringup.graph import NodeGraph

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
def node_graph(domain_id: int, tmp_path: Path) -> Iterator[NodeGraph]:
    """The test's node processes (tactile_bringup.graph): its domain, logs in tmp_path;
    every process still running at teardown is stopped (SIGINT, then SIGKILL)."""
    from tactile_bringup.graph import NodeGraph

    with NodeGraph(domain_id, tmp_path) as graph:
        yield graph


@pytest.fixture
def ros_env(node_graph: NodeGraph) -> dict[str, str]:
    """Environment for node processes: isolated domain, localhost discovery, own log dir."""
    return node_graph.env


def node_executable(package: str, name: str) -> str:
    """The installed executable, where `ros2 run` looks for it (found as `bringup` does)."""
    from tactile_bringup.bringup import executable

    try:
        return executable(package, name)
    except FileNotFoundError as exc:
        pytest.fail(str(exc))


@pytest.fixture
def start_node(node_graph: NodeGraph) -> Callable[..., subprocess.Popen[bytes]]:
    """Start node executables in the test's domain; all are stopped at teardown."""
    def _start(
        package: str, exe: str, *ros_args: str, cli: tuple[str, ...] = ()
    ) -> subprocess.Popen[bytes]:
        try:
            return node_graph.node(package, exe, *ros_args, cli=cli)
        except FileNotFoundError as exc:
            pytest.fail(str(exc))

    return _start


@pytest.fixture
def rclpy_context(domain_id: int) -> Iterator[object]:
    """An initialised rclpy context on the test's domain, shut down afterwards."""
    from tactile_bringup.graph import private_context

    with private_context(domain_id) as context:
        yield context


@pytest.fixture
def client(rclpy_context: object) -> Iterator[object]:
    """A test-side ROS client (tests/ros_client.py) on the test's context, closed afterwards."""
    from ros_client import RosClient

    c = RosClient(rclpy_context)
    yield c
    c.close()
