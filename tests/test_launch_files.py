"""Launch files, parameter files and the compose file name only things that exist.

Whether each node accepts the values of its parameter file is checked in test_node_parameters.py,
against the node's own declarations.

`launch` and `launch_ros` are not installable here, so launch files are read with `ast`, never
imported (the launch_testing tests in tests/ros run them for real in the ROS 2 image).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path
from typing import NamedTuple

import pytest
import yaml

NAMESPACE = "teleop"
NODE_NAMES = {"we_filter", "hand_tracker", "robot_policy", "sim_robot"}
NODE_OF_PACKAGE = {name: f"{name}_node" for name in NODE_NAMES}
PARAMS_FILE = re.compile(r"/ros2_ws/install/(\w+)/share/\1/config/([\w.-]+\.yaml)$")


def _all_launch_files(workspace) -> list[tuple[object, Path]]:
    return [(package, path) for package in workspace.packages for path in package.launch_files]


def test_the_pipeline_launch_files_exist(workspace):
    assert (workspace.package("we_bringup").path / "launch" / "teleop_sim.launch.py").is_file()
    assert (workspace.package("we_bags").path / "launch" / "replay.launch.py").is_file()


def test_every_launch_file_defines_generate_launch_description(workspace):
    missing = []
    for _, path in _all_launch_files(workspace):
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
        if "generate_launch_description" not in functions:
            missing.append(str(path))
    assert not missing, f"no generate_launch_description() in {missing}"


def test_every_launched_node_names_an_installed_executable_of_its_package(workspace):
    problems = []
    for _, path in _all_launch_files(workspace):
        for node in workspace_launch_nodes(workspace, path):
            where = f"{path.name}:{node.line}"
            if node.package is None or node.executable is None:
                problems.append(f"{where}: package and executable must be string literals")
            elif node.package not in {p.name for p in workspace.packages}:
                problems.append(f"{where}: package {node.package!r} is not in the workspace")
            elif node.executable not in workspace.package(node.package).console_scripts:
                problems.append(
                    f"{where}: {node.package} has no console script {node.executable!r} "
                    f"(setup.py has {sorted(workspace.package(node.package).console_scripts)})"
                )
    assert not problems, "\n".join(problems)


def test_every_launched_node_has_its_conventional_name(workspace):
    wrong = [
        f"{path.name}:{node.line}: {node.executable} named {node.name!r}"
        for _, path in _all_launch_files(workspace)
        for node in workspace_launch_nodes(workspace, path)
        if node.executable in NODE_OF_PACKAGE.values()
        and node.name not in (None, node.executable.removesuffix("_node"))
    ]
    assert not wrong, f"node names must follow docs/conventions.md: {wrong}"


def test_every_ros2_run_in_a_launch_file_names_an_existing_executable(workspace):
    problems = []
    for package in workspace.packages:
        for path, refs in package.launch_references.items():
            for cmd in refs.processes:
                if cmd[:2] == ("ros2", "run"):
                    pkg, exe = cmd[2], cmd[3]
                    if exe not in workspace.package(pkg).console_scripts:
                        problems.append(f"{path.name}: ros2 run {pkg} {exe}")
    assert not problems, f"no such executable: {problems}"


def test_every_parameter_file_a_launch_file_names_exists(workspace):
    missing = []
    for package in workspace.packages:
        for path, refs in package.launch_references.items():
            candidates = (
                refs.shared_packages
                | {package.name}
                | {node.package for node in refs.nodes if node.package}
            )
            for literal in refs.string_literals:
                if not literal.endswith(".yaml"):
                    continue
                if not any(
                    (workspace.package(p).path / "config" / literal).is_file() for p in candidates
                ):
                    missing.append(f"{path.name}: {literal}")
    assert not missing, f"parameter files named by launch files but absent: {missing}"


def workspace_launch_nodes(workspace, path: Path):
    for package in workspace.packages:
        if path in package.launch_references:
            nodes = package.launch_references[path].nodes
            described = _described_nodes(path)
            if described is None:
                return nodes
            # Built from we_bringup.pipeline: the Node(...) call has no literals; check what it
            # is given (teleop_sim.launch.py's node_entries, importable without launch).
            return tuple(n for n in nodes if n.package is not None) + described
    raise KeyError(path)


def _described_nodes(path: Path):
    """The nodes of a launch file built from we_bringup.pipeline or we_bringup.real_arm (None for
    any other): its generate_launch_description() returns we_bringup.launching's
    pipeline_launch_description(), node_launch_description("<node>") or
    real_arm_launch_description()."""
    from we_bringup.launching import (
        node_entries,
        node_launch_entry,
        real_arm_arguments,
        real_arm_entries,
    )
    from we_bringup.pipeline import NODE_LAUNCHES

    stem = path.name.removesuffix(".launch.py")
    if stem == "teleop_sim":  # operator:=model (the default) or operator:=hand
        entries = node_entries("model") + node_entries("hand")
    elif stem == "real_arm":
        entries = real_arm_entries({name: default for name, default, *_ in real_arm_arguments()})
    elif stem in NODE_LAUNCHES:
        entries = (node_launch_entry(stem),)
    else:
        return None
    return tuple(
        _DescribedNode(package=entry[0], executable=entry[1], name=entry[2], line=0)
        for entry in entries
    )


class _DescribedNode(NamedTuple):
    package: str
    executable: str
    name: str | None
    line: int


def _compose(workspace) -> dict:
    return yaml.safe_load((workspace.root / "docker" / "compose.yaml").read_text(encoding="utf-8"))


def _compose_words(service: dict) -> list[str]:
    command = service.get("command", [])
    words = command.split() if isinstance(command, str) else list(command)
    if words[:2] == ["bash", "-c"]:
        words = words[2].split()
    return words


def test_every_compose_node_service_runs_an_existing_executable_in_the_namespace(workspace):
    services = _compose(workspace)["services"]
    nodes = {name: s for name, s in services.items() if name in NODE_NAMES}
    assert set(nodes) == NODE_NAMES, "compose.yaml must run each of the four nodes as a service"
    for name, service in nodes.items():
        words = _compose_words(service)
        run = words.index("run") if "run" in words else -1
        assert words[run - 1 : run + 3] == ["ros2", "run", name, NODE_OF_PACKAGE[name]], words
        assert NODE_OF_PACKAGE[name] in workspace.package(name).console_scripts
        assert f"__ns:=/{NAMESPACE}" in words


def test_every_parameter_file_compose_names_exists_in_the_sources(workspace):
    for name, service in _compose(workspace)["services"].items():
        for word in _compose_words(service):
            match = PARAMS_FILE.search(word)
            if match:
                package, filename = match.groups()
                source = workspace.package(package).path / "config" / filename
                assert source.is_file(), f"compose service {name} reads {word}: no {source}"


def _config_files(workspace):
    return [(package, path) for package in workspace.packages for path in package.config_files]


def test_every_parameter_file_parses_with_ros_parameters_per_node(workspace):
    problems = []
    for _, path in _config_files(workspace):
        document = yaml.safe_load(path.read_text(encoding="utf-8"))
        if not isinstance(document, dict) or not document:
            problems.append(f"{path}: not a mapping of node names")
            continue
        for key, section in document.items():
            if not isinstance(section, dict) or set(section) != {"ros__parameters"}:
                problems.append(f"{path}: {key!r} must hold exactly 'ros__parameters'")
    assert not problems, "\n".join(problems)


def _matches_node_in_namespace(key: str, node: str) -> bool:
    """Whether a parameter-file key applies to /teleop/<node> (rcl's wildcard rules)."""
    return key in ("/**", f"/**/{node}", f"/{NAMESPACE}/{node}", f"/{NAMESPACE}/*")


# Parameter files not named after their node: the robot profiles (for we_filter) and MoveIt Servo's
# overlay (for servo_node, whose namespace is Servo's own).
NODE_OF_CONFIG = {"generic": "we_filter", "panda": "we_filter"}
NOT_IN_TELEOP = {"servo_overlay": "/**/servo_node"}


def test_every_parameter_file_applies_to_its_node_in_the_teleop_namespace(workspace):
    problems = []
    for _, path in _config_files(workspace):
        if path.stem in NOT_IN_TELEOP:
            keys, expected = list(yaml.safe_load(path.read_text(encoding="utf-8"))), NOT_IN_TELEOP
            if keys != [expected[path.stem]]:
                problems.append(f"{path.name}: keys {keys}, expected [{expected[path.stem]!r}]")
            continue
        node = NODE_OF_CONFIG.get(path.stem, path.stem)
        for key in yaml.safe_load(path.read_text(encoding="utf-8")):
            if not _matches_node_in_namespace(str(key), node):
                problems.append(
                    f"{path.name}: key {key!r} does not match /{NAMESPACE}/{node}; use '/**/{node}'"
                )
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("node", sorted(NODE_NAMES))
def test_every_node_has_its_own_launch_and_parameter_file_in_we_bringup(workspace, node):
    bringup = workspace.package("we_bringup")
    assert (bringup.path / "launch" / f"{node}.launch.py").is_file()
    assert (bringup.path / "config" / f"{node}.yaml").is_file()
