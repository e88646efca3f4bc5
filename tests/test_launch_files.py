"""The launch files declare the arguments they document and hand them to their nodes as
typed parameters; the graph's launch file follows tactile_common.sim_time's one rule.

This machine has no ``launch``: stand-ins of the five documented classes the files use
record what the files build, which is what ``ros2 launch`` would execute.
"""

from __future__ import annotations

import ast
import runpy
import sys
import types
from pathlib import Path
from typing import Any

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"


class _Recorded:
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.args, self.kwargs = args, kwargs


@pytest.fixture
def fake_launch(monkeypatch: pytest.MonkeyPatch) -> None:
    """Stand-in ``launch`` / ``launch_ros`` modules; tactile_common.launch imported anew."""
    names = {"launch": ["LaunchDescription"], "launch.actions": ["DeclareLaunchArgument"],
             "launch.conditions": ["IfCondition"],
             "launch.substitutions": ["LaunchConfiguration", "PathJoinSubstitution",
                                      "PythonExpression"],
             "launch_ros": [], "launch_ros.actions": ["Node"],
             "launch_ros.parameter_descriptions": ["ParameterValue"],
             "launch_ros.substitutions": ["FindPackageShare"]}
    for module, classes in names.items():
        fake = types.ModuleType(module)
        for cls in classes:
            setattr(fake, cls, type(cls, (_Recorded,), {}))
        monkeypatch.setitem(sys.modules, module, fake)
    monkeypatch.delitem(sys.modules, "tactile_common.launch", raising=False)


def _default(node: ast.expr) -> object:
    """A parameter table's default: a constant, or a graph topic name (``topics.TACTILE``)."""
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
            and node.value.id == "topics":
        from tactile_common import topics
        return getattr(topics, node.attr)
    return node.value if isinstance(node, ast.Constant) else _NOT_A_DEFAULT


_NOT_A_DEFAULT = object()


def _node_defaults(package: str) -> dict[str, object]:
    """The defaults of a node's parameter table: each ("name", <default>, ...) tuple."""
    tree = ast.parse((SRC / package / package / "node.py").read_text())
    return {t.elts[0].value: _default(t.elts[1]) for t in ast.walk(tree)
            if isinstance(t, ast.Tuple) and len(t.elts) == 3
            and isinstance(t.elts[0], ast.Constant) and isinstance(t.elts[0].value, str)
            and _default(t.elts[1]) is not _NOT_A_DEFAULT}


@pytest.mark.parametrize(("package", "launch_file", "executable", "arguments"), [
    ("biotac_driver_sim", "biotac_sim.launch.py", "biotac_sim_node",
     {"time_scale": ("1.0", float), "seed": ("0", int), "sliding_duration_s": ("3.0", float),
      "clock_rate_hz": ("40.0", float)}),
    ("texture_features", "texture_features.launch.py", "texture_features_node",
     {"grace_s": ("0.01", float)}),
    ("transfer_learner", "transfer_learner.launch.py", "transfer_learner_node",
     {"model_dir": ("", str), "method": ("hybrid", str), "topic_learning": ("auto", str)}),
])
def test_single_node_launch_file(fake_launch: None, package: str, launch_file: str,
                                 executable: str, arguments: dict[str, tuple[str, type]]) -> None:
    path = SRC / package / "launch" / launch_file
    description = runpy.run_path(str(path))["generate_launch_description"]()
    (entities,) = description.args
    *declared, node = entities
    assert {d.args[0]: d.kwargs["default_value"] for d in declared} == {
        name: default for name, (default, _) in arguments.items()}
    assert node.kwargs["package"] == package and node.kwargs["executable"] == executable
    (parameters,) = node.kwargs["parameters"]
    assert {name: (value.args[0].args[0], value.kwargs["value_type"])
            for name, value in parameters.items()} == {
        name: (name, kind) for name, (_, kind) in arguments.items()}
    # Each default is the node's own: `ros2 launch` without arguments runs the node as
    # `ros2 run` does.
    node_defaults = _node_defaults(package)
    for name, (default, kind) in arguments.items():
        assert kind(default) == node_defaults[name], name


def test_recorder_launch_file_files_by_wall_time_unless_told(fake_launch: None) -> None:
    """use_sim_time false by default: a simulator at time_scale 1 and a real hand publish no
    /clock, and a recorder on sim time would record nothing from them."""
    path = SRC / "tactile_bags" / "launch" / "bag_recorder.launch.py"
    (entities,) = runpy.run_path(str(path))["generate_launch_description"]().args
    *declared, node = entities
    assert {d.args[0]: d.kwargs.get("default_value") for d in declared} == {
        "path": None, "storage": "sqlite3", "use_sim_time": "false"}
    assert all(d.kwargs["description"] for d in declared)
    assert (node.kwargs["package"], node.kwargs["executable"]) == ("tactile_bags", "bag_recorder")
    (parameters,) = node.kwargs["parameters"]
    assert {name: (value.args[0].args[0], value.kwargs["value_type"])
            for name, value in parameters.items()} == {
        "path": ("path", str), "storage": ("storage", str), "use_sim_time": ("use_sim_time", bool)}


GRAPH_ARGUMENTS = {"params_file", "objects_file", "time_scale", "model_dir", "record", "storage"}


def _graph(fake_launch: None) -> tuple[dict[str, Any], dict[str, Any]]:
    path = SRC / "tactile_bringup" / "launch" / "tactile_graph.launch.py"
    description = runpy.run_path(str(path))["generate_launch_description"]()
    (entities,) = description.args
    declared = {d.args[0]: d for d in entities if type(d).__name__ == "DeclareLaunchArgument"}
    nodes = {n.kwargs["executable"]: n for n in entities if type(n).__name__ == "Node"}
    return declared, nodes


def _evaluate(expression: Any, values: dict[str, str]) -> Any:
    """What PythonExpression does: join the parts, substitutions replaced, and eval."""
    text = "".join(values[p.args[0]] if type(p).__name__ == "LaunchConfiguration" else p
                   for p in expression.args[0])
    return eval(text)  # the launch file's own expression, evaluated as launch does


def test_graph_launch_file_declares_and_documents_every_argument(fake_launch: None) -> None:
    declared, nodes = _graph(fake_launch)
    assert set(declared) == GRAPH_ARGUMENTS
    assert all(d.kwargs["description"] for d in declared.values())
    doc = (SRC / "tactile_bringup" / "launch" / "tactile_graph.launch.py").read_text()
    readme = (SRC.parent / "README.md").read_text()
    for name in GRAPH_ARGUMENTS:
        assert f"``{name}``" in doc and f"`{name}`" in readme, name
    default_params = declared["params_file"].kwargs["default_value"]
    assert type(default_params).__name__ == "PathJoinSubstitution"
    assert default_params.args[0][1:] == ["config", "tactile_graph.yaml"]
    assert set(nodes) == {"biotac_sim_node", "texture_features_node", "transfer_learner_node",
                          "bag_recorder"}
    for node in nodes.values():  # the parameters file first, the arguments override it
        assert node.kwargs["parameters"][0].args[0] == "params_file"
    sim = nodes["biotac_sim_node"].kwargs["parameters"][1]
    assert sim["time_scale"].kwargs["value_type"] is float
    assert sim["objects_file"].args[0].args[0] == "objects_file"
    learner = nodes["transfer_learner_node"].kwargs["parameters"][1]
    assert learner["model_dir"].args[0].args[0] == "model_dir"


@pytest.mark.parametrize(("time_scale", "record"), [
    ("1.0", ""), ("1", "run.bag"), ("4.0", "run.bag"), ("0.5", "x")])
def test_graph_launch_file_follows_the_one_sim_time_rule(
        fake_launch: None, time_scale: str, record: str) -> None:
    from tactile_common.sim_time import publishes_clock

    _, nodes = _graph(fake_launch)
    recorder = nodes["bag_recorder"]
    values = {"time_scale": time_scale, "record": record}
    assert _evaluate(recorder.kwargs["condition"].args[0], values) == bool(record)
    params = recorder.kwargs["parameters"][1]
    assert params["path"].args[0].args[0] == "record"
    use_sim_time = params["use_sim_time"]
    assert use_sim_time.kwargs["value_type"] is bool
    assert _evaluate(use_sim_time.args[0], values) == publishes_clock(time_scale)
    assert publishes_clock(time_scale) == (float(time_scale) != 1.0)


def test_shipped_parameters_file_names_only_declared_parameters() -> None:
    import yaml

    config = yaml.safe_load((SRC / "tactile_bringup" / "config" / "tactile_graph.yaml")
                            .read_text())
    packages = {"biotac_sim": "biotac_driver_sim", "texture_features": "texture_features",
                "transfer_learner": "transfer_learner"}
    assert set(config) == {*packages, "bag_recorder"}
    for node, package in packages.items():
        defaults = _node_defaults(package)
        for name, value in config[node]["ros__parameters"].items():
            assert name in defaults, f"{node}: {name} is not a parameter of the node"
            assert value == defaults[name], f"{node}: {name} differs from the node's default"
    # The launch arguments are not in the file (an argument would override them anyway).
    flat = {k for section in config.values() for k in section["ros__parameters"]}
    assert not flat & GRAPH_ARGUMENTS
