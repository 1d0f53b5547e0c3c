"""The launch files and we_pipeline derive the same processes from we_bringup.pipeline.

``launch`` cannot be installed here, so the launch files' plain-data part
(:mod:`we_bringup.launching`: ``node_entries``, ``launch_arguments``, ``node_launch_entry``,
``node_launch_arguments``) is compared with the runner's command lines parsed back the way rcl
reads them (``-p NAME:=VALUE`` as YAML) and with the nodes' parameters; the launch files are read
with ``ast``. Where launch_ros is installed (the ROS 2 image) every launch description is built,
and the launch_testing smoke test in tests/ros runs teleop_sim.launch.py itself.
"""

from __future__ import annotations

import ast
import importlib.util
import re
from pathlib import Path

import pytest
import yaml
from hand_tracker.parameters import PARAMETERS as HAND_TRACKER
from robot_policy.parameters import PARAMETERS as ROBOT_POLICY
from sim_robot.parameters import PARAMETERS as SIM_ROBOT
from we_bringup import launching
from we_bringup.errors import BringupError
from we_bringup.launching import (
    launch_arguments,
    node_entries,
    node_launch_arguments,
    node_launch_entry,
)
from we_bringup.pipeline import NODE_LAUNCHES, OPERATORS, ArgumentBinding, RemapBinding
from we_bringup.runner import node_command
from we_filter.parameters import NODE_MODES
from we_filter.parameters import PARAMETERS as WE_FILTER

LAUNCH = Path(__file__).resolve().parents[1] / "launch"
LAUNCH_FILES = sorted(LAUNCH.glob("*.launch.py"))
# All but replay.launch.py, which builds its bag processes and event handlers itself.
DESCRIBED_LAUNCH_FILES = [p for p in LAUNCH_FILES if p.name != "replay.launch.py"]
NODE_LABELS = sorted(NODE_LAUNCHES)
PARAMETER_KIND_OF_VALUE_TYPE = {"bool": "bool", "str": "string"}
RCLPY_PARAMETERS = {"use_sim_time"}  # declared by rclpy on every node, in no PARAMETERS
SPECS_OF_PACKAGE = {
    "hand_tracker": HAND_TRACKER,
    "robot_policy": ROBOT_POLICY,
    "sim_robot": SIM_ROBOT,
    "we_filter": WE_FILTER,
}


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _from_launch(entry, arguments):
    """What launch_ros would start for an entry, its argument bindings filled in."""
    package, executable, name, namespace, files, overrides, remaps = entry
    parameters = {
        key: value.typed(arguments[value.argument]) if isinstance(value, ArgumentBinding) else value
        for key, value in overrides
    }
    return package, executable, name, namespace, tuple(files), parameters, tuple(remaps)


def _from_runner(command):
    """The same fields read back from the runner's command line."""
    argv = list(command.argv)
    words = iter(argv[argv.index("--ros-args") + 1 :])
    namespace = name = None
    files, parameters, remaps = [], {}, []
    for word in words:
        if word == "-r":
            source, _, target = next(words).partition(":=")
            if source == "__ns":
                namespace = target
            elif source == "__node":
                name = target
            else:
                remaps.append((source, target))
        elif word == "--params-file":
            files.append(tuple(Path(next(words)).parts[-3:]))
        elif word == "-p":
            key, _, value = next(words).partition(":=")
            parameters[key] = yaml.safe_load(value)
        else:
            raise AssertionError(f"unexpected word {word!r} in {argv}")
    executable = Path(argv[0]).name
    return command.package, executable, name, namespace, tuple(files), parameters, tuple(remaps)


ARGUMENT_SETS = [
    {},
    {"mode": "mda", "source": "0", "loop": "true"},
    {"mode": "passthrough", "source": "/videos/hand.mp4", "gui": "true", "use_sim_time": "true"},
    {"source": "true", "loop": "false"},  # a file literally named "true" stays a string
]


@pytest.mark.parametrize("operator", list(OPERATORS))
@pytest.mark.parametrize("values", ARGUMENT_SETS, ids=lambda v: ",".join(v) or "defaults")
def test_the_launch_file_and_the_runner_start_the_same_nodes(values, operator):
    pipeline = OPERATORS[operator]  # we_pipeline --operator OPERATOR
    arguments = pipeline.argument_values(**values)
    launched = [_from_launch(e, arguments) for e in node_entries(operator)]
    run = [
        _from_runner(node_command(node, arguments, namespace=pipeline.namespace))
        for node in pipeline.nodes
    ]
    assert launched == run


def _executables(operator=None):
    entries = node_entries() if operator is None else node_entries(operator)
    return [executable for _, executable, *_ in entries]


def test_the_operator_argument_defaults_to_the_simulated_operator_as_we_pipeline_does():
    assert (
        _executables()
        == _executables("model")
        == [
            "sim_robot_node",
            "robot_policy_node",
            "we_filter_node",
            "sim_operator_node",
        ]
    )


def test_operator_hand_runs_the_hand_tracker_instead_of_the_simulated_operator():
    assert _executables("hand") == [
        "sim_robot_node",
        "robot_policy_node",
        "we_filter_node",
        "hand_tracker_node",
    ]


def test_an_unknown_operator_is_refused_naming_the_choices():
    with pytest.raises(BringupError, match=r"operator:='person' is not one of model, hand"):
        node_entries("person")


def test_the_launch_file_declares_the_pipelines_arguments():
    assert launch_arguments() == (
        (
            "operator",
            "model",
            "The operator: model (sim_operator, the evaluation's operator model) or hand "
            "(hand_tracker on source)",
            ("model", "hand"),
        ),
        ("mode", "we", "Shared-control filter of we_filter_node", tuple(NODE_MODES)),
        (
            "source",
            "0",
            "Hand video: a camera device index, a video file, or a folder of images",
            None,
        ),
        ("loop", "false", "Restart a video file or image folder when it ends", ("true", "false")),
        (
            "gui",
            "false",
            "Open the PyBullet window (false: headless DIRECT mode)",
            ("true", "false"),
        ),
        (
            "use_sim_time",
            "false",
            "Run every node on the simulator's /clock (published by sim_robot)",
            ("true", "false"),
        ),
    )


@pytest.mark.parametrize("label", NODE_LABELS)
def test_each_node_launch_file_starts_its_node_in_teleop_with_its_yaml(label):
    package, executable, name, _, _ = node_launch_entry(label)
    assert (package, executable, name) == (label, f"{label}_node", label)
    common = {a[0]: a[1] for a in node_launch_arguments(label)[:2]}
    assert common == {
        "namespace": "/teleop",
        "params_file": ("we_bringup", "config", f"{label}.yaml"),
    }


# The arguments of the documented per-node commands (docs/*.md) and the parameters they set.
DOCUMENTED_BINDINGS = [
    ("hand_tracker", "source", "source"),
    ("hand_tracker", "loop", "source_loop"),
    ("hand_tracker", "publish_image", "publish_image"),
    ("hand_tracker", "use_depth", "use_depth"),
    ("robot_policy", "use_sim_time", "use_sim_time"),
    ("sim_robot", "publish_clock", "publish_clock"),
    ("sim_robot", "gui", "gui"),
    ("we_filter", "mode", "mode"),
    ("we_filter", "use_sim_time", "use_sim_time"),
]


@pytest.mark.parametrize(("label", "argument", "parameter"), DOCUMENTED_BINDINGS)
def test_a_node_launch_argument_sets_its_parameter(label, argument, parameter):
    overrides = dict(node_launch_entry(label)[3])
    assert overrides[parameter].argument == argument


@pytest.mark.parametrize(
    ("label", "argument", "topic"),
    [
        ("hand_tracker", "image_topic", "hand_camera/image_raw"),
        ("hand_tracker", "depth_topic", "hand_camera/depth/image_raw"),
        ("we_filter", "filtered_twist_topic", "filtered_twist"),
    ],
)
def test_a_node_launch_argument_names_a_remapped_topic(label, argument, topic):
    remaps = dict(node_launch_entry(label)[4])
    assert remaps[topic] == RemapBinding(topic, argument)


def _bindings():
    """(launch file, node package, binding) of every parameter a launch argument sets."""
    for operator in OPERATORS:
        for package, _, _, _, _, overrides, _ in node_entries(operator):
            for _, value in overrides:
                if isinstance(value, ArgumentBinding):
                    yield f"teleop_sim operator:={operator}", package, value
    for label in NODE_LABELS:
        package, _, _, overrides, _ = node_launch_entry(label)
        for _, value in overrides:
            if isinstance(value, ArgumentBinding):
                yield label, package, value


@pytest.mark.parametrize(
    ("launch", "package", "binding"),
    list(_bindings()),
    ids=lambda v: v.parameter if isinstance(v, ArgumentBinding) else v,
)
def test_every_bound_parameter_is_one_the_node_declares_with_that_type(launch, package, binding):
    if binding.parameter in RCLPY_PARAMETERS:
        assert binding.value_type == "bool"
        return
    specs = {s.name: s for s in SPECS_OF_PACKAGE[package]}
    assert binding.parameter in specs, f"{launch}: {package} declares no {binding.parameter!r}"
    assert specs[binding.parameter].kind == PARAMETER_KIND_OF_VALUE_TYPE[binding.value_type]


def _declared_arguments(path: Path) -> dict[str, tuple | None]:
    """{argument: choices} of a launch file: from we_bringup.launching, or its own literals."""
    stem = path.name.removesuffix(".launch.py")
    if stem == "teleop_sim":
        return {a[0]: a[3] for a in launch_arguments()}
    if stem == "real_arm":
        return {a[0]: a[3] for a in launching.real_arm_arguments()}
    if stem in NODE_LAUNCHES:
        return {a[0]: a[3] for a in node_launch_arguments(stem)}
    return {
        call.args[0].value: None
        for call in ast.walk(_tree(path))
        if isinstance(call, ast.Call)
        and getattr(call.func, "id", None) == "DeclareLaunchArgument"
        and isinstance(call.args[0], ast.Constant)
    }


@pytest.mark.parametrize("path", LAUNCH_FILES, ids=lambda p: p.name)
def test_the_commands_in_a_launch_files_docstring_use_its_arguments(path):
    declared = _declared_arguments(path)
    commands = [
        line
        for line in (ast.get_docstring(_tree(path)) or "").splitlines()
        if f"ros2 launch we_bringup {path.name}" in line
    ]
    assert commands, f"{path.name}: its docstring shows no `ros2 launch we_bringup {path.name}`"
    for line in commands:
        for name, value in re.findall(r"(\w+):=(\S*)", line):
            assert name in declared, f"{path.name}: {line.strip()!r} uses undeclared {name!r}"
            choices = declared[name]
            assert choices is None or value.rstrip("]") in choices, f"{name}:={value}"


def test_launch_and_launch_ros_are_imported_inside_the_functions_only():
    for path in [Path(launching.__file__), *DESCRIBED_LAUNCH_FILES]:
        tree = _tree(path)
        top_level = {
            (node.module or "").partition(".")[0]
            for node in tree.body
            if isinstance(node, ast.ImportFrom)
        } | {
            alias.name.partition(".")[0]
            for node in tree.body
            if isinstance(node, ast.Import)
            for alias in node.names
        }
        assert not top_level & {"launch", "launch_ros"}, (path.name, top_level)


def test_every_launch_node_comes_from_one_node_call():
    calls = [
        n
        for n in ast.walk(_tree(Path(launching.__file__)))
        if isinstance(n, ast.Call) and getattr(n.func, "id", None) == "Node"
    ]
    assert len(calls) == 1, "one Node(...) call, in _node, for teleop_sim and every node alone"


@pytest.mark.parametrize("path", DESCRIBED_LAUNCH_FILES, ids=lambda p: p.name)
def test_each_launch_file_returns_the_description_built_for_it(path):
    stem = path.name.removesuffix(".launch.py")
    (generate,) = (
        n
        for n in _tree(path).body
        if isinstance(n, ast.FunctionDef) and n.name == "generate_launch_description"
    )
    (statement,) = generate.body
    call = statement.value
    if stem == "teleop_sim":
        assert (call.func.id, call.args) == ("pipeline_launch_description", [])
    elif stem == "real_arm":
        assert (call.func.id, call.args) == ("real_arm_launch_description", [])
    else:
        assert call.func.id == "node_launch_description"
        assert [a.value for a in call.args] == [stem]


@pytest.mark.parametrize("path", LAUNCH_FILES, ids=lambda p: p.name)
def test_the_launch_description_builds_where_launch_ros_is_installed(path):
    pytest.importorskip("launch_ros", reason="launch_ros is only in the ROS 2 image")
    spec = importlib.util.spec_from_file_location(f"launch_{path.name.split('.')[0]}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.generate_launch_description().entities
