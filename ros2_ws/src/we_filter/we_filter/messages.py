"""The filter's plain data as Jazzy messages and back: the one conversion of the node and the bags.

Plain data to messages. :class:`MessageBuilder` turns the session's plain data
(:class:`~we_filter.stamped.StampedTwist`, :class:`~we_filter.stamped.StampedScalar`,
:class:`~we_filter.session.FilterDebug`, :class:`~we_filter.session.DiagnosticsReport`) into Jazzy
messages of either provider of the message classes:

* :meth:`MessageBuilder.for_rclpy`: rclpy's generated classes (``we_filter_node``);
* :meth:`MessageBuilder.for_typestore`: a rosbags typestore's (``we_bags.bag_io``, whose module
  functions ``twist_stamped_msg`` etc. are the Jazzy typestore's builder, the replay and the
  evaluation's bags).

Both construct messages from keyword arguments. They differ in two representations: a
``float64[]`` field (rclpy takes an ``array.array('d')``, rosbags a numpy array) and a ``byte``
field (rclpy takes ``bytes``, rosbags an ``int``).

Messages to plain data. :func:`twist_from_twist_stamped`, :func:`twist_from_msg` and
:func:`scalar_from_float64` (chosen by type with :func:`reader`) take any object shaped like the
Jazzy message, an rclpy message or a rosbags one, so the node and the bag tools read with the same
code. Stamps are integer nanoseconds; a message without a header takes the caller's receive time.

The node's interface. :data:`NODE_NAME`, and its topics (node-relative names of
:mod:`we_common.interfaces`) with their types: :func:`input_types` and :data:`OUTPUT_TYPES`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from we_common.interfaces import (
    DIAGNOSTICS,
    FILTER_DEBUG,
    FILTERED_GRIPPER,
    FILTERED_TWIST,
    HUMAN_GRIPPER,
    HUMAN_TWIST,
    ROBOT_GRIPPER,
    ROBOT_TWIST,
)
from we_common.message_source import MessageSource

from we_filter.errors import WEFilterError
from we_filter.stamped import StampedScalar, StampedTwist, ns_to_stamp, stamp_to_ns

if TYPE_CHECKING:  # the session's plain data; messages only read their fields
    from we_filter.session import DiagnosticsReport, FilterDebug

__all__ = [
    "DIAGNOSTIC_ARRAY",
    "FLOAT64",
    "FLOAT64_MULTI_ARRAY",
    "NODE_NAME",
    "OUTPUT_TYPES",
    "TWIST",
    "TWIST_STAMPED",
    "MessageBuilder",
    "input_types",
    "reader",
    "scalar_from_float64",
    "twist_from_msg",
    "twist_from_twist_stamped",
]

NODE_NAME = "we_filter"

TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
TWIST = "geometry_msgs/msg/Twist"
FLOAT64 = "std_msgs/msg/Float64"
FLOAT64_MULTI_ARRAY = "std_msgs/msg/Float64MultiArray"
DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"

OUTPUT_TYPES: dict[str, str] = {
    FILTERED_TWIST: TWIST_STAMPED,
    FILTERED_GRIPPER: FLOAT64,
    FILTER_DEBUG: FLOAT64_MULTI_ARRAY,
    DIAGNOSTICS: DIAGNOSTIC_ARRAY,
}
"""The node's outputs: topic (node-relative, ``/diagnostics`` global) to Jazzy message type."""


def input_types(human_input_stamped: bool = True) -> dict[str, str]:
    """The node's inputs: topic, which is also the session's input name
    (``we_filter.session.INPUTS``), to Jazzy message type. ``human_twist`` is a plain ``Twist``
    when ``human_input_stamped`` is false (the node's read-only parameter of that name)."""
    return {
        HUMAN_TWIST: TWIST_STAMPED if human_input_stamped else TWIST,
        ROBOT_TWIST: TWIST_STAMPED,
        HUMAN_GRIPPER: FLOAT64,
        ROBOT_GRIPPER: FLOAT64,
    }


# ---------------------------------------------------------------------- messages to plain data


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


def reader(msgtype: str) -> Callable[[Any, int], StampedTwist | StampedScalar]:
    """``read(msg, receive_time_ns)`` for an input message of ``msgtype``: a ``TwistStamped``
    keeps its header, a ``Twist`` takes the receive time and an empty frame, a ``Float64`` the
    receive time."""
    if msgtype == TWIST_STAMPED:
        return lambda msg, _now_ns: twist_from_twist_stamped(msg)
    if msgtype == TWIST:
        return lambda msg, now_ns: twist_from_msg(msg, now_ns, "")
    if msgtype == FLOAT64:
        return scalar_from_float64
    raise WEFilterError(f"no reader for {msgtype}; inputs are {TWIST_STAMPED}, {TWIST}, {FLOAT64}")


# ---------------------------------------------------------------------- plain data to messages


class MessageBuilder(MessageSource):
    """Builds Jazzy messages; ``get_type("geometry_msgs/msg/Twist")`` returns a message class.

    ``float_array`` turns a list of floats into the ``float64[]`` field value, ``byte`` an int
    into the ``byte`` field value. :meth:`for_rclpy` and :meth:`for_typestore` give both.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        t = self.message_class
        self._vector3 = t("geometry_msgs/msg/Vector3")
        self._twist = t(TWIST)
        self._twist_stamped = t(TWIST_STAMPED)
        self._float64 = t(FLOAT64)
        self._multi_array = t(FLOAT64_MULTI_ARRAY)
        self._layout = t("std_msgs/msg/MultiArrayLayout")
        self._dimension = t("std_msgs/msg/MultiArrayDimension")
        self._diag_array = t(DIAGNOSTIC_ARRAY)
        self._diag_status = t("diagnostic_msgs/msg/DiagnosticStatus")
        self._key_value = t("diagnostic_msgs/msg/KeyValue")

    def twist(self, twist: Sequence[float] | np.ndarray) -> Any:
        """``geometry_msgs/msg/Twist`` of ``[vx, vy, vz, wx, wy, wz]`` (m/s, rad/s)."""
        vx, vy, vz, wx, wy, wz = (float(x) for x in twist)
        return self._twist(
            linear=self._vector3(x=vx, y=vy, z=vz), angular=self._vector3(x=wx, y=wy, z=wz)
        )

    def twist_stamped(self, twist: StampedTwist, out: Any | None = None) -> Any:
        """``geometry_msgs/msg/TwistStamped`` of a :class:`~we_filter.stamped.StampedTwist`.

        ``out``: a TwistStamped of this builder's classes, filled in place and returned instead
        of a new message. A node can keep one per publisher: rclpy serialises the message in
        ``publish``, so refilling it afterwards is safe, and it costs about a fifth of building
        the five nested messages by keywords (profile_we_filter_node.md).
        """
        if out is None:
            return self._twist_stamped(
                header=self.header(twist.stamp_ns, twist.frame_id), twist=self.twist(twist.twist)
            )
        header, lin, ang = out.header, out.twist.linear, out.twist.angular
        header.stamp.sec, header.stamp.nanosec = ns_to_stamp(twist.stamp_ns)
        header.frame_id = twist.frame_id
        lin.x, lin.y, lin.z, ang.x, ang.y, ang.z = (float(x) for x in twist.twist)
        return out

    def float64(self, value: float | StampedScalar) -> Any:
        """``std_msgs/msg/Float64`` (the stamp of a :class:`StampedScalar` has no place in it)."""
        return self._float64(data=float(value.value if isinstance(value, StampedScalar) else value))

    def debug(self, debug: FilterDebug) -> Any:
        """``std_msgs/msg/Float64MultiArray`` with the labelled layout of ``FilterDebug.layout``."""
        dims = [self._dimension(label=lb, size=sz, stride=st) for lb, sz, st in debug.layout()]
        return self._multi_array(
            layout=self._layout(dim=dims, data_offset=0), data=self._float_array(debug.data())
        )

    def diagnostics(self, report: DiagnosticsReport, name: str, hardware_id: str = "") -> Any:
        """``diagnostic_msgs/msg/DiagnosticArray`` with one status named ``name``."""
        status = self._diag_status(
            level=self._byte(report.level),
            name=name,
            message=report.message,
            hardware_id=hardware_id,
            values=[self._key_value(key=k, value=v) for k, v in report.key_values()],
        )
        return self._diag_array(header=self.header(report.stamp_ns, ""), status=[status])
