"""The simulator node refuses bad requests and parameters with a reason and keeps streaming."""

from __future__ import annotations

import subprocess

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
