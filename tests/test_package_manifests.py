"""Every package.xml is a valid format-3 manifest that declares exactly what its package uses.

The imports are read from the sources with `ast` and mapped to rosdep keys, so that `rosdep install`
on a ROS 2 machine (and the Docker image) brings in everything the code needs. The libraries whose
only rosdep keys are pip-backed (`python3-<name>-pip`) are declared with those keys and pinned in
requirements.txt too, which the image's pip step installs. Every package of ros2_ws/src is checked
(the `package_name` argument, from tests/conftest.py).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from catkin_pkg.package import parse_package

# Python module -> pip-backed rosdep key (rosdep installs it with pip; the facts file lists them).
PIP_BACKED_KEY_OF_MODULE = {
    "pybullet": "python3-pybullet-pip",
    "pybullet_data": "python3-pybullet-pip",
    "mediapipe": "python3-mediapipe-pip",
    "rosbags": "python3-rosbags-pip",
}
# Pip-backed rosdep key -> the PyPI distribution requirements.txt pins for it.
DISTRIBUTION_OF_PIP_BACKED_KEY = {
    "python3-pybullet-pip": "pybullet",
    "python3-mediapipe-pip": "mediapipe",
    "python3-rosbags-pip": "rosbags",
}
# Python module -> rosdep key (the workspace's own packages are added per run: their names).
ROSDEP_KEY_OF_MODULE = {
    **{
        name: name
        for name in (
            "rclpy",
            "geometry_msgs",
            "std_msgs",
            "sensor_msgs",
            "std_srvs",
            "diagnostic_msgs",
            "rcl_interfaces",
            "rosgraph_msgs",
            "tf2_msgs",
            "builtin_interfaces",
            "launch",
            "launch_ros",
            "launch_testing",
            "launch_testing_ros",
            "ament_index_python",
            "rosbag2_py",
        )
    },
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "cv2": "python3-opencv",
    "matplotlib": "python3-matplotlib",
    "yaml": "python3-yaml",
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
    **PIP_BACKED_KEY_OF_MODULE,
}
BUILD_ONLY_MODULES = {"setuptools"}  # setup.py; colcon's ament_python build brings it
# Declared on purpose although no import names them, each with the reason.
DECLARED_WITHOUT_IMPORT = {
    "we_filter": {"rosbag2_storage_mcap": "replay.launch.py records mcap"},
    "we_bringup": {
        "robot_policy": "we_pipeline runs robot_policy_node",
        "sim_robot": "we_pipeline runs sim_robot_node",
        "builtin_interfaces": "the recorder and player import message classes on demand",
        "diagnostic_msgs": "the recorder and player import message classes on demand",
        "sensor_msgs": "the recorder and player import message classes on demand",
    },
}
# tests/ros runs the whole pipeline, so it counts as a test of sim_robot, the package at the top of
# the dependency graph (sim_robot depends on the three others; a dependency cycle breaks colcon).
REAL_ROS_TESTS_PACKAGE = "sim_robot"
# The node-test fixtures every package's test/conftest.py star-imports (real rclpy, isolated DDS).
FIXTURES_MODULE = "we_common.testing"


def _manifest(workspace, name):
    return parse_package(str(workspace.package(name).manifest))


def _names(dependencies) -> set[str]:
    return {d.name for d in dependencies}


def _keys_for(
    workspace, imports: dict[str, list[Path]], own: str
) -> tuple[dict[str, list[Path]], list[str]]:
    """(rosdep key -> importing files, imports that map to nothing known)."""
    key_of_module = ROSDEP_KEY_OF_MODULE | {p.name: p.name for p in workspace.packages}
    keys: dict[str, list[Path]] = {}
    unknown = []
    for module, files in sorted(imports.items()):
        if module in sys.stdlib_module_names or module == "__future__" or module == own:
            continue
        if module in BUILD_ONLY_MODULES:
            continue
        key = key_of_module.get(module)
        if key is None:
            unknown.append(f"{module} (in {', '.join(str(f) for f in files)})")
        else:
            keys.setdefault(key, []).extend(files)
    return keys, unknown


def _launch_keys(package) -> set[str]:
    """What launch files need: ros2launch to run them, their Nodes' packages, FindPackageShare,
    `ros2 run` and `ros2 bag`."""
    keys: set[str] = {"ros2launch"} if package.launch_files else set()
    for refs in package.launch_references.values():
        keys.update(node.package for node in refs.nodes if node.package)
        keys.update(refs.shared_packages)
        for cmd in refs.processes:
            if cmd[:2] == ("ros2", "bag"):
                keys.add("ros2bag")
            elif cmd[:2] == ("ros2", "run") and len(cmd) > 2 and cmd[2]:
                keys.add(cmd[2])
    keys.discard(package.name)
    return keys


def test_the_workspace_holds_the_base_and_the_node_packages(workspace):
    names = {p.name for p in workspace.packages}
    assert {"we_common", "we_filter", "hand_tracker", "robot_policy", "sim_robot"} <= names


def test_manifest_is_a_valid_format_3_ament_python_package(workspace, package_name):
    manifest = _manifest(workspace, package_name)  # parse_package raises on an invalid one
    assert manifest.package_format == 3
    assert manifest.name == package_name
    assert manifest.get_build_type() == "ament_python"
    assert manifest.licenses
    assert manifest.maintainers


def test_every_runtime_import_is_an_exec_dependency(workspace, package_name):
    package = workspace.package(package_name)
    files = package.module_files + package.launch_files
    keys, unknown = _keys_for(workspace, package.imports(files), package_name)
    assert not unknown, f"{package_name}: imports with no rosdep key known to this test: {unknown}"
    needed = set(keys) | _launch_keys(package)
    missing = sorted(needed - _names(_manifest(workspace, package_name).exec_depends))
    assert (
        not missing
    ), f"{package_name}/package.xml lacks <exec_depend> (or <depend>) for {missing}"


def test_every_test_import_is_a_test_or_exec_dependency(workspace, package_name):
    package = workspace.package(package_name)
    files = package.test_files
    if package_name == REAL_ROS_TESTS_PACKAGE:
        files = files + workspace.real_ros_test_files
    keys, unknown = _keys_for(workspace, package.imports(files), package_name)
    assert (
        not unknown
    ), f"{package_name}: test imports with no rosdep key known to this test: {unknown}"
    manifest = _manifest(workspace, package_name)
    missing = sorted(set(keys) - _names(manifest.test_depends) - _names(manifest.exec_depends))
    assert not missing, f"{package_name}/package.xml lacks <test_depend> for {missing}"


def test_every_declared_dependency_is_used(workspace, package_name):
    package = workspace.package(package_name)
    files = package.module_files + package.launch_files + package.test_files
    if package_name == REAL_ROS_TESTS_PACKAGE:
        files = files + workspace.real_ros_test_files
    used = set(_keys_for(workspace, package.imports(files), package_name)[0])
    used |= _launch_keys(package)
    manifest = _manifest(workspace, package_name)
    declared = _names(manifest.exec_depends) | _names(manifest.test_depends)
    unused = sorted(declared - used - set(DECLARED_WITHOUT_IMPORT.get(package_name, {})))
    assert not unused, f"{package_name}/package.xml declares {unused}, which no source uses"


def test_every_pip_backed_key_is_pinned_in_requirements(workspace, package_name):
    manifest = _manifest(workspace, package_name)
    declared = _names(manifest.exec_depends) | _names(manifest.test_depends)
    for key in sorted(declared & set(DISTRIBUTION_OF_PIP_BACKED_KEY)):
        distribution = DISTRIBUTION_OF_PIP_BACKED_KEY[key]
        assert distribution in workspace.pins, f"{package_name} declares {key}: pin {distribution}"


def test_every_package_with_tests_loads_the_node_fixtures_in_its_conftest(workspace, package_name):
    package = workspace.package(package_name)
    if not package.test_files:
        pytest.skip(f"{package_name} has no tests in test/ yet")
    conftest = package.path / "test" / "conftest.py"
    assert conftest.is_file(), f"{package_name}/test has tests but no conftest.py"
    assert f"from {FIXTURES_MODULE} import *" in conftest.read_text(
        encoding="utf-8"
    ), f"{conftest} should star-import {FIXTURES_MODULE} (rclpy fixtures, DDS isolation)"
