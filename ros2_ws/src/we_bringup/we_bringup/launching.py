"""The launch files' contents, built from the one pipeline description (:mod:`we_bringup.pipeline`).

``launch/teleop_sim.launch.py`` is :func:`pipeline_launch_description` (the four nodes of the
pipeline its ``operator`` argument names: sim_operator or hand_tracker as the operator), and
``launch/<node>.launch.py`` is :func:`node_launch_description` of that node (one node alone, with
the arguments of its :data:`~we_bringup.pipeline.NODE_LAUNCHES` entry plus ``namespace`` and
``params_file``). Parameter files are ``config/<node>.yaml`` in we_bringup's share directory.
``launch/real_arm.launch.py`` is :func:`real_arm_launch_description` (:mod:`we_bringup.real_arm`:
three nodes for a real arm behind MoveIt Servo, with a robot profile; its packaged files lie below
the argument defaults, see :func:`real_arm_entries`).

Precedence, lowest first (:func:`parameter_layers`): the defaults of the launch arguments that
were not given, then the parameter file(s), then the fixed overrides and the arguments that were
given (on the command line or by an including launch file). So a ``params_file`` always wins over
a launch argument's default, and an argument overrides the file only when it is given. The
launch description learns which arguments were given the only way ``launch`` allows: an
``OpaqueFunction`` placed before the ``DeclareLaunchArgument`` actions sees the launch
configurations ``ros2 launch`` (an ``IncludeLaunchDescription``) set before any declaration fills
in a default (:func:`explicit_arguments`). The two layers are written as parameter files
(:func:`layer_documents`); the defaults under the key ``/**/<node name>``, so that rcl, which
merges entries of the same key across files and resolves the keys in the order they first
appear, still lets a later file and the given arguments (key ``/**``) win.

:func:`launch_arguments`, :func:`node_entries`, :func:`node_launch_arguments`,
:func:`node_launch_entry`, :func:`real_arm_arguments`, :func:`real_arm_entries`,
:func:`explicit_arguments`, :func:`parameter_layers` and :func:`layer_documents` are plain data
and import no ``launch`` package, so tests compare them with the runner's command lines and the
nodes' parameters; only the ``*_launch_description`` functions import ``launch`` and
``launch_ros`` (a full ROS 2 install: the Docker image).
"""

from __future__ import annotations

from collections.abc import Collection, Iterable, Mapping
from typing import Any

from we_bringup.errors import BringupError
from we_bringup.pipeline import (
    NODE_LAUNCHES,
    OPERATOR_ARGUMENT,
    OPERATORS,
    PIPELINE,
    TELEOP_ARGUMENTS,
    ArgumentBinding,
    LaunchArgument,
    Pipeline,
    RemapBinding,
)

__all__ = [
    "SHARE_PACKAGE",
    "explicit_arguments",
    "launch_arguments",
    "layer_documents",
    "node_entries",
    "node_launch_arguments",
    "node_launch_description",
    "node_launch_entry",
    "parameter_layers",
    "pipeline_launch_description",
    "real_arm_arguments",
    "real_arm_entries",
    "real_arm_launch_description",
    "teleop_pipeline",
]

SHARE_PACKAGE = "we_bringup"  # whose share directory holds config/<node>.yaml


def _plain(arguments: tuple[LaunchArgument, ...]) -> tuple[tuple, ...]:
    return tuple((a.name, a.default, a.description, a.choices) for a in arguments)


def launch_arguments() -> tuple[tuple, ...]:
    """``(name, default, description, choices or None)`` of every argument of teleop_sim:
    ``operator``, then the pipelines' own."""
    return _plain(TELEOP_ARGUMENTS)


def teleop_pipeline(operator: str = OPERATOR_ARGUMENT.default) -> Pipeline:
    """The pipeline teleop_sim starts with ``operator:=<operator>`` (``we_pipeline
    --operator``'s); :class:`BringupError` naming the choices for another value."""
    return OPERATORS[OPERATOR_ARGUMENT.check(operator)]


def node_entries(operator: str = OPERATOR_ARGUMENT.default) -> tuple[tuple, ...]:
    """Per node of teleop_sim with ``operator:=<operator>``: ``(package, executable, name,
    namespace, params_files, overrides, remaps)``.

    ``params_files`` are ``(package, "config", file)`` in the package's share directory;
    ``overrides`` are ``(parameter, value)`` in order, where a value bound to a launch argument
    is its :class:`~we_bringup.pipeline.ArgumentBinding`.
    """
    pipeline = teleop_pipeline(operator)
    entries = []
    for node in pipeline.nodes:
        files = () if node.params_file is None else ((SHARE_PACKAGE, "config", node.params_file),)
        overrides = tuple(node.parameters.items()) + tuple((b.parameter, b) for b in node.bindings)
        entries.append(
            (
                node.package,
                node.executable,
                node.name,
                pipeline.namespace,
                files,
                overrides,
                tuple(node.remaps),
            )
        )
    return tuple(entries)


def node_launch_arguments(label: str) -> tuple[tuple, ...]:
    """``(name, default, description, choices or None)`` of every argument of
    ``<label>.launch.py``: ``namespace``, ``params_file`` (its default ``(package, "config",
    file)``, a file in that package's share directory), then the node's own."""
    node = PIPELINE.node(label)
    common: list[tuple] = [("namespace", PIPELINE.namespace, "Namespace of the node", None)]
    if node.params_file is not None:
        default = (SHARE_PACKAGE, "config", node.params_file)
        common.append(("params_file", default, "YAML parameter file of the node", None))
    return (*common, *_plain(NODE_LAUNCHES[label].arguments))


def node_launch_entry(label: str) -> tuple:
    """``(package, executable, name, overrides, remaps)`` of ``<label>.launch.py``: the node in
    namespace ``namespace`` with the file ``params_file``, then ``overrides`` ``(parameter,
    value or ArgumentBinding)``; ``remaps`` ``(topic, name or RemapBinding)``."""
    node, launch = PIPELINE.node(label), NODE_LAUNCHES[label]
    overrides = tuple(node.parameters.items()) + tuple((b.parameter, b) for b in launch.bindings)
    remaps = tuple(node.remaps) + tuple((r.topic, r) for r in launch.remaps)
    return node.package, node.executable, node.name, overrides, remaps


def explicit_arguments(configurations: Mapping[str, str], names: Iterable[str]) -> frozenset[str]:
    """Which of the launch arguments ``names`` were given: those already in the launch
    ``configurations`` before their ``DeclareLaunchArgument`` ran (which sets only the missing
    ones to their defaults)."""
    return frozenset(name for name in names if name in configurations)


def parameter_layers(
    overrides: Iterable[tuple[str, Any]], values: Mapping[str, str], given: Collection[str]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(below_files, above_files)`` of an entry's ``overrides`` (``(parameter, value or
    ArgumentBinding)``, as :func:`node_entries` gives them).

    ``values`` are the launch arguments' values (given or default, strings); ``given`` names
    those given explicitly. A binding of an argument not given goes below the parameter files,
    typed; one of a given argument, and every fixed value, above them.
    """
    below: dict[str, Any] = {}
    above: dict[str, Any] = {}
    for parameter, value in overrides:
        if isinstance(value, ArgumentBinding):
            layer = above if value.argument in given else below
            layer[parameter] = value.typed(values[value.argument])
        else:
            above[parameter] = list(value) if isinstance(value, tuple) else value
    return below, above


def layer_documents(
    node_name: str | None, below: Mapping[str, Any], above: Mapping[str, Any]
) -> tuple[dict | None, dict | None]:
    """The two layers as parameter-file documents (None when a layer is empty): ``below`` under
    ``/**/<node_name>``, ``above`` under ``/**`` (module docstring: why the keys differ)."""
    if below and not node_name:
        raise BringupError("argument defaults below a parameter file need the node's name")
    low = {f"/**/{node_name}": {"ros__parameters": dict(below)}} if below else None
    high = {"/**": {"ros__parameters": dict(above)}} if above else None
    return low, high


def _declare(arguments: tuple[tuple, ...]) -> list:
    from launch.actions import DeclareLaunchArgument

    return [
        DeclareLaunchArgument(
            name,
            default_value=_share_file(default) if isinstance(default, tuple) else default,
            description=description,
            **({"choices": list(choices)} if choices is not None else {}),
        )
        for name, default, description, choices in arguments
    ]


def _share_file(path: tuple[str, ...]):
    from launch.substitutions import PathJoinSubstitution
    from launch_ros.substitutions import FindPackageShare

    package, *rest = path
    return PathJoinSubstitution([FindPackageShare(package), *rest])


def _layer_file(document: dict) -> str:
    import tempfile

    import yaml

    with tempfile.NamedTemporaryFile(
        "w", prefix="we_bringup_params_", suffix=".yaml", delete=False, encoding="utf-8"
    ) as out:
        yaml.safe_dump(document, out, default_flow_style=False)
        return out.name


def _given_then(names: tuple[str, ...], build) -> tuple:
    """Two actions around the declarations: the first records which of ``names`` were given
    (before any default is set), the second calls ``build(context, given)`` for the nodes."""
    from launch.actions import OpaqueFunction

    given: set[str] = set()

    def record(context):
        given.clear()
        given.update(explicit_arguments(context.launch_configurations, names))

    return (
        OpaqueFunction(function=record),
        OpaqueFunction(function=lambda context: build(context, frozenset(given))),
    )


def _node(
    context, given, package, executable, name, namespace, files, overrides, remaps, base_files=()
):
    """One ``launch_ros`` Node: its ``base_files``, the defaults of the arguments not given, its
    ``files``, then the fixed overrides and the given arguments (:func:`parameter_layers`)."""
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node

    names = {v.argument for _, v in overrides if isinstance(v, ArgumentBinding)}
    values = {n: context.launch_configurations[n] for n in names}
    low, high = layer_documents(name, *parameter_layers(overrides, values, given))

    def target(t):
        return LaunchConfiguration(t.argument) if isinstance(t, RemapBinding) else t

    def layer(document):
        return [_layer_file(document)] if document else []

    return Node(
        package=package,
        executable=executable,
        name=name,
        namespace=namespace,
        output="screen",
        parameters=[*base_files, *layer(low), *files, *layer(high)],
        remappings=[(topic, target(t)) for topic, t in remaps],
    )


def pipeline_launch_description():
    """teleop_sim.launch.py: every node of the pipeline of its ``operator`` argument, with its
    parameter file and bindings."""
    from launch import LaunchDescription

    arguments = launch_arguments()

    def nodes(context, given):
        operator = context.launch_configurations[OPERATOR_ARGUMENT.name]
        return [_node(context, given, *_resolved(entry)) for entry in node_entries(operator)]

    record, build = _given_then(tuple(a[0] for a in arguments), nodes)
    return LaunchDescription([record, *_declare(arguments), build])


def node_launch_description(label: str):
    """``<label>.launch.py``: the pipeline's node ``label`` alone."""
    from launch import LaunchDescription
    from launch.substitutions import LaunchConfiguration

    arguments = node_launch_arguments(label)
    has_file = any(argument[0] == "params_file" for argument in arguments)
    files = [LaunchConfiguration("params_file")] if has_file else []
    package, executable, name, overrides, remaps = node_launch_entry(label)

    def node(context, given):
        namespace = LaunchConfiguration("namespace")
        return [
            _node(context, given, package, executable, name, namespace, files, overrides, remaps)
        ]

    record, build = _given_then(tuple(a[0] for a in arguments), node)
    return LaunchDescription([record, *_declare(arguments), build])


def real_arm_arguments() -> tuple[tuple, ...]:
    """``(name, default, description, choices or None)`` of every argument of real_arm.launch.py
    (:data:`we_bringup.real_arm.ARGUMENTS`)."""
    from we_bringup import real_arm

    return _plain(real_arm.ARGUMENTS)


def real_arm_entries(values: Mapping[str, str]) -> tuple[tuple, ...]:
    """Per node of real_arm.launch.py, with the launch arguments' ``values``: ``(package,
    executable, name, namespace, files, overrides, remaps, base_files)``, as :func:`node_entries`
    plus the files below the argument defaults; a file is ``(package, "config", file)`` in a
    share directory or a path."""
    from we_bringup import real_arm

    return tuple(
        (
            node.package,
            node.executable,
            node.name,
            values["namespace"],
            real_arm.parameter_files(node, values),
            tuple((b.parameter, b) for b in node.bindings),
            tuple((r.topic, r) for r in node.remaps),
            ((SHARE_PACKAGE, "config", node.base_file),),
        )
        for node in real_arm.NODES
    )


def _resolved(entry: tuple) -> tuple:
    """An entry of :func:`node_entries` or :func:`real_arm_entries` with its files as launch
    substitutions (share-directory files) or paths."""
    package, executable, name, namespace, files, overrides, remaps, *base = entry

    def resolve(group):
        return [_share_file(f) if isinstance(f, tuple) else f for f in group]

    return (
        package,
        executable,
        name,
        namespace,
        resolve(files),
        overrides,
        remaps,
        *(resolve(b) for b in base),
    )


def real_arm_launch_description():
    """real_arm.launch.py: hand_tracker, robot_policy and we_filter for a real arm behind MoveIt
    Servo (:mod:`we_bringup.real_arm`)."""
    from launch import LaunchDescription

    arguments = real_arm_arguments()

    def nodes(context, given):
        values = {name: context.launch_configurations[name] for name, *_ in arguments}
        return [_node(context, given, *_resolved(entry)) for entry in real_arm_entries(values)]

    record, build = _given_then(tuple(a[0] for a in arguments), nodes)
    return LaunchDescription([record, *_declare(arguments), build])
