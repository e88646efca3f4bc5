"""A private graph's processes: their environment, their logs, stopping some or all."""

import os
import sys
import time

from tactile_bringup.graph import NodeGraph, param_args

PY = sys.executable
LOOP = ("import signal, time\nsignal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "print('ready', flush=True)\nwhile True: time.sleep(0.05)")
"""A stand-in node: SIGINT's default handler set explicitly, as rclpy sets its own (a
background job of a non-interactive shell, how CI may start pytest, inherits it ignored)."""


def _wait_ready(graph: NodeGraph, name: str) -> None:
    deadline = time.monotonic() + 60.0
    while "ready" not in graph.tail(name):
        assert time.monotonic() < deadline, f"{name} did not start within 60 s"
        time.sleep(0.05)


def test_parameters_are_written_as_ros_args_take_them():
    assert param_args({"explore_objects": ["rough ball", "soap"], "use_sim_time": True,
                       "time_scale": 4.0}) == [
        "-p", "explore_objects:=['rough ball', 'soap']", "-p", "use_sim_time:=true",
        "-p", "time_scale:=4.0"]


def test_the_environment_puts_every_process_on_the_private_domain(tmp_path, monkeypatch):
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "1")
    monkeypatch.setenv("BENCH_KEPT", "yes")
    graph = NodeGraph(93, tmp_path, {"OPENBLAS_NUM_THREADS": None, "EXTRA": "2"})
    assert graph.env["ROS_DOMAIN_ID"] == "93"
    assert graph.env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert graph.env["ROS_LOG_DIR"] == str(tmp_path / "ros_log")
    assert "OPENBLAS_NUM_THREADS" not in graph.env and graph.env["EXTRA"] == "2"
    assert graph.env["BENCH_KEPT"] == "yes" and os.environ["OPENBLAS_NUM_THREADS"] == "1"
    proc = graph.start([PY, "-c", "import os; print(os.environ['ROS_DOMAIN_ID'])"], "env")
    assert proc.wait(timeout=60) == 0
    assert graph.tail("env-0") == "93"


def test_some_processes_stop_and_the_rest_stop_on_leaving(tmp_path):
    with NodeGraph(93, tmp_path, grace_s=30.0) as graph:
        first = graph.start([PY, "-c", LOOP], "loop")
        second = graph.start([PY, "-c", LOOP], "loop")
        for name in ("loop-0", "loop-1"):
            _wait_ready(graph, name)
        graph.stop([first])
        assert first.returncode is not None and second.poll() is None
        assert graph.poll() == {"loop-0": first.returncode, "loop-1": None}
    # Python exits on SIGINT with KeyboardInterrupt: a non-zero code, not a kill.
    assert second.returncode not in (None, 0, -9)
    assert "KeyboardInterrupt" in graph.tail("loop-1", 50)
