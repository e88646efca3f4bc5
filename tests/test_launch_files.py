"""The single-node launch files declare the arguments they always had and hand them to
their node as typed parameters.

This machine has no ``launch``: stand-ins of the five documented classes the files use
record what the files build, which is what ``ros2 launch`` would execute.
"""

from __future__ import annotations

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
    names = {"launch": "LaunchDescription", "launch.actions": "DeclareLaunchArgument",
             "launch.substitutions": "LaunchConfiguration", "launch_ros": None,
             "launch_ros.actions": "Node",
             "launch_ros.parameter_descriptions": "ParameterValue"}
    for module, cls in names.items():
        fake = types.ModuleType(module)
        if cls is not None:
            setattr(fake, cls, type(cls, (_Recorded,), {}))
        monkeypatch.setitem(sys.modules, module, fake)
    monkeypatch.delitem(sys.modules, "tactile_common.launch", raising=False)


@pytest.mark.parametrize(("package", "launch_file", "executable", "arguments"), [
    ("biotac_driver_sim", "biotac_sim.launch.py", "biotac_sim_node",
     {"time_scale": ("1.0", float), "seed": ("0", int), "sliding_duration_s": ("3.0", float),
      "clock_rate_hz": ("40.0", float)}),
    ("texture_features", "texture_features.launch.py", "texture_features_node",
     {"grace_s": ("0.05", float)}),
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
