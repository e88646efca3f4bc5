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


@pytest.mark.parametrize(("time_scale", "sim_time"), [(None, "false"), (1.0, "false"),
                                                    (4.0, "true"), (0.5, "true")])
def test_only_the_recorder_follows_clock_and_only_when_the_simulator_publishes_it(
        time_scale, sim_time):
    """/clock costs every use_sim_time node a Python callback per message; the simulator is
    the clock, the feature node windows by header stamps, the learner reads no clock. The
    bag recorder files by sim time exactly when the simulator publishes /clock (the one rule
    of tactile_common.sim_time, which the launch file's expression follows too)."""
    from pathlib import Path

    from tactile_bringup.bringup import graph_specs
    from tactile_bringup.demo import DemoConfig
    from tactile_bringup.demo import graph_specs as demo_specs

    specs = graph_specs("p.yaml", [], time_scale=time_scale, record="run.bag",
                        model_dir="models", objects_file="o.yaml")
    by_name = {s.name: s.argv for s in specs}
    assert list(by_name) == ["biotac_sim_node", "texture_features_node",
                             "transfer_learner_node", "bag_recorder"]
    assert [n for n, argv in by_name.items() if any("use_sim_time" in a for a in argv)] == [
        "bag_recorder"]
    assert f"use_sim_time:={sim_time}" in by_name["bag_recorder"]
    assert all(argv[1:3] == ("--ros-args", "--params-file") for argv in by_name.values())
    assert "path:=run.bag" in by_name["bag_recorder"]
    assert "objects_file:=o.yaml" in by_name["biotac_sim_node"]
    assert "model_dir:=models" in by_name["transfer_learner_node"]
    assert [s.name for s in graph_specs(None, [])] == list(by_name)[:3]  # no record: no bag
    demo = demo_specs(DemoConfig(time_scale=time_scale or 1.0), Path("bag"), {})
    on_sim_time = [s.name for s in demo if "use_sim_time:=true" in s.argv]
    assert on_sim_time == (["bag_recorder"] if sim_time == "true" else [])
