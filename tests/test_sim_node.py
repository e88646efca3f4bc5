"""The simulator node refuses bad requests and parameters with a reason and keeps streaming."""

from __future__ import annotations

import itertools
import subprocess
import time

import pytest

pytestmark = pytest.mark.ros


def test_bad_explore_requests_are_refused_and_the_node_keeps_serving(start_node, client):
    from tactile_interfaces.srv import Explore

    proc = start_node("biotac_driver_sim", "biotac_sim_node")
    for fields, reason in [
        (dict(object_name="banana", n_trials=1), "unknown object 'banana'"),
        (dict(object_name="apple", n_trials=0), "n_trials"),
        (dict(object_name="", n_trials=1), "unknown object"),
    ]:
        res = client.call(Explore, "/biotac_sim/explore", **fields)
        assert not res.success
        assert reason in res.message
        assert list(res.trial_ids) == []
    ok = client.call(Explore, "/biotac_sim/explore", object_name="apple", n_trials=2)
    assert ok.success and len(ok.trial_ids) == 2
    assert proc.poll() is None


def test_parameters_are_declared_with_ranges_and_changes_refused(start_node, client):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import DescribeParameters, SetParameters

    proc = start_node("biotac_driver_sim", "biotac_sim_node")
    described = client.call(DescribeParameters, "/biotac_sim/describe_parameters",
                            names=["time_scale", "sliding_duration_s", "seed"])
    by_name = {d.name: d for d in described.descriptors}
    assert by_name["time_scale"].floating_point_range[0].to_value == 100.0
    assert by_name["sliding_duration_s"].floating_point_range[0].from_value == 0.5
    assert by_name["seed"].integer_range and by_name["time_scale"].description
    value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=1e6)
    res = client.call(SetParameters, "/biotac_sim/set_parameters",
                      parameters=[Parameter(name="time_scale", value=value)])
    assert not res.results[0].successful and res.results[0].reason
    assert proc.poll() is None


@pytest.mark.parametrize(
    ("args", "reason"),
    [(["-p", "time_scale:=1000.0"], "time_scale"),
     (["-p", "hand_prefix:=xx"], "hand_prefix"),
     (["-p", "explore_objects:=['banana']"], "banana")],
)
def test_bad_start_up_configuration_exits_with_a_reason(args, reason, ros_env):
    from conftest import node_executable

    exe = node_executable("biotac_driver_sim", "biotac_sim_node")
    out = subprocess.run([exe, "--ros-args", *args], env=ros_env, capture_output=True,
                         text=True, timeout=60, check=False)
    assert out.returncode == 1
    assert reason in out.stderr
    assert "Traceback" not in out.stderr


def test_malformed_object_library_is_refused_naming_the_file(tmp_path, ros_env):
    from conftest import node_executable

    bad = tmp_path / "objects.yaml"
    bad.write_text("objects:\n  - name: [unclosed\n")
    exe = node_executable("biotac_driver_sim", "biotac_sim_node")
    out = subprocess.run([exe, "--ros-args", "-p", f"objects_file:={bad}"], env=ros_env,
                         capture_output=True, text=True, timeout=60, check=False)
    assert out.returncode == 1
    assert str(bad) in out.stderr
    assert "Traceback" not in out.stderr


def test_a_repeated_request_id_is_answered_with_the_same_trials_and_queues_nothing(
        start_node, client):
    """A client retrying an explore after a lost reply must not get the trials twice."""
    from tactile_interfaces.srv import Explore

    start_node("biotac_driver_sim", "biotac_sim_node", "-p", "sliding_duration_s:=30.0")
    ask = dict(object_name="apple", n_trials=3, publish_label=True, request_id="retry-me")
    first = client.call(Explore, "/biotac_sim/explore", **ask)
    assert first.success and list(first.trial_ids) == [0, 1, 2]
    again = client.call(Explore, "/biotac_sim/explore", **ask)
    assert again.success and list(again.trial_ids) == [0, 1, 2]
    assert "repeat of request_id 'retry-me'" in again.message
    assert "nothing queued again" in again.message
    other = client.call(Explore, "/biotac_sim/explore", **(ask | {"n_trials": 4}))
    assert not other.success and list(other.trial_ids) == []
    assert "already used for 3 trial(s) of 'apple'" in other.message
    assert "new request_id" in other.message
    plain = client.call(Explore, "/biotac_sim/explore", object_name="apple", n_trials=1)
    assert list(plain.trial_ids) == [3]  # the repeat queued nothing


def test_clock_is_published_at_its_bounded_rate_not_once_per_frame(start_node, client):
    """At time_scale 4 the stream has 400 frames a second; /clock comes at clock_rate_hz."""
    from rclpy.qos import qos_profile_sensor_data
    from rosgraph_msgs.msg import Clock

    from tactile_interfaces.msg import BiotacAll

    start_node("biotac_driver_sim", "biotac_sim_node", "-p", "time_scale:=4.0")
    clocks = client.collect(Clock, "/clock")
    frames = client.collect(BiotacAll, "/rh/tactile", qos_profile_sensor_data)
    client.spin_until(lambda: len(clocks) >= 3 and len(frames) >= 3, 30.0, "/clock")
    client.spin_for(0.5)
    n0, f0, t0 = len(clocks), len(frames), time.monotonic()
    client.spin_for(3.0)
    elapsed = time.monotonic() - t0
    stamps = [c.clock.sec * 10**9 + c.clock.nanosec for c in clocks]
    # The rate the node publishes at, from the clock stamps (sim time runs 4x wall time):
    # counting receipts would also count the messages a client that was late to spin
    # receives in one burst at the window's start (up to its queue depth).
    window = stamps[n0 - 1:]
    rate = (len(window) - 1) / ((window[-1] - window[0]) / 1e9 / 4.0)
    assert 20.0 <= rate <= 41.0, f"/clock at {rate:.1f} Hz, bound 40 Hz"
    assert (len(frames) - f0) / elapsed > 4 * rate  # many frames per /clock
    assert all(b > a for a, b in itertools.pairwise(stamps))
    last = frames[-1].header.stamp
    assert stamps[-1] <= last.sec * 10**9 + last.nanosec + 10**9  # never ahead of the data


def test_the_streams_are_best_effort_and_a_reliable_reader_is_not_matched(start_node, client):
    """Sensor QoS for the streams: both are offered best effort, so a RELIABLE subscriber
    of /rh/tactile gets an incompatible-QoS event and no frame (why loss is counted from
    gaps in the header stamps with a sensor-QoS reader, not by a reliable one)."""
    from rclpy.event_handler import SubscriptionEventCallbacks
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from tactile_common import topics
    from tactile_interfaces.msg import BiotacAll

    start_node("biotac_driver_sim", "biotac_sim_node", "-p", "explore_objects:=['apple']")
    events: list[int] = []
    received: list[object] = []
    client.node.create_subscription(
        BiotacAll, topics.TACTILE, received.append,
        QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE),
        event_callbacks=SubscriptionEventCallbacks(
            incompatible_qos=lambda info: events.append(int(info.total_count))))
    streams = (topics.TACTILE, topics.JOINT_STATES)
    client.spin_until(lambda: bool(events) and all(
        client.node.count_publishers(t) for t in streams), 30.0, "the event and publishers")
    for topic in streams:
        infos = client.node.get_publishers_info_by_topic(topic)
        assert all(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos)
    client.spin_for(1.0)
    assert received == []
