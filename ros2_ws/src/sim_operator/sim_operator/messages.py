"""The simulated operator's messages: rclpy messages to the session's plain data and back.

In: ``ee_pose`` and ``object_pose`` (geometry_msgs/PoseStamped) as ``(frame_id, position,
quaternion)``, ``gripper_opening`` (std_msgs/Float64) as metres, ``task_status``
(std_msgs/String) as its JSON text; no check happens here, the session judges them. Out: an
:class:`~sim_operator.session.OperatorOutput` as the hand tracker's messages: ``human_twist``
(geometry_msgs/TwistStamped), ``human_gripper`` (std_msgs/Float64, m/s) and ``hand_tracked``
(std_msgs/Bool), the same types the hand tracker publishes on the same topics.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TwistStamped
from std_msgs.msg import Bool, Float64

from sim_operator.session import OperatorOutput

__all__ = [
    "OutputMessages",
    "opening_from_msg",
    "output_messages",
    "pose_from_msg",
    "status_from_msg",
]

_NS = 1_000_000_000

Vector = tuple[float, ...]


def pose_from_msg(msg: Any) -> tuple[str, Vector, Vector]:
    """A geometry_msgs/PoseStamped as ``(frame_id, (x, y, z) m, (x, y, z, w))``."""
    p, q = msg.pose.position, msg.pose.orientation
    return msg.header.frame_id, (p.x, p.y, p.z), (q.x, q.y, q.z, q.w)


def opening_from_msg(msg: Any) -> float:
    """``gripper_opening`` (std_msgs/Float64) in metres."""
    return msg.data


def status_from_msg(msg: Any) -> str:
    """``task_status`` (std_msgs/String): its JSON text."""
    return msg.data


@dataclass(frozen=True)
class OutputMessages:
    """What the node publishes for one tick (``twist`` and ``gripper`` only with a command)."""

    twist: TwistStamped
    gripper: Float64
    tracked: Bool


def output_messages(out: OperatorOutput) -> OutputMessages:
    """The messages of ``out``, the twist stamped with its tick's time in its frame."""
    twist = TwistStamped()
    twist.header.stamp = Time(sec=out.stamp_ns // _NS, nanosec=out.stamp_ns % _NS)
    twist.header.frame_id = out.frame_id
    linear, angular = twist.twist.linear, twist.twist.angular
    linear.x, linear.y, linear.z, angular.x, angular.y, angular.z = (float(v) for v in out.twist)
    return OutputMessages(
        twist=twist,
        gripper=Float64(data=float(out.gripper_velocity)),
        tracked=Bool(data=bool(out.tracked)),
    )
