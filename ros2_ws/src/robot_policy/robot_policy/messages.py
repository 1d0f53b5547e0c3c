"""Messages of the ``robot_policy`` node to and from the plain data of ``PolicySession``.

In: ``ee_pose`` (geometry_msgs/PoseStamped) becomes a :class:`Pose` (frame id, tool position (m),
quaternion x, y, z, w), the arguments of ``PolicySession.on_pose``; ``gripper_opening``
(std_msgs/Float64) its ``data`` (m). Out: an action u_R = [v (m/s); omega (rad/s); g (m/s)] (7,)
becomes ``robot_twist`` (geometry_msgs/TwistStamped in :data:`we_common.interfaces.BASE_FRAME`)
and ``robot_gripper`` (std_msgs/Float64). The node builds and reads messages only here.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy.typing as npt
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped, Vector3
from std_msgs.msg import Float64, Header
from we_common.checks import finite_array
from we_common.interfaces import BASE_FRAME

from robot_policy.errors import PolicyError

__all__ = ["Pose", "action_msgs", "opening_from_msg", "pose_from_msg", "stamp_msg"]

_NS_PER_S = 1_000_000_000


class Pose(NamedTuple):
    """A measured tool pose: ``frame_id``, ``position`` (m) and ``orientation`` (x, y, z, w)."""

    frame_id: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]


def pose_from_msg(msg: PoseStamped) -> Pose:
    """The pose of an ``ee_pose`` message, unchecked (``PolicySession.on_pose`` judges it)."""
    p, q = msg.pose.position, msg.pose.orientation
    return Pose(msg.header.frame_id, (p.x, p.y, p.z), (q.x, q.y, q.z, q.w))


def opening_from_msg(msg: Float64) -> float:
    """The finger opening (m) of a ``gripper_opening`` message, unchecked."""
    return msg.data


def stamp_msg(now_ns: int) -> Time:
    """``builtin_interfaces/Time`` of a time in ns (as ``rclpy.time.Time.to_msg``)."""
    sec, nanosec = divmod(int(now_ns), _NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def action_msgs(action: npt.ArrayLike, now_ns: int) -> tuple[TwistStamped, Float64]:
    """``robot_twist`` and ``robot_gripper`` of ``action`` (7,), stamped ``now_ns``.

    ``PolicyError`` for anything but 7 finite numbers: no malformed command is ever built.
    """
    u = finite_array("action", action, (7,), PolicyError)
    vx, vy, vz, wx, wy, wz, g = (float(a) for a in u)
    twist = TwistStamped(
        header=Header(stamp=stamp_msg(now_ns), frame_id=BASE_FRAME),
        twist=Twist(linear=Vector3(x=vx, y=vy, z=vz), angular=Vector3(x=wx, y=wy, z=wz)),
    )
    return twist, Float64(data=g)
