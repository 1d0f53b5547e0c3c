"""The real-arm recipe (``launch/real_arm.launch.py``) as plain data: no ROS, no ``launch``.

Three of the pipeline's nodes on a real arm behind MoveIt Servo: ``hand_tracker`` (the operator's
hand on a camera), ``robot_policy`` (the planner; its ``ee_pose`` and ``gripper_opening`` come
from your drivers) and ``we_filter``, whose ``filtered_twist`` is remapped onto Servo's twist
command input (:data:`SERVO_TWIST_TOPIC`, Servo's ``cartesian_command_in_topic`` under its node
name ``servo_node``). Servo itself is started by your MoveIt configuration, with
``config/servo_overlay.yaml`` on top of its own parameters (docs/ros.md).

Parameters of each node, lowest first (:func:`we_bringup.launching.parameter_layers`): its
packaged file (``config/<node>.yaml``), the defaults of the launch arguments not given, then, for
``we_filter``, the robot profile (``config/<robot_profile>.yaml``: :data:`PROFILES`, default
:data:`DEFAULT_PROFILE`, the conservative one) and your own ``params_file`` when you give one,
and last the arguments you gave.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from we_common.interfaces import BASE_FRAME, EE_POSE, FILTERED_TWIST, GRIPPER_OPENING
from we_filter.parameters import NODE_MODES

from we_bringup.errors import BringupError
from we_bringup.pipeline import NAMESPACE, ArgumentBinding, LaunchArgument, RemapBinding

__all__ = [
    "ARGUMENTS",
    "DEFAULT_PROFILE",
    "NODES",
    "PROFILES",
    "SERVO_NODE",
    "SERVO_TWIST_TOPIC",
    "RealArmNode",
    "parameter_files",
]

SERVO_NODE = "servo_node"
"""MoveIt Servo's node name in its own launch files (moveit_servo's demo_ros_api.launch.py)."""
SERVO_TWIST_TOPIC = f"/{SERVO_NODE}/delta_twist_cmds"
"""Servo's twist input: its ``cartesian_command_in_topic`` default ``~/delta_twist_cmds``."""
PROFILES = ("generic", "panda")
DEFAULT_PROFILE = "generic"


@dataclass(frozen=True, slots=True)
class RealArmNode:
    """One node of the recipe: ``base_file`` is its packaged ``config`` file (below everything
    else), ``profiled`` whether the robot profile and ``params_file`` apply to it."""

    package: str
    executable: str
    name: str
    base_file: str
    bindings: tuple[ArgumentBinding, ...] = ()
    remaps: tuple[RemapBinding, ...] = ()
    profiled: bool = False


ARGUMENTS: tuple[LaunchArgument, ...] = (
    LaunchArgument("namespace", NAMESPACE, "Namespace of the three nodes"),
    LaunchArgument(
        "robot_profile",
        DEFAULT_PROFILE,
        "we_filter's output limits: we_bringup's config/<robot_profile>.yaml, after "
        "config/we_filter.yaml",
        choices=PROFILES,
    ),
    LaunchArgument(
        "params_file",
        "",
        "Your own we_filter parameter file, applied after the robot profile ('' for none)",
    ),
    LaunchArgument("mode", "we", "Shared-control filter of we_filter_node", tuple(NODE_MODES)),
    LaunchArgument(
        "frame_id",
        BASE_FRAME,
        "Frame of every twist (the arm's base frame): Servo transforms a command from its "
        "header.frame_id",
    ),
    LaunchArgument(
        "command_topic",
        SERVO_TWIST_TOPIC,
        "Where filtered_twist goes: Servo's cartesian_command_in_topic",
    ),
    LaunchArgument("source", "0", "Hand camera: a device index, a video file or an image folder"),
    LaunchArgument(
        "ee_pose_topic", EE_POSE, "PoseStamped of the end effector in frame_id (your driver)"
    ),
    LaunchArgument(
        "gripper_opening_topic",
        GRIPPER_OPENING,
        "Float64 gripper opening (m) (your driver)",
    ),
)

NODES: tuple[RealArmNode, ...] = (
    RealArmNode(
        "hand_tracker",
        "hand_tracker_node",
        "hand_tracker",
        "hand_tracker.yaml",
        bindings=(
            ArgumentBinding("source", "source", "str"),
            ArgumentBinding("robot_frame", "frame_id", "str"),
        ),
    ),
    RealArmNode(
        "robot_policy",
        "robot_policy_node",
        "robot_policy",
        "robot_policy.yaml",
        remaps=(
            RemapBinding(EE_POSE, "ee_pose_topic"),
            RemapBinding(GRIPPER_OPENING, "gripper_opening_topic"),
        ),
    ),
    RealArmNode(
        "we_filter",
        "we_filter_node",
        "we_filter",
        "we_filter.yaml",
        bindings=(
            ArgumentBinding("mode", "mode", "str"),
            ArgumentBinding("frame_id", "frame_id", "str"),
        ),
        remaps=(RemapBinding(FILTERED_TWIST, "command_topic"),),
        profiled=True,
    ),
)


def parameter_files(
    node: RealArmNode, values: Mapping[str, str]
) -> tuple[tuple[str, ...] | str, ...]:
    """The files of ``node`` above the argument defaults, given the launch arguments' ``values``:
    ``("we_bringup", "config", "<robot_profile>.yaml")`` and the ``params_file`` path if any
    (none for a node without the profile)."""
    if not node.profiled:
        return ()
    profile = values["robot_profile"]
    if profile not in PROFILES:
        raise BringupError(f"robot_profile:={profile!r} is not one of {', '.join(PROFILES)}")
    files: list[tuple[str, ...] | str] = [("we_bringup", "config", f"{profile}.yaml")]
    if values["params_file"].strip():
        files.append(values["params_file"])
    return tuple(files)
