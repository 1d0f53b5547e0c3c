"""Every package.xml is a valid format-3 manifest that declares exactly what its package uses, with
rosdep keys that exist, and the packages depend on each other only along the data flow.

The imports are read from the sources with `ast` (top-level module names; the standard library and
the package itself left out) and mapped to rosdep keys (:data:`ROSDEP_KEY_OF_MODULE`), so that
`rosdep install` on a ROS 2 machine (and the Docker image) brings in everything the code needs:
product code and launch files need <exec_depend> (or <depend>), tests <test_depend> or
<exec_depend>. The libraries whose only rosdep keys are pip-backed (`python3-<name>-pip`) are
declared with those keys and pinned in requirements.txt too, which the image's pip step installs.
A library with no rosdep key at all (:data:`PIP_ONLY_MODULES`) is not declared: it is only pinned.
A declared key outside :data:`KNOWN_KEYS` (the keys of ros/rosdistro for Ubuntu noble that this
project uses, and the project's packages) is a typo or a key that does not exist.

The data flow (:data:`PROJECT_DEPENDENCIES`): we_common is the base and depends on no project
package; hand_tracker, robot_policy, sim_robot and we_filter depend on we_common alone; we_bags
(bags and the offline replay) sits on we_filter; we_evaluation and we_bringup sit on top (neither
depends on the other). No package imports another package's `*_node` module.

Each rule is a function returning its problems, run on every package of ros2_ws/src (the
`package_name` argument, from tests/conftest.py) and, to show that it finds a violation, on
synthetic packages in tmp_path.
"""

from __future__ import annotations

import ast
import dataclasses
import sys
import textwrap
from pathlib import Path

import pytest
from catkin_pkg.package import Package, parse_package

# Python module -> pip-backed rosdep key (rosdep installs it with pip; there are no python3-<name>
# keys for these).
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
# Python module -> the PyPI distribution requirements.txt pins for it, for the libraries that have
# no rosdep key at all (ros/rosdistro has neither python3-dask nor python3-distributed, only Debian
# does): a manifest cannot declare them (the image's `rosdep resolve` would fail), pip installs them
# from requirements.txt (make setup, and the image's pip step). Imported only where a command
# needs them, with a clear error without them: we_evaluation.executors (we_eval and we_sweep
# --scheduler, a Dask cluster). mcap (nor python3-mcap, nor python3-mcap-pip) has no key either:
# we_bags writes and reads mcap files with it, pip installs it from requirements.txt.
PIP_ONLY_MODULES = {
    "distributed": "distributed",
    "mcap": "mcap",
}
# ROS 2 packages imported as Python modules of the same name.
ROS_MODULES = (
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
# Python module -> rosdep key (the workspace's own packages are added per run: their names).
ROSDEP_KEY_OF_MODULE = {
    **{name: name for name in ROS_MODULES},
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "cv2": "python3-opencv",
    "matplotlib": "python3-matplotlib",
    "yaml": "python3-yaml",
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
    **PIP_BACKED_KEY_OF_MODULE,
}
# What launch files need besides their imports: `ros2 launch`, `ros2 bag` and mcap storage.
LAUNCH_KEYS = frozenset({"ros2launch", "ros2bag", "rosbag2_storage_mcap"})
# Every rosdep key a manifest may name, besides the project's packages.
KNOWN_KEYS = frozenset(ROSDEP_KEY_OF_MODULE.values()) | LAUNCH_KEYS
BUILD_ONLY_MODULES = {"setuptools"}  # setup.py; colcon's ament_python build brings it
# The data flow: the project packages each package may depend on (declare or import).
NODE_PACKAGE_DEPENDENCIES = frozenset({"we_common"})
PROJECT_DEPENDENCIES: dict[str, frozenset[str]] = {
    "we_common": frozenset(),
    "we_filter": NODE_PACKAGE_DEPENDENCIES,
    # Bags and the offline replay, above the filter whose session the replay runs.
    "we_bags": frozenset({"we_common", "we_filter"}),
    "hand_tracker": NODE_PACKAGE_DEPENDENCIES,
    # The simulated operator: at the hand tracker's level of the data flow, a stand-in for it.
    "sim_operator": NODE_PACKAGE_DEPENDENCIES,
    "robot_policy": NODE_PACKAGE_DEPENDENCIES,
    "sim_robot": NODE_PACKAGE_DEPENDENCIES,
    # The evaluation drives the sessions the nodes run (the hand tracker's for its noise).
    "we_evaluation": frozenset(
        {"we_common", "we_filter", "we_bags", "hand_tracker", "robot_policy", "sim_robot"}
    ),
    "we_bringup": frozenset(
        {"we_common", "we_filter", "we_bags", "hand_tracker", "robot_policy", "sim_robot"}
    ),
}
# The simulated operator sits beside the hand tracker: the evaluation and the bringup may use it.
for _top in ("we_evaluation", "we_bringup"):
    PROJECT_DEPENDENCIES[_top] |= {"sim_operator"}
# Declared on purpose although no import names them, each with the reason.
DECLARED_WITHOUT_IMPORT = {
    "we_bringup": {
        "robot_policy": "we_pipeline and the launch files run robot_policy_node",
        "sim_robot": "we_pipeline and the launch files run sim_robot_node",
        "sim_operator": "we_pipeline runs sim_operator_node (its default operator)",
        "builtin_interfaces": "the recorder and player import message classes on demand",
        "diagnostic_msgs": "the recorder and player import message classes on demand",
        "sensor_msgs": "the recorder and player import message classes on demand",
    },
}
# tests/ros runs the whole pipeline and the bag replay through we_bringup's launch files, so it
# counts as a test of we_bringup, the package at the top of the dependency graph.
REAL_ROS_TESTS_PACKAGE = "we_bringup"
# The node-test fixtures every package's test/conftest.py star-imports (real rclpy, isolated DDS).
FIXTURES_MODULE = "we_common.testing"


# ---------------------------------------------------------------------- the rules


def _manifest(package) -> Package:
    return parse_package(str(package.manifest))  # raises on an invalid manifest


def _names(dependencies) -> set[str]:
    return {d.name for d in dependencies}


def _declared(manifest: Package) -> set[str]:
    """Every key of every dependency kind (build, buildtool, exec, test, <depend>, ...)."""
    kinds = ("build_depends", "buildtool_depends", "build_export_depends", "exec_depends")
    return set().union(*(_names(getattr(manifest, k)) for k in (*kinds, "test_depends")))


def _test_files(package) -> list[Path]:
    files = package.test_files
    if package.name == REAL_ROS_TESTS_PACKAGE:
        files = files + sorted((Path(__file__).parent / "ros").rglob("*.py"))
    return files


def _keys(package, files: list[Path], project: set[str]) -> tuple[dict[str, list[Path]], list[str]]:
    """(rosdep key -> importing files, imports that map to no key) of ``files``."""
    key_of_module = ROSDEP_KEY_OF_MODULE | {name: name for name in project}
    keys: dict[str, list[Path]] = {}
    unknown = []
    for module, importing in sorted(package.imports(files).items()):
        if module in sys.stdlib_module_names or module in BUILD_ONLY_MODULES:
            continue
        if module in PIP_ONLY_MODULES:
            continue
        if module in ("__future__", package.name):
            continue
        key = key_of_module.get(module)
        if key is None:
            unknown.append(f"{module} (in {', '.join(str(f) for f in importing)})")
        else:
            keys.setdefault(key, []).extend(importing)
    return keys, unknown


def _launch_keys(package) -> set[str]:
    """What launch files need: ros2launch to run them, their literal Nodes' packages,
    FindPackageShare, `ros2 run`, `ros2 bag` (with its mcap storage)."""
    keys: set[str] = {"ros2launch"} if package.launch_files else set()
    for refs in package.launch_references.values():
        keys.update(node.package for node in refs.nodes if node.package)
        keys.update(refs.shared_packages)
        for cmd in refs.processes:
            if cmd[:2] == ("ros2", "bag"):
                keys.add("ros2bag")
                if "mcap" in cmd:
                    keys.add("rosbag2_storage_mcap")
            elif cmd[:2] == ("ros2", "run") and len(cmd) > 2 and cmd[2]:
                keys.add(cmd[2])
    keys.discard(package.name)
    return keys


def unknown_imports(package, project: set[str]) -> list[str]:
    """Imports of product code, launch files and tests that map to no rosdep key."""
    files = package.module_files + package.launch_files + _test_files(package)
    return _keys(package, files, project)[1]


def missing_exec_depends(package, project: set[str]) -> list[str]:
    """Keys that product code and launch files need but no <exec_depend> (or <depend>) gives."""
    keys = _keys(package, package.module_files + package.launch_files, project)[0]
    needed = set(keys) | _launch_keys(package)
    return sorted(needed - _names(_manifest(package).exec_depends))


def missing_test_depends(package, project: set[str]) -> list[str]:
    """Keys that the tests need but neither <test_depend> nor <exec_depend> gives."""
    keys = _keys(package, _test_files(package), project)[0]
    manifest = _manifest(package)
    return sorted(set(keys) - _names(manifest.test_depends) - _names(manifest.exec_depends))


def unused_depends(package, project: set[str]) -> list[str]:
    """Declared keys that no import, launch file or :data:`DECLARED_WITHOUT_IMPORT` explains."""
    files = package.module_files + package.launch_files + _test_files(package)
    used = set(_keys(package, files, project)[0]) | _launch_keys(package)
    allowed = set(DECLARED_WITHOUT_IMPORT.get(package.name, {}))
    return sorted(_declared(_manifest(package)) - used - allowed)


def unknown_keys(package, project: set[str]) -> list[str]:
    """Declared keys that are neither a known rosdep key nor a project package."""
    return sorted(_declared(_manifest(package)) - KNOWN_KEYS - project)


def data_flow_violations(package, project: set[str]) -> list[str]:
    """Project packages declared or imported beyond the package's :data:`PROJECT_DEPENDENCIES`."""
    if package.name not in PROJECT_DEPENDENCIES:
        return [f"{package.name} has no place in the data flow (PROJECT_DEPENDENCIES)"]
    allowed = PROJECT_DEPENDENCIES[package.name]
    files = package.module_files + package.launch_files + _test_files(package)
    imported = set(package.imports(files)) & project
    declared = _declared(_manifest(package)) & project
    problems = [f"declares {name}" for name in sorted(declared - allowed - {package.name})]
    problems += [f"imports {name}" for name in sorted(imported - allowed - {package.name})]
    return problems


def _dotted_imports(path: Path) -> set[str]:
    """Full names of the absolute imports of a Python file (``a.b`` of ``from a.b import c``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def node_module_imports(package, project: set[str]) -> list[str]:
    """Imports of another project package's ``*_node`` module, as ``file: module``."""
    problems = []
    for path in package.module_files + package.launch_files + _test_files(package):
        for name in sorted(_dotted_imports(path)):
            top, *rest = name.split(".")
            if top in project - {package.name} and rest and rest[0].endswith("_node"):
                problems.append(f"{path.name}: {top}.{rest[0]}")
    return sorted(set(problems))


RULES = (
    unknown_imports,
    missing_exec_depends,
    missing_test_depends,
    unused_depends,
    unknown_keys,
    data_flow_violations,
    node_module_imports,
)


# ---------------------------------------------------------------------- the packages


@pytest.fixture(scope="module")
def project(workspace) -> set[str]:
    return {p.name for p in workspace.packages}


def test_the_workspace_holds_the_packages_of_the_data_flow(project):
    assert project == set(PROJECT_DEPENDENCIES)


def test_manifest_is_a_valid_format_3_ament_python_package(workspace, package_name):
    manifest = _manifest(workspace.package(package_name))
    assert manifest.package_format == 3
    assert manifest.name == package_name
    assert manifest.get_build_type() == "ament_python"
    assert manifest.licenses
    assert manifest.maintainers


@pytest.mark.parametrize("rule", RULES, ids=lambda rule: rule.__name__)
def test_the_manifest_follows_the_rule(workspace, project, package_name, rule):
    problems = rule(workspace.package(package_name), project)
    assert not problems, f"{package_name}/package.xml, {rule.__name__}: {problems}"


def test_every_pip_backed_key_is_pinned_in_requirements(workspace, package_name):
    declared = _declared(_manifest(workspace.package(package_name)))
    for key in sorted(declared & set(DISTRIBUTION_OF_PIP_BACKED_KEY)):
        distribution = DISTRIBUTION_OF_PIP_BACKED_KEY[key]
        assert distribution in workspace.pins, f"{package_name} declares {key}: pin {distribution}"


def test_every_module_without_a_rosdep_key_is_pinned_in_requirements(workspace):
    for module, distribution in sorted(PIP_ONLY_MODULES.items()):
        assert distribution in workspace.pins, f"{module} has no rosdep key: pin {distribution}"


def test_every_package_with_tests_loads_the_node_fixtures_in_its_conftest(workspace, package_name):
    package = workspace.package(package_name)
    if not package.test_files:
        pytest.skip(f"{package_name} has no tests in test/ yet")
    conftest = package.path / "test" / "conftest.py"
    assert conftest.is_file(), f"{package_name}/test has tests but no conftest.py"
    assert f"from {FIXTURES_MODULE} import *" in conftest.read_text(
        encoding="utf-8"
    ), f"{conftest} should star-import {FIXTURES_MODULE} (rclpy fixtures, DDS isolation)"


# ---------------------------------------------------------------------- the rules find violations

MANIFEST = """\
<?xml version="1.0"?>
<package format="3">
  <name>{name}</name>
  <version>0.1.0</version>
  <description>A synthetic package.</description>
  <maintainer email="a@example.org">A</maintainer>
  <license>Apache-2.0</license>
{depends}
  <export><build_type>ament_python</build_type></export>
</package>
"""


def _synthetic(workspace, tmp_path, name, depends, modules, tests=None):
    """A package ``name`` in tmp_path (its manifest, ``<name>/<module>.py``, ``test/*.py``), read
    as the workspace reads the real ones."""
    root = tmp_path / name
    (root / name).mkdir(parents=True)
    lines = "\n".join(f"  <{kind}>{key}</{kind}>" for kind, key in depends)
    (root / "package.xml").write_text(MANIFEST.format(name=name, depends=lines))
    for files, folder in ((modules, root / name), (tests or {}, root / "test")):
        folder.mkdir(exist_ok=True)
        for filename, source in files.items():
            (folder / filename).write_text(textwrap.dedent(source))
    return dataclasses.replace(workspace.package("we_common"), name=name, path=root)


CLEAN = {
    "depends": [("exec_depend", "python3-numpy"), ("exec_depend", "we_common")],
    "modules": {"core.py": "import numpy as np\nfrom we_common.parameters import ParameterSpec\n"},
}


@pytest.mark.parametrize("rule", RULES, ids=lambda rule: rule.__name__)
def test_a_rule_finds_nothing_in_a_package_that_declares_what_it_imports(
    workspace, project, tmp_path, rule
):
    package = _synthetic(workspace, tmp_path, "hand_tracker", **CLEAN)
    assert rule(package, project) == []


def test_an_undeclared_runtime_import_is_found(workspace, project, tmp_path):
    modules = {"core.py": "import numpy\n\ndef solve():\n    import scipy.linalg\n"}
    package = _synthetic(workspace, tmp_path, "hand_tracker", CLEAN["depends"], modules)
    assert missing_exec_depends(package, project) == ["python3-scipy"]


def test_a_test_import_declared_nowhere_is_found(workspace, project, tmp_path):
    tests = {"test_core.py": "from hypothesis import given\nimport pytest\n"}
    depends = [*CLEAN["depends"], ("test_depend", "python3-pytest")]
    package = _synthetic(workspace, tmp_path, "hand_tracker", depends, CLEAN["modules"], tests)
    assert missing_test_depends(package, project) == ["python3-hypothesis"]


def test_an_import_without_a_rosdep_key_is_found(workspace, project, tmp_path):
    modules = {**CLEAN["modules"], "plot.py": "import seaborn\n"}
    package = _synthetic(workspace, tmp_path, "hand_tracker", CLEAN["depends"], modules)
    assert [problem.split(" ")[0] for problem in unknown_imports(package, project)] == ["seaborn"]


@pytest.mark.parametrize("key", ["python3-pybullet", "python3-numpi", "pybullet"])
def test_a_key_that_does_not_exist_is_found(workspace, project, tmp_path, key):
    depends = [*CLEAN["depends"], ("exec_depend", key)]
    package = _synthetic(workspace, tmp_path, "hand_tracker", depends, CLEAN["modules"])
    assert unknown_keys(package, project) == [key]


def test_a_declared_key_that_nothing_uses_is_found(workspace, project, tmp_path):
    depends = [*CLEAN["depends"], ("exec_depend", "python3-matplotlib")]
    package = _synthetic(workspace, tmp_path, "hand_tracker", depends, CLEAN["modules"])
    assert unused_depends(package, project) == ["python3-matplotlib"]


def test_a_node_package_depending_on_another_node_package_breaks_the_data_flow(
    workspace, project, tmp_path
):
    depends = [*CLEAN["depends"], ("exec_depend", "we_filter")]
    modules = {"core.py": "from we_filter.parameters import NODE_MODES\n"}
    tests = {"conftest.py": "from robot_policy.planner import Planner\n"}
    package = _synthetic(workspace, tmp_path, "sim_robot", depends, modules, tests)
    assert data_flow_violations(package, project) == [
        "declares we_filter",
        "imports robot_policy",
        "imports we_filter",
    ]


def test_we_common_depending_on_any_project_package_breaks_the_data_flow(
    workspace, project, tmp_path
):
    depends = [("exec_depend", "python3-numpy"), ("test_depend", "we_filter")]
    package = _synthetic(workspace, tmp_path, "we_common", depends, {"core.py": "import numpy\n"})
    assert data_flow_violations(package, project) == ["declares we_filter"]


def test_a_package_outside_the_data_flow_is_found(workspace, project, tmp_path):
    package = _synthetic(workspace, tmp_path, "we_extra", **CLEAN)
    assert data_flow_violations(package, project) == [
        "we_extra has no place in the data flow (PROJECT_DEPENDENCIES)"
    ]


@pytest.mark.parametrize(
    "source",
    [
        "from we_filter.we_filter_node import descriptor\n",
        "import we_filter.we_filter_node\n",
        "from we_filter import we_filter_node\n",
    ],
)
def test_an_import_of_another_packages_node_module_is_found(workspace, project, tmp_path, source):
    depends = [*CLEAN["depends"], ("exec_depend", "we_filter")]
    modules = {**CLEAN["modules"], "node_glue.py": source}
    package = _synthetic(workspace, tmp_path, "we_bringup", depends, modules)
    assert node_module_imports(package, project) == ["node_glue.py: we_filter.we_filter_node"]


def test_a_package_importing_its_own_node_module_is_fine(workspace, project, tmp_path):
    modules = {**CLEAN["modules"], "main.py": "from hand_tracker.hand_tracker_node import main\n"}
    package = _synthetic(workspace, tmp_path, "hand_tracker", CLEAN["depends"], modules)
    assert node_module_imports(package, project) == []
