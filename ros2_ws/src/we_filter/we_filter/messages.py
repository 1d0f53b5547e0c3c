"""Jazzy messages built from the session's plain data, for any provider of the message classes.

The same builder serves the node (rclpy's generated classes) and the bag tools (the rosbags Jazzy
typestore): both construct messages from keyword arguments. They differ in two representations,
given to the constructor: a ``float64[]`` field (rclpy takes a list, rosbags a numpy array) and a
``byte`` field (rclpy takes ``bytes``, rosbags an ``int``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from we_filter.session import DiagnosticsReport, FilterDebug
from we_filter.stamped import StampedTwist, ns_to_stamp

__all__ = ["MessageBuilder"]


class MessageBuilder:
    """Builds Jazzy messages; ``get_type("geometry_msgs/msg/Twist")`` returns a message class.

    ``float_array`` turns a list of floats into the ``float64[]`` field value, ``byte`` an int
    into the ``byte`` field value.
    """

    def __init__(
        self,
        get_type: Callable[[str], Any],
        *,
        float_array: Callable[[list[float]], Any],
        byte: Callable[[int], Any],
    ) -> None:
        t = get_type
        self._time = t("builtin_interfaces/msg/Time")
        self._header = t("std_msgs/msg/Header")
        self._vector3 = t("geometry_msgs/msg/Vector3")
        self._twist = t("geometry_msgs/msg/Twist")
        self._twist_stamped = t("geometry_msgs/msg/TwistStamped")
        self._float64 = t("std_msgs/msg/Float64")
        self._multi_array = t("std_msgs/msg/Float64MultiArray")
        self._layout = t("std_msgs/msg/MultiArrayLayout")
        self._dimension = t("std_msgs/msg/MultiArrayDimension")
        self._diag_array = t("diagnostic_msgs/msg/DiagnosticArray")
        self._diag_status = t("diagnostic_msgs/msg/DiagnosticStatus")
        self._key_value = t("diagnostic_msgs/msg/KeyValue")
        self._float_array = float_array
        self._byte = byte

    def time(self, stamp_ns: int) -> Any:
        """``builtin_interfaces/msg/Time`` of integer nanoseconds."""
        sec, nanosec = ns_to_stamp(stamp_ns)
        return self._time(sec=sec, nanosec=nanosec)

    def header(self, stamp_ns: int, frame_id: str) -> Any:
        """``std_msgs/msg/Header``."""
        return self._header(stamp=self.time(stamp_ns), frame_id=frame_id)

    def twist(self, twist: Sequence[float] | np.ndarray) -> Any:
        """``geometry_msgs/msg/Twist`` of ``[vx, vy, vz, wx, wy, wz]`` (m/s, rad/s)."""
        vx, vy, vz, wx, wy, wz = (float(x) for x in twist)
        return self._twist(
            linear=self._vector3(x=vx, y=vy, z=vz), angular=self._vector3(x=wx, y=wy, z=wz)
        )

    def twist_stamped(self, twist: StampedTwist) -> Any:
        """``geometry_msgs/msg/TwistStamped`` of a :class:`~we_filter.stamped.StampedTwist`."""
        return self._twist_stamped(
            header=self.header(twist.stamp_ns, twist.frame_id), twist=self.twist(twist.twist)
        )

    def float64(self, value: float) -> Any:
        """``std_msgs/msg/Float64``."""
        return self._float64(data=float(value))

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
