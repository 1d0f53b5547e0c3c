"""Fixtures shared by the cross-package tests in tests/.

`workspace` describes the colcon workspace as its files state it (package.xml, setup.py, launch and
config files, Python sources), read without ROS: launch files and setup.py are parsed with `ast`,
never imported, because `launch` and `launch_ros` cannot be installed here. The rclpy node-test
fixtures come from we_common.testing (real rclpy only; its import isolates DDS for the run).
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import pytest
from we_common.testing import *  # noqa: F403

REPO_ROOT = Path(__file__).resolve().parents[1]
WORKSPACE_SRC = REPO_ROOT / "ros2_ws" / "src"
# Every package of the workspace (a folder of ros2_ws/src with a package.xml), and those with a node
# (<pkg>/<pkg>/<pkg>_node.py). Tests take them as the arguments `package_name` and `node_package`
# (see pytest_generate_tests), so a new package is checked without editing the tests.
PACKAGE_NAMES = tuple(sorted(p.parent.name for p in WORKSPACE_SRC.glob("*/package.xml")))
NODE_PACKAGE_NAMES = tuple(
    name for name in PACKAGE_NAMES if (WORKSPACE_SRC / name / name / f"{name}_node.py").is_file()
)


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    for argument, names in (("package_name", PACKAGE_NAMES), ("node_package", NODE_PACKAGE_NAMES)):
        if argument in metafunc.fixturenames:
            metafunc.parametrize(argument, names)


def imported_modules(path: Path) -> set[str]:
    """Top-level names of the absolute imports in a Python file (`pytest.importorskip` included)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    modules: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            modules.update(alias.name.partition(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            modules.add(node.module.partition(".")[0])
        elif (
            isinstance(node, ast.Call)
            and _call_name(node) == "importorskip"
            and node.args
            and isinstance(node.args[0], ast.Constant)
        ):
            modules.add(str(node.args[0].value).partition(".")[0])
    return modules


def _call_name(call: ast.Call) -> str | None:
    func = call.func
    if isinstance(func, ast.Name):
        return func.id
    if isinstance(func, ast.Attribute):
        return func.attr
    return None


def _literal(node: ast.expr | None) -> str | None:
    """The value of a string literal, None for anything computed (a substitution, a variable)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value
    return None


@dataclass(frozen=True)
class LaunchNode:
    """A `launch_ros.actions.Node(...)` of a launch file; None where the value is not a literal."""

    package: str | None
    executable: str | None
    name: str | None
    line: int


@dataclass(frozen=True)
class LaunchReferences:
    """What a launch file names, read with `ast` (it is never imported)."""

    nodes: tuple[LaunchNode, ...]
    processes: tuple[tuple[str | None, ...], ...]  # ExecuteProcess cmd lists
    shared_packages: frozenset[str]  # FindPackageShare("pkg") / get_package_share_directory("pkg")
    string_literals: frozenset[str]


def launch_references(path: Path) -> LaunchReferences:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    nodes, processes, shared = [], [], set()
    for call in (n for n in ast.walk(tree) if isinstance(n, ast.Call)):
        name = _call_name(call)
        keywords = {k.arg: k.value for k in call.keywords if k.arg}
        if name == "Node":
            nodes.append(
                LaunchNode(
                    package=_literal(keywords.get("package")),
                    executable=_literal(keywords.get("executable")),
                    name=_literal(keywords.get("name")),
                    line=call.lineno,
                )
            )
        elif name == "ExecuteProcess" and isinstance(keywords.get("cmd"), ast.List | ast.Tuple):
            processes.append(tuple(_literal(e) for e in keywords["cmd"].elts))
        elif name in ("FindPackageShare", "get_package_share_directory") and call.args:
            package = _literal(call.args[0])
            if package is not None:
                shared.add(package)
    literals = frozenset(
        n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
    )
    return LaunchReferences(tuple(nodes), tuple(processes), frozenset(shared), literals)


def console_scripts(setup_py: Path) -> dict[str, str]:
    """The `console_scripts` entry points of a setup.py, as {executable: "module:function"}."""
    tree = ast.parse(setup_py.read_text(encoding="utf-8"), filename=str(setup_py))
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Call) and getattr(node.func, "id", None) == "setup"):
            continue
        for keyword in node.keywords:
            if keyword.arg == "entry_points":
                entry_points = ast.literal_eval(keyword.value)
                scripts = {}
                for line in entry_points.get("console_scripts", []):
                    name, _, target = line.partition("=")
                    scripts[name.strip()] = target.strip()
                return scripts
    return {}


@dataclass(frozen=True)
class PackageSources:
    """One ament_python package of the workspace, as its source tree holds it."""

    name: str
    path: Path

    @property
    def manifest(self) -> Path:
        return self.path / "package.xml"

    @cached_property
    def console_scripts(self) -> dict[str, str]:
        return console_scripts(self.path / "setup.py")

    @property
    def module_files(self) -> list[Path]:
        """The Python modules the package installs (its import package)."""
        return sorted((self.path / self.name).rglob("*.py"))

    @property
    def launch_files(self) -> list[Path]:
        return sorted((self.path / "launch").glob("*.launch.py"))

    @property
    def config_files(self) -> list[Path]:
        return sorted((self.path / "config").glob("*.yaml"))

    @property
    def test_files(self) -> list[Path]:
        return sorted((self.path / "test").rglob("*.py"))

    @staticmethod
    def imports(files: list[Path]) -> dict[str, list[Path]]:
        """{top-level module: files importing it} over the given files."""
        found: dict[str, list[Path]] = {}
        for path in files:
            for module in imported_modules(path):
                found.setdefault(module, []).append(path)
        return found

    @cached_property
    def launch_references(self) -> dict[Path, LaunchReferences]:
        return {path: launch_references(path) for path in self.launch_files}


@dataclass(frozen=True)
class Workspace:
    root: Path
    packages: tuple[PackageSources, ...]

    @cached_property
    def pins(self) -> dict[str, str]:
        """{distribution: version} pinned in requirements*.txt, names normalised (PEP 503)."""
        pins = {}
        for requirements in ("requirements.txt", "requirements-mediapipe.txt"):
            text = (self.root / requirements).read_text(encoding="utf-8")
            for name, version in re.findall(r"^([A-Za-z0-9_.-]+)==(\S+)", text, re.MULTILINE):
                pins[re.sub(r"[-_.]+", "-", name).lower()] = version
        return pins

    @property
    def real_ros_test_files(self) -> list[Path]:
        """tests/ros: the launch_testing tests, run in the ROS 2 image on we_filter's launch."""
        return sorted((self.root / "tests" / "ros").rglob("*.py"))

    def package(self, name: str) -> PackageSources:
        for package in self.packages:
            if package.name == name:
                return package
        raise KeyError(f"no package {name!r} in {self.root / 'ros2_ws' / 'src'}")


@pytest.fixture(scope="session")
def workspace() -> Workspace:
    packages = tuple(PackageSources(name, WORKSPACE_SRC / name) for name in PACKAGE_NAMES)
    return Workspace(REPO_ROOT, packages)
