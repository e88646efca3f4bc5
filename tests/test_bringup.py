"""`bringup` starts the whole graph as separate processes and stops it cleanly on SIGTERM."""

from __future__ import annotations

import signal
import subprocess
import time

import pytest

pytestmark = pytest.mark.ros


def _children(pid: int) -> list[int]:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True,
                         text=True, check=False)
    return [int(p) for p in out.stdout.split()]


def test_bringup_starts_three_nodes_and_stops_them_on_sigterm(ros_env, rclpy_context):
    from conftest import node_executable
    from ros_client import RosClient

    from tactile_interfaces.srv import Explore, GetStatus

    proc = subprocess.Popen([node_executable("tactile_bringup", "bringup")], env=ros_env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    client = RosClient(rclpy_context)
    try:
        # The first request can be lost while discovery settles; get_status is idempotent.
        assert client.call_retrying(GetStatus, "/transfer_learner/get_status").success
        assert client.call(Explore, "/biotac_sim/explore", object_name="apple",
                           n_trials=1).success
        client.spin_until(
            lambda: client.node.count_publishers("/texture_features/descriptors") >= 1, 30.0,
            "the feature node")
        children = _children(proc.pid)
        assert len(children) == 3
    finally:
        client.close()
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0, out
    assert "stopped" in out
    time.sleep(0.2)
    alive = [pid for pid in children if subprocess.run(["kill", "-0", str(pid)],
                                                        capture_output=True).returncode == 0]
    assert alive == []
