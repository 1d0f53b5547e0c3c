"""Plain-data messages of the filter session: stamped, framed vectors without ROS.

Stamps are integer nanoseconds on the node's clock (ROS time, or sim time when ``use_sim_time``).
The readers at the bottom take any object shaped like the Jazzy message (an rclpy message or a
rosbags typestore message), so the node and the bag tools convert with the same code.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "NS_PER_S",
    "TWIST_DOF",
    "StampedScalar",
    "StampedTwist",
    "ns_to_stamp",
    "scalar_from_float64",
    "stamp_to_ns",
    "twist_from_msg",
    "twist_from_twist_stamped",
]

NS_PER_S = 1_000_000_000
TWIST_DOF = 6  # [vx, vy, vz, wx, wy, wz]


@dataclass(frozen=True, slots=True)
class StampedTwist:
    """A twist (linear m/s then angular rad/s, shape ``(6,)``) with its stamp and frame.

    ``frame_id`` may be empty: the session then applies its ``frame_id`` parameter.
    """

    stamp_ns: int
    frame_id: str
    twist: npt.NDArray[np.float64] = field(repr=True)

    def __post_init__(self) -> None:
        vec = np.asarray(self.twist, dtype=np.float64).reshape(-1)
        object.__setattr__(self, "twist", vec)


@dataclass(frozen=True, slots=True)
class StampedScalar:
    """A gripper opening velocity ``g`` (m/s, positive opens) stamped with its receive time.

    std_msgs/Float64 carries no header, so the stamp is the node's clock on arrival.
    """

    stamp_ns: int
    value: float


def stamp_to_ns(stamp: Any) -> int:
    """``builtin_interfaces/Time``-shaped object (``sec``, ``nanosec``) to integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def ns_to_stamp(stamp_ns: int) -> tuple[int, int]:
    """Integer nanoseconds to ``(sec, nanosec)`` with ``0 <= nanosec < 1e9`` (Time's invariant)."""
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    return sec, nanosec


def twist_from_msg(msg: Any, stamp_ns: int, frame_id: str = "") -> StampedTwist:
    """A ``geometry_msgs/Twist``-shaped object, stamped by the caller (receive time)."""
    lin, ang = msg.linear, msg.angular
    vec = np.array([lin.x, lin.y, lin.z, ang.x, ang.y, ang.z], dtype=np.float64)
    return StampedTwist(stamp_ns=int(stamp_ns), frame_id=str(frame_id), twist=vec)


def twist_from_twist_stamped(msg: Any) -> StampedTwist:
    """A ``geometry_msgs/TwistStamped``-shaped object, keeping its header stamp and frame."""
    return twist_from_msg(msg.twist, stamp_to_ns(msg.header.stamp), msg.header.frame_id)


def scalar_from_float64(msg: Any, stamp_ns: int) -> StampedScalar:
    """A ``std_msgs/Float64``-shaped object, stamped by the caller (receive time)."""
    return StampedScalar(stamp_ns=int(stamp_ns), value=float(msg.data))
