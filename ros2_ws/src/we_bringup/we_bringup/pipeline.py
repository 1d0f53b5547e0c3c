"""The one description of the WE-Filter pipeline, read by the launch file and by ``we_pipeline``.

Plain data, no ROS: which executables run (package, executable, node name), each node's YAML
parameter file (``<package>/config/<node>.yaml``, in the package's share directory once
installed), the namespace, remaps, fixed parameter overrides, and which parameters take the value
of a launch argument. ``launch/teleop_sim.launch.py`` turns it into ``launch_ros`` Nodes;
:mod:`we_bringup.runner` into ``--ros-args`` command lines (``-r __ns:=/teleop -r __node:=NAME
--params-file FILE -p NAME:=VALUE``, what ``ros2 run`` passes). Change the pipeline here and
both follow.

The launch arguments (:data:`ARGUMENTS`) are those of ``teleop_sim.launch.py``: ``mode`` (filter),
``source`` (the hand video: camera index, video file or image folder), ``loop``, ``gui`` and
``use_sim_time``. Their values are strings, as on a ``ros2 launch`` command line; each binding
types its parameter (``str`` or ``bool``) the way ``launch_ros.ParameterValue(value_type=...)``
does, so ``source:=0`` reaches the hand tracker as the string ``"0"`` from both.

The recorder (:data:`RECORDER`, ``we_record BAG_DIR``) is one more process of the same kind; only
the runner starts it (the launch file starts the four nodes).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import yaml
from we_filter.parameters import NODE_MODES

from we_bringup.errors import BringupError

__all__ = [
    "ARGUMENTS",
    "NAMESPACE",
    "NODES",
    "PIPELINE",
    "RECORDER",
    "VIDEO_ARGUMENT",
    "ArgumentBinding",
    "LaunchArgument",
    "NodeDescription",
    "ParameterValue",
    "Pipeline",
    "format_parameter_value",
]

# A ROS parameter value as a YAML parameter file or `-p NAME:=VALUE` gives it.
ParameterValue = bool | int | float | str | tuple[bool, ...] | tuple[int, ...] | tuple[float, ...]

NAMESPACE = "/teleop"
VALUE_TYPES = ("str", "bool")
_BOOLEAN_WORDS = {"true": True, "false": False}


@dataclass(frozen=True, slots=True)
class LaunchArgument:
    """A launch argument: its default and, when restricted, the values it takes (strings)."""

    name: str
    default: str
    description: str
    choices: tuple[str, ...] | None = None

    def check(self, value: str) -> str:
        """``value`` if this argument takes it, else :class:`BringupError` naming both."""
        if not isinstance(value, str):
            raise BringupError(f"launch argument {self.name!r} must be a string, got {value!r}")
        if self.choices is not None and value not in self.choices:
            raise BringupError(
                f"launch argument {self.name}:={value!r} is not one of {', '.join(self.choices)}"
            )
        return value


@dataclass(frozen=True, slots=True)
class ArgumentBinding:
    """Parameter ``parameter`` of a node takes launch argument ``argument``, typed
    ``value_type`` (``"str"`` or ``"bool"``, as ``launch_ros.ParameterValue`` types it)."""

    parameter: str
    argument: str
    value_type: str = "str"

    def __post_init__(self) -> None:
        if self.value_type not in VALUE_TYPES:
            raise BringupError(
                f"binding of {self.parameter!r}: value_type {self.value_type!r} is not one of "
                f"{', '.join(VALUE_TYPES)}"
            )

    def typed(self, value: str) -> bool | str:
        """The parameter value of the argument's string ``value``."""
        if self.value_type == "str":
            return value
        word = value.strip().lower()
        if word not in _BOOLEAN_WORDS:
            raise BringupError(
                f"launch argument {self.argument}:={value!r} must be true or false "
                f"(it sets the bool parameter {self.parameter!r})"
            )
        return _BOOLEAN_WORDS[word]


@dataclass(frozen=True, slots=True)
class NodeDescription:
    """One process of the pipeline.

    ``name`` is the node name (``-r __node:=NAME``; None keeps the executable's own).
    ``params_file`` is a file name in ``<package>/config`` (None: no file). ``parameters`` are
    fixed overrides applied after the file, ``bindings`` after those. ``arguments`` are
    positional command-line words before ``--ros-args``, with ``{name}`` placeholders the caller
    fills (the recorder's ``{bag}``).
    """

    package: str
    executable: str
    name: str | None
    params_file: str | None = None
    parameters: Mapping[str, ParameterValue] = field(default_factory=dict)
    bindings: tuple[ArgumentBinding, ...] = ()
    remaps: tuple[tuple[str, str], ...] = ()
    arguments: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "parameters", MappingProxyType(dict(self.parameters)))
        clash = set(self.parameters) & {b.parameter for b in self.bindings}
        if clash:
            raise BringupError(
                f"{self.executable}: parameter(s) {sorted(clash)} both fixed and bound to a "
                "launch argument"
            )

    @property
    def label(self) -> str:
        """The process's name in logs and reports: the node name, else the executable."""
        return self.name or self.executable

    def resolved_parameters(self, arguments: Mapping[str, str]) -> dict[str, ParameterValue]:
        """The overrides in order: fixed parameters, then bound arguments (typed)."""
        resolved: dict[str, ParameterValue] = dict(self.parameters)
        for binding in self.bindings:
            if binding.argument not in arguments:
                raise BringupError(
                    f"{self.label}: no value for launch argument {binding.argument!r} "
                    f"(given: {', '.join(sorted(arguments)) or 'none'})"
                )
            resolved[binding.parameter] = binding.typed(arguments[binding.argument])
        return resolved


@dataclass(frozen=True, slots=True)
class Pipeline:
    """The pipeline: its namespace, launch arguments, nodes, and the node that takes the video."""

    namespace: str
    arguments: tuple[LaunchArgument, ...]
    nodes: tuple[NodeDescription, ...]
    video_node: str
    video_argument: str

    def __post_init__(self) -> None:
        labels = [n.label for n in self.nodes]
        if len(set(labels)) != len(labels):
            raise BringupError(f"node names repeat in the pipeline: {labels}")
        names = {a.name for a in self.arguments}
        for node in self.nodes:
            for binding in node.bindings:
                if binding.argument not in names:
                    raise BringupError(
                        f"{node.label} binds {binding.parameter!r} to unknown launch argument "
                        f"{binding.argument!r} (known: {', '.join(sorted(names))})"
                    )
        video = self.node(self.video_node)
        if not any(b.argument == self.video_argument for b in video.bindings):
            raise BringupError(
                f"video node {self.video_node!r} takes no launch argument {self.video_argument!r}"
            )

    def node(self, label: str) -> NodeDescription:
        """The node called ``label``."""
        for node in self.nodes:
            if node.label == label:
                return node
        raise BringupError(
            f"no node {label!r} in the pipeline (nodes: {', '.join(n.label for n in self.nodes)})"
        )

    def argument_values(self, **values: str) -> dict[str, str]:
        """Every launch argument's value: the defaults, replaced by ``values`` (checked)."""
        known = {a.name: a for a in self.arguments}
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise BringupError(
                f"unknown launch argument(s) {unknown} (known: {', '.join(sorted(known))})"
            )
        return {
            name: argument.check(values.get(name, argument.default))
            for name, argument in known.items()
        }


def format_parameter_value(value: ParameterValue) -> str:
    """``value`` as the VALUE of ``-p NAME:=VALUE``, which rcl reads as YAML.

    A string that YAML would read as something else (``"0"``, ``"true"``, ``""``) is quoted, so
    that it stays a string; a double always carries a decimal point (a DOUBLE parameter refuses
    an integer).
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        text = repr(value)
        if "e" in text and "." not in text:
            mantissa, _, exponent = text.partition("e")
            text = f"{mantissa}.0e{exponent}"
        return text
    if isinstance(value, str):
        try:
            plain = yaml.safe_load(value) == value and "\n" not in value
        except yaml.YAMLError:
            plain = False
        return value if plain else _double_quoted(value)
    if isinstance(value, tuple | list):
        return "[" + ", ".join(format_parameter_value(v) for v in value) + "]"
    raise BringupError(f"parameter value {value!r} is not a bool, int, float, str or tuple")


def _double_quoted(text: str) -> str:
    """``text`` as a YAML double-quoted scalar; what is not printable is escaped."""
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ch.isprintable():
            out.append(ch)
        elif ord(ch) < 0x10000:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(f"\\U{ord(ch):08x}")
    return '"' + "".join(out) + '"'


ARGUMENTS: tuple[LaunchArgument, ...] = (
    LaunchArgument(
        "mode", "we", "Shared-control filter of we_filter_node", choices=tuple(NODE_MODES)
    ),
    LaunchArgument(
        "source", "0", "Hand video: a camera device index, a video file, or a folder of images"
    ),
    LaunchArgument(
        "loop",
        "false",
        "Restart a video file or image folder when it ends",
        choices=("true", "false"),
    ),
    LaunchArgument(
        "gui",
        "false",
        "Open the PyBullet window (false: headless DIRECT mode)",
        choices=("true", "false"),
    ),
    LaunchArgument(
        "use_sim_time",
        "false",
        "Run every node on the simulator's /clock (published by sim_robot)",
        choices=("true", "false"),
    ),
)
VIDEO_ARGUMENT = "source"

_SIM_TIME = ArgumentBinding("use_sim_time", "use_sim_time", "bool")

NODES: tuple[NodeDescription, ...] = (
    # The clock source: it publishes /clock and stamps with the simulated time itself, so it does
    # not follow /clock (use_sim_time) like the others.
    NodeDescription(
        package="sim_robot",
        executable="sim_robot_node",
        name="sim_robot",
        params_file="sim_robot.yaml",
        bindings=(
            ArgumentBinding("gui", "gui", "bool"),
            ArgumentBinding("publish_clock", "use_sim_time", "bool"),
        ),
    ),
    NodeDescription(
        package="robot_policy",
        executable="robot_policy_node",
        name="robot_policy",
        params_file="robot_policy.yaml",
        bindings=(_SIM_TIME,),
    ),
    NodeDescription(
        package="we_filter",
        executable="we_filter_node",
        name="we_filter",
        params_file="we_filter.yaml",
        bindings=(ArgumentBinding("mode", "mode", "str"), _SIM_TIME),
    ),
    NodeDescription(
        package="hand_tracker",
        executable="hand_tracker_node",
        name="hand_tracker",
        params_file="hand_tracker.yaml",
        bindings=(
            ArgumentBinding("source", VIDEO_ARGUMENT, "str"),
            ArgumentBinding("source_loop", "loop", "bool"),
            _SIM_TIME,
        ),
    ),
)

PIPELINE = Pipeline(
    namespace=NAMESPACE,
    arguments=ARGUMENTS,
    nodes=NODES,
    video_node="hand_tracker",
    video_argument=VIDEO_ARGUMENT,
)

# Records every topic of the namespace plus /clock, /diagnostics and /joint_states into one
# rosbag2 mcap bag; {bag} is the bag directory.
RECORDER = NodeDescription(
    package="we_bringup", executable="we_record", name=None, arguments=("{bag}",)
)
