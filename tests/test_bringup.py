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


def test_no_node_of_the_graph_is_put_on_sim_time():
    """/clock costs every use_sim_time node a Python callback per message; the simulator is
    the clock, the feature node windows by header stamps, the learner reads no clock. Only
    the demo's bag recorder records on sim time."""
    from pathlib import Path

    from tactile_bringup.bringup import graph_specs
    from tactile_bringup.demo import DemoConfig
    from tactile_bringup.demo import graph_specs as demo_specs

    specs = graph_specs(None, [], time_scale=4.0)
    assert not any("use_sim_time" in arg for s in specs for arg in s.argv)
    assert [s.name for s in specs if "time_scale:=4.0" in s.argv] == ["biotac_sim_node"]
    demo = demo_specs(DemoConfig(), Path("bag"), {})
    on_sim_time = [s.name for s in demo if "use_sim_time:=true" in s.argv]
    assert on_sim_time == ["bag_recorder"]
    launch = Path(__file__).resolve().parents[1] / "src" / "tactile_bringup" / "launch"
    assert '"use_sim_time"' not in (launch / "tactile_graph.launch.py").read_text()
