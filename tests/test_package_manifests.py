"""Every package.xml is a valid format-3 manifest that declares exactly what its package uses.

The imports are read from the sources with `ast` and mapped to rosdep keys, so that `rosdep install`
on a ROS 2 machine (and the Docker image) brings in everything the code needs. The pip-only
libraries (no rosdep key at the pinned versions) are pinned in requirements.txt instead, which the
image's pip step installs.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from catkin_pkg.package import parse_package

PACKAGES = ("we_filter", "hand_tracker", "robot_policy", "sim_robot")

# Python module -> rosdep key.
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
            "builtin_interfaces",
            "launch",
            "launch_ros",
            "launch_testing",
            "launch_testing_ros",
            "ament_index_python",
            "rosbag2_py",
        )
    },
    **{name: name for name in PACKAGES},
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "cv2": "python3-opencv",
    "matplotlib": "python3-matplotlib",
    "yaml": "python3-yaml",
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
}
# Python module -> PyPI distribution, for libraries that have no rosdep key at the pinned version.
PIP_ONLY_MODULES = {
    "pybullet": "pybullet",
    "pybullet_data": "pybullet",
    "mediapipe": "mediapipe",
    "rosbags": "rosbags",
}
TEST_SUPPORT_MODULES = {"rclpy_double"}  # tests/support, the development venv only
BUILD_ONLY_MODULES = {"setuptools"}  # setup.py; colcon's ament_python build brings it
# Declared on purpose although no import names them, each with the reason.
DECLARED_WITHOUT_IMPORT = {
    "we_filter": {"rosbag2_storage_mcap": "replay.launch.py records mcap"},
}
# tests/ros runs the whole pipeline, so it counts as a test of sim_robot, the package at the top of
# the dependency graph (sim_robot depends on the three others; a dependency cycle breaks colcon).
REAL_ROS_TESTS_PACKAGE = "sim_robot"


def _manifest(workspace, name):
    return parse_package(str(workspace.package(name).manifest))


def _names(dependencies) -> set[str]:
    return {d.name for d in dependencies}


def _keys_for(imports: dict[str, list[Path]], own: str) -> tuple[dict[str, list[Path]], list[str]]:
    """(rosdep key -> importing files, imports that map to nothing known)."""
    keys: dict[str, list[Path]] = {}
    unknown = []
    for module, files in sorted(imports.items()):
        if module in sys.stdlib_module_names or module == "__future__" or module == own:
            continue
        if module in PIP_ONLY_MODULES or module in TEST_SUPPORT_MODULES:
            continue
        if module in BUILD_ONLY_MODULES:
            continue
        key = ROSDEP_KEY_OF_MODULE.get(module)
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


@pytest.mark.parametrize("name", PACKAGES)
def test_manifest_is_a_valid_format_3_ament_python_package(workspace, name):
    manifest = _manifest(workspace, name)  # parse_package validates, raising on an invalid one
    assert manifest.package_format == 3
    assert manifest.name == name
    assert manifest.get_build_type() == "ament_python"
    assert manifest.licenses
    assert manifest.maintainers


@pytest.mark.parametrize("name", PACKAGES)
def test_every_runtime_import_is_an_exec_dependency(workspace, name):
    package = workspace.package(name)
    keys, unknown = _keys_for(package.imports(package.module_files + package.launch_files), name)
    assert not unknown, f"{name}: imports with no rosdep key known to this test: {unknown}"
    needed = set(keys) | _launch_keys(package)
    missing = sorted(needed - _names(_manifest(workspace, name).exec_depends))
    assert not missing, f"{name}/package.xml lacks <exec_depend> (or <depend>) for {missing}"


@pytest.mark.parametrize("name", PACKAGES)
def test_every_test_import_is_a_test_or_exec_dependency(workspace, name):
    package = workspace.package(name)
    files = package.test_files
    if name == REAL_ROS_TESTS_PACKAGE:
        files = files + workspace.real_ros_test_files
    keys, unknown = _keys_for(package.imports(files), name)
    assert not unknown, f"{name}: test imports with no rosdep key known to this test: {unknown}"
    manifest = _manifest(workspace, name)
    missing = sorted(set(keys) - _names(manifest.test_depends) - _names(manifest.exec_depends))
    assert not missing, f"{name}/package.xml lacks <test_depend> for {missing}"


@pytest.mark.parametrize("name", PACKAGES)
def test_every_declared_dependency_is_used(workspace, name):
    package = workspace.package(name)
    files = package.module_files + package.launch_files + package.test_files
    if name == REAL_ROS_TESTS_PACKAGE:
        files = files + workspace.real_ros_test_files
    used = set(_keys_for(package.imports(files), name)[0]) | _launch_keys(package)
    manifest = _manifest(workspace, name)
    declared = _names(manifest.exec_depends) | _names(manifest.test_depends)
    unused = sorted(declared - used - set(DECLARED_WITHOUT_IMPORT.get(name, {})))
    assert not unused, f"{name}/package.xml declares {unused}, which no source of the package uses"


def test_pip_only_libraries_are_pinned_in_requirements_and_not_declared_as_keys(workspace):
    pins = workspace.pins
    for package in workspace.packages:
        imports = package.imports(package.module_files + package.test_files)
        declared = _names(_manifest(workspace, package.name).exec_depends)
        for module in sorted(set(imports) & set(PIP_ONLY_MODULES)):
            distribution = PIP_ONLY_MODULES[module]
            assert distribution in pins, f"{package.name} imports {module}: pin {distribution}"
            assert (
                not {module, distribution} & declared
            ), f"{package.name}/package.xml declares pip-only {distribution}: it has no rosdep key"


def test_product_code_never_imports_the_rclpy_double(workspace):
    offenders = [
        str(path)
        for package in workspace.packages
        for module, paths in package.imports(package.module_files + package.launch_files).items()
        if module in TEST_SUPPORT_MODULES
        for path in paths
    ]
    assert not offenders, f"product code imports the test-only rclpy double: {offenders}"
