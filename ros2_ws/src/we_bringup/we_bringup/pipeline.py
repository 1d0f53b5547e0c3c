"""The one description of the WE-Filter pipeline, read by the launch files and by ``we_pipeline``.

Plain data, no ROS: which executables run (package, executable, node name), each node's YAML
parameter file (we_bringup's ``config/<node>.yaml``, in its share directory once installed), the
namespace, remaps, fixed parameter overrides, and which parameters take the value of a launch
argument. :mod:`we_bringup.launching` turns it into ``launch_ros`` Nodes (the launch files);
:mod:`we_bringup.runner` into ``--ros-args`` command lines (``-r __ns:=/teleop -r __node:=NAME
--params-file FILE -p NAME:=VALUE``, what ``ros2 run`` passes). Change the pipeline here and
both follow.

The launch arguments of ``teleop_sim.launch.py`` (:data:`TELEOP_ARGUMENTS`) are ``operator``
(:data:`OPERATOR_ARGUMENT`: ``model``, the default, or ``hand``, the pipeline of
:data:`OPERATORS`, as ``we_pipeline --operator``) and the pipelines' own (:data:`ARGUMENTS`):
``mode`` (filter), ``source`` (the hand video: camera index, video file or image folder; with
``operator:=hand``), ``loop``, ``gui`` and ``use_sim_time``. Their values are strings, as on
a ``ros2 launch`` command line; each binding types its parameter (``str`` or ``bool``) the way
``launch_ros.ParameterValue(value_type=...)`` does, so ``source:=0`` reaches the hand tracker
as the string ``"0"`` from both.

The recorder (:data:`RECORDER`, ``we_record BAG_DIR``) is one more process of the same kind; only
the runner starts it (the launch file starts the four nodes).

Each node can also be launched alone (``launch/<node>.launch.py``): :data:`NODE_LAUNCHES` gives
those launch files' own arguments, the parameters they set and the topics they remap, on top of
the node's entry in :data:`NODES`; every one also takes ``namespace`` and ``params_file``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import yaml
from we_common.interfaces import DEFAULT_NAMESPACE
from we_filter.parameters import NODE_MODES

from we_bringup.errors import BringupError

__all__ = [
    "ARGUMENTS",
    "COMMON_NODE_ARGUMENTS",
    "LIVE_SCENE_CAMERA",
    "MODEL_PIPELINE",
    "NAMESPACE",
    "NODES",
    "NODE_LAUNCHES",
    "OPERATORS",
    "OPERATOR_ARGUMENT",
    "PIPELINE",
    "RECORDER",
    "RESET_ORDER",
    "SCENE_CAMERA",
    "SIM_OPERATOR",
    "TELEOP_ARGUMENTS",
    "VIDEO_ARGUMENT",
    "ArgumentBinding",
    "LaunchArgument",
    "NodeDescription",
    "NodeLaunch",
    "ParameterValue",
    "Pipeline",
    "RemapBinding",
    "format_parameter_value",
]

# A ROS parameter value as a YAML parameter file or `-p NAME:=VALUE` gives it.
ParameterValue = bool | int | float | str | tuple[bool, ...] | tuple[int, ...] | tuple[float, ...]

NAMESPACE = DEFAULT_NAMESPACE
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
class RemapBinding:
    """Topic ``topic`` of a node is remapped to the name given by launch argument ``argument``."""

    topic: str
    argument: str


@dataclass(frozen=True, slots=True)
class NodeDescription:
    """One process of the pipeline.

    ``name`` is the node name (``-r __node:=NAME``; None keeps the executable's own).
    ``params_file`` is a file name in we_bringup's ``config`` (None: no file). ``parameters`` are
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
    """The pipeline: its namespace, launch arguments, nodes, and the node that takes the video
    (the operator: hand_tracker, or none with the model operator)."""

    namespace: str
    arguments: tuple[LaunchArgument, ...]
    nodes: tuple[NodeDescription, ...]
    video_node: str | None  # None: no node takes a video (the model operator)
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
        if self.video_node is None:
            return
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


@dataclass(frozen=True, slots=True)
class NodeLaunch:
    """``launch/<node>.launch.py``: the pipeline's node ``node`` alone.

    ``arguments`` are its launch arguments besides ``namespace`` and ``params_file`` (which every
    one takes: :data:`COMMON_NODE_ARGUMENTS`), ``bindings`` the parameters they set after the
    parameter file, ``remaps`` the topics they name.
    """

    node: str
    arguments: tuple[LaunchArgument, ...] = ()
    bindings: tuple[ArgumentBinding, ...] = ()
    remaps: tuple[RemapBinding, ...] = ()

    def __post_init__(self) -> None:
        names = [a.name for a in self.arguments]
        reserved = set(names) & set(COMMON_NODE_ARGUMENTS)
        if reserved or len(set(names)) != len(names):
            raise BringupError(
                f"{self.node}.launch.py: launch arguments {names} repeat a name or take one of "
                f"{', '.join(COMMON_NODE_ARGUMENTS)}"
            )
        used = [b.argument for b in self.bindings] + [r.argument for r in self.remaps]
        unknown = sorted(set(used) - set(names))
        if unknown:
            raise BringupError(
                f"{self.node}.launch.py uses undeclared launch argument(s) {unknown} "
                f"(declared: {', '.join(names) or 'none'})"
            )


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
_ON_OFF = ("true", "false")
# Every node launch file's own two: the namespace (default NAMESPACE) and the parameter file
# (default the node's own file in we_bringup's share directory).
COMMON_NODE_ARGUMENTS = ("namespace", "params_file")

_SIM_TIME = ArgumentBinding("use_sim_time", "use_sim_time", "bool")

# sim_robot's scene camera is off in the pipeline: one 320x240 frame costs about 58 ms of
# sim_robot's CPU, which keeps the simulation from real time on 2 cores, so we_pipeline renders
# the episode video from the bag after the run (we_bringup.episode_render). LIVE_SCENE_CAMERA is
# the camera of `we_pipeline --live-camera` (the video's 320x240 at 10 Hz, live).
SCENE_CAMERA: Mapping[str, ParameterValue] = MappingProxyType({"camera_rate_hz": 0.0})
LIVE_SCENE_CAMERA: Mapping[str, ParameterValue] = MappingProxyType(
    {"camera_rate_hz": 10.0, "camera_width": 320, "camera_height": 240}
)

NODES: tuple[NodeDescription, ...] = (
    # The clock source: it publishes /clock and stamps with the simulated time itself, so it does
    # not follow /clock (use_sim_time) like the others.
    NodeDescription(
        package="sim_robot",
        executable="sim_robot_node",
        name="sim_robot",
        params_file="sim_robot.yaml",
        parameters=SCENE_CAMERA,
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
"""The pipeline with a person's hand as the operator (hand_tracker on a camera or a video)."""

# The simulated operator (the evaluation's operator model as a node): it publishes what
# hand_tracker publishes (human_twist, human_gripper, hand_tracked) from what the arm publishes.
SIM_OPERATOR = NodeDescription(
    package="sim_operator",
    executable="sim_operator_node",
    name="sim_operator",
    params_file="sim_operator.yaml",
    bindings=(_SIM_TIME,),
)

MODEL_PIPELINE = Pipeline(
    namespace=NAMESPACE,
    arguments=ARGUMENTS,
    nodes=(*(n for n in NODES if n.label != "hand_tracker"), SIM_OPERATOR),
    video_node=None,
    video_argument=VIDEO_ARGUMENT,
)
"""The pipeline with the simulated operator (``we_pipeline``'s default, ``--operator model``)."""

OPERATORS: Mapping[str, Pipeline] = MappingProxyType({"model": MODEL_PIPELINE, "hand": PIPELINE})
"""``we_pipeline --operator`` and ``teleop_sim.launch.py operator:=``: the pipeline of each
operator."""

OPERATOR_ARGUMENT = LaunchArgument(
    "operator",
    "model",
    "The operator: model (sim_operator, the evaluation's operator model) or hand (hand_tracker "
    "on source)",
    choices=tuple(OPERATORS),
)
TELEOP_ARGUMENTS: tuple[LaunchArgument, ...] = (OPERATOR_ARGUMENT, *ARGUMENTS)
"""The launch arguments of ``teleop_sim.launch.py``."""

# Nodes whose ~/reset (std_srvs/Trigger) starts the next episode, in the order the runner calls
# them: the arm last, so the others have restarted when its new episode begins.
RESET_ORDER = ("sim_operator", "robot_policy", "we_filter", "sim_robot")

# Records every topic of the namespace plus /clock, /diagnostics and /joint_states into one
# rosbag2 mcap bag; {bag} is the bag directory.
RECORDER = NodeDescription(
    package="we_bringup", executable="we_record", name=None, arguments=("{bag}",)
)


def _pipeline_argument(name: str) -> LaunchArgument:
    return next(a for a in ARGUMENTS if a.name == name)


_NODE_SIM_TIME = LaunchArgument(
    "use_sim_time",
    "false",
    "Run the node on /clock (sim_robot publishes it with publish_clock:=true)",
    choices=_ON_OFF,
)


def _node_launches(*launches: NodeLaunch) -> Mapping[str, NodeLaunch]:
    for launch in launches:
        PIPELINE.node(launch.node)  # a BringupError naming it when the pipeline has no such node
    return MappingProxyType({launch.node: launch for launch in launches})


NODE_LAUNCHES: Mapping[str, NodeLaunch] = _node_launches(
    NodeLaunch(
        "hand_tracker",
        arguments=(
            LaunchArgument(
                "source",
                "0",
                "Camera device index, video file or image folder; '' reads image_topic",
            ),
            _pipeline_argument("loop"),
            LaunchArgument(
                "image_topic",
                "/camera/color/image_raw",
                "sensor_msgs/Image topic of a camera driver (used when source is '')",
            ),
            LaunchArgument(
                "depth_topic",
                "/camera/aligned_depth_to_color/image_raw",
                "Aligned depth image topic (used when use_depth is true)",
            ),
            LaunchArgument(
                "use_depth",
                "false",
                "Take the palm depth from the aligned depth image",
                choices=_ON_OFF,
            ),
            LaunchArgument(
                "publish_image", "false", "Publish the annotated hand_image", choices=_ON_OFF
            ),
            LaunchArgument(
                "use_sim_time", "false", "Stamp source frames with /clock", choices=_ON_OFF
            ),
        ),
        bindings=(
            ArgumentBinding("source", "source", "str"),
            ArgumentBinding("source_loop", "loop", "bool"),
            ArgumentBinding("use_depth", "use_depth", "bool"),
            ArgumentBinding("publish_image", "publish_image", "bool"),
            _SIM_TIME,
        ),
        remaps=(
            RemapBinding("hand_camera/image_raw", "image_topic"),
            RemapBinding("hand_camera/depth/image_raw", "depth_topic"),
        ),
    ),
    NodeLaunch("robot_policy", arguments=(_NODE_SIM_TIME,), bindings=(_SIM_TIME,)),
    NodeLaunch(
        "sim_robot",
        arguments=(
            LaunchArgument(
                "publish_clock",
                "false",
                "Publish /clock and stamp with the simulated time (run the other nodes with "
                "use_sim_time:=true)",
                choices=_ON_OFF,
            ),
            _pipeline_argument("gui"),
        ),
        bindings=(
            ArgumentBinding("publish_clock", "publish_clock", "bool"),
            ArgumentBinding("gui", "gui", "bool"),
        ),
    ),
    NodeLaunch(
        "we_filter",
        arguments=(
            _pipeline_argument("mode"),
            _NODE_SIM_TIME,
            LaunchArgument(
                "filtered_twist_topic",
                "filtered_twist",
                "Topic of the filtered twist (e.g. /servo_node/delta_twist_cmds for MoveIt Servo)",
            ),
        ),
        bindings=(ArgumentBinding("mode", "mode", "str"), _SIM_TIME),
        remaps=(RemapBinding("filtered_twist", "filtered_twist_topic"),),
    ),
)
