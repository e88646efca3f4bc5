"""The workspace is installed the way `ros2 run` and `ros2 launch` expect it."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / "ros2_ws" / "install"
EXECUTABLES = {
    "biotac_driver_sim": ["biotac_sim_node"],
    "texture_features": ["texture_features_node", "extract_descriptors"],
    "transfer_learner": ["transfer_learner_node", "bag_replay"],
    "tactile_bringup": ["bringup", "demo"],
}
PACKAGES = ["tactile_interfaces", *EXECUTABLES]


def _lock() -> dict[str, str]:
    pins = {}
    for line in (ROOT / "requirements.lock").read_text().splitlines():
        if line and not line.startswith("#"):
            name, _, version = line.partition("==")
            pins[name.lower().replace("_", "-")] = version
    return pins


@pytest.mark.parametrize(("package", "exe"), [(p, e) for p, es in EXECUTABLES.items() for e in es])
def test_executable_installed_where_ros2_run_looks(package, exe):
    path = INSTALL / package / "lib" / package / exe
    assert path.is_file(), f"{path} missing: run `make build`"
    assert os.access(path, os.X_OK)


@pytest.mark.parametrize("package", PACKAGES)
def test_package_registered_in_ament_index(package):
    marker = INSTALL / package / "share" / "ament_index" / "resource_index" / "packages" / package
    assert marker.is_file()
    assert (INSTALL / package / "share" / package / "package.xml").is_file()


@pytest.mark.parametrize(
    ("package", "launch_file"),
    [("tactile_bringup", "tactile_graph.launch.py"), ("biotac_driver_sim", "biotac_sim.launch.py"),
     ("texture_features", "texture_features.launch.py"),
     ("transfer_learner", "transfer_learner.launch.py")],
)
def test_launch_files_installed(package, launch_file):
    launch = INSTALL / package / "share" / package / "launch" / launch_file
    assert launch.is_file()
    compile(launch.read_text(), str(launch), "exec")


def test_every_python_dependency_is_pinned():
    for line in (ROOT / "requirements.lock").read_text().splitlines():
        if line and not line.startswith("#"):
            assert re.fullmatch(r"[A-Za-z0-9_.\-]+==[A-Za-z0-9_.\-+]+", line), line


def test_docker_images_use_the_locked_versions():
    pins = _lock()
    ros = (ROOT / "docker" / "Dockerfile.ros").read_text()
    named = dict(re.findall(r"([a-zA-Z0-9\-_]+)==([0-9][A-Za-z0-9.\-+]*)", ros))
    assert named, "Dockerfile.ros pins nothing"
    for name, version in named.items():
        assert pins[name.lower()] == version, f"{name}: docker {version}, lock {pins[name.lower()]}"
    py = (ROOT / "docker" / "Dockerfile.python").read_text()
    assert "FROM python:3.11" in py
    assert "make build" in py
    assert 'CMD ["make", "demo"]' in py


def test_readme_quick_start_is_the_two_commands():
    readme = (ROOT / "README.md").read_text()
    quick = readme.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    assert "make demo" in quick
    assert "make test" in quick
