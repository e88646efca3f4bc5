"""The workspace is installed the way `ros2 run` and `ros2 launch` expect it."""

from __future__ import annotations

import ast
import os
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / "ros2_ws" / "install"
EXECUTABLES = {
    "biotac_driver_sim": ["biotac_sim_node"],
    "texture_features": ["texture_features_node", "extract_descriptors"],
    "transfer_learner": ["transfer_learner_node"],
    "tactile_bags": ["bag_recorder", "bag_replay", "bag_reindex", "recording_to_bag"],
    "tactile_bringup": ["bringup", "demo"],
}
PACKAGES = ["tactile_interfaces", "tactile_common", *EXECUTABLES]
PYTHON_PACKAGES = [p for p in PACKAGES if p != "tactile_interfaces"]
ROSDEP_KEYS = {
    # Python module -> the package.xml key that provides it (ROS packages use their own name).
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "numba": "python3-numba",
    "yaml": "python3-yaml",
    "ruamel": "python3-ruamel.yaml",
    "apsw": "python3-apsw",
    "rosbags": "python3-rosbags-pip",
    "matplotlib": "python3-matplotlib",
    "ament_index_python": "ament_index_python",
}
"""Keys of the Python libraries the packages import; a library not listed here fails the
check below until it is added both here and to the importing package's package.xml."""
ROS_PACKAGES = {
    "rclpy", "launch", "launch_ros", "std_msgs", "std_srvs", "sensor_msgs", "diagnostic_msgs",
    "rosgraph_msgs", "rcl_interfaces", "builtin_interfaces",
}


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
     ("transfer_learner", "transfer_learner.launch.py"),
     ("tactile_bags", "bag_recorder.launch.py")],
)
def test_launch_files_installed(package, launch_file):
    launch = INSTALL / package / "share" / package / "launch" / launch_file
    assert launch.is_file()
    compile(launch.read_text(), str(launch), "exec")


def test_example_parameters_file_installed_beside_the_launch_file():
    config = INSTALL / "tactile_bringup" / "share" / "tactile_bringup" / "config"
    assert (config / "tactile_graph.yaml").is_file(), "run `make build`"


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


def _imported_top_levels(package: str) -> dict[str, str]:
    """Top-level module -> first file importing it, over a package's installed Python
    (its library and launch files; its tests are not installed)."""
    src = ROOT / "src" / package
    found: dict[str, str] = {}
    for path in sorted([*(src / package).rglob("*.py"), *(src / "launch").glob("*.py")]):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            for name in names:
                found.setdefault(name.split(".")[0], str(path.relative_to(ROOT)))
    return found


def _declared(package: str) -> set[str]:
    root = ET.parse(ROOT / "src" / package / "package.xml").getroot()
    return {e.text or "" for e in root if e.tag in ("depend", "exec_depend")}


@pytest.mark.parametrize("package", PYTHON_PACKAGES)
def test_package_declares_every_dependency_it_imports(package):
    """Every module a package imports is its own, the standard library's, or one its
    package.xml declares (exec_depend), so rosdep installs what the package needs."""
    declared = _declared(package)
    workspace = {p.name for p in (ROOT / "src").iterdir() if (p / "package.xml").is_file()}
    missing = []
    for module, where in _imported_top_levels(package).items():
        if module == package or module in sys.stdlib_module_names or module == "__future__":
            continue
        if module in workspace or module in ROS_PACKAGES or module.endswith("_msgs"):
            key = module
        else:
            assert module in ROSDEP_KEYS, f"{where} imports {module}: add it to ROSDEP_KEYS"
            key = ROSDEP_KEYS[module]
        if key not in declared:
            missing.append(f"{key} (imported by {where})")
    assert not missing, f"{package}/package.xml does not declare: {', '.join(missing)}"


@pytest.mark.parametrize("package", PYTHON_PACKAGES)
def test_package_depends_on_no_workspace_package_it_does_not_import(package):
    """The declared graph between the workspace's packages is the one the code has (the one
    docs/architecture.md draws): no stale exec_depend on another package of src/."""
    imported = set(_imported_top_levels(package))
    src = ROOT / "src" / package
    text = " ".join(p.read_text() for p in [*(src / package).rglob("*.py"), *src.glob("launch/*")])
    started = {p for p in PYTHON_PACKAGES if f'"{p}"' in text}  # nodes a launch/bringup starts
    stale = sorted((_declared(package) & set(PYTHON_PACKAGES)) - imported - started - {package})
    assert not stale, f"{package}/package.xml declares unused workspace packages: {stale}"
