"""``we_filter_node``: the WE-Filter between a twist source, a planner and the arm (I/O only).

All behaviour lives in :class:`~we_filter.session.FilterSession`; this node declares the
parameters of :data:`~we_filter.parameters.PARAMETERS`, converts messages to plain data, calls the
session and publishes what it returns.

Topics (node-relative; the launch file uses namespace ``/teleop``):

* in: ``human_twist`` (geometry_msgs/TwistStamped, or Twist with ``human_input_stamped:=false``),
  ``robot_twist`` (TwistStamped), ``human_gripper`` and ``robot_gripper`` (std_msgs/Float64,
  optional), all with the sensor-data QoS (best effort matches reliable and best-effort
  publishers; only the newest command matters);
* out: ``filtered_twist`` (TwistStamped), ``filtered_gripper`` (Float64), ``filter_debug``
  (std_msgs/Float64MultiArray, one per filter step: rows ``e_R, e_c, W_c, accepted`` by columns
  of the channel's DOFs, labelled in ``layout.dim``; see ``FilterDebug.layout``) and
  ``/diagnostics`` (diagnostic_msgs/DiagnosticArray, 1 Hz);
* service ``~/reset`` (std_srvs/Trigger): filter state back to zero.
"""

from __future__ import annotations

import array
from collections.abc import Callable
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist, TwistStamped, Vector3
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import Float64, Float64MultiArray, Header, MultiArrayDimension, MultiArrayLayout
from std_srvs.srv import Trigger
from we_common.node_main import spin_node

from we_filter.errors import WEFilterError
from we_filter.messages import MessageBuilder
from we_filter.parameters import PARAMETERS, ParameterSpec, SessionConfig
from we_filter.session import WATCHDOG_PERIOD_S, FilterSession, SessionOutput, status_name
from we_filter.stamped import scalar_from_float64, twist_from_msg, twist_from_twist_stamped

__all__ = ["DIAGNOSTICS_PERIOD_S", "WATCHDOG_PERIOD_S", "WEFilterNode", "main"]

DIAGNOSTICS_PERIOD_S = 1.0
OUTPUT_QOS_DEPTH = 10

_MESSAGE_CLASSES = {
    cls.__name__: cls
    for cls in (
        Time,
        Header,
        Vector3,
        Twist,
        TwistStamped,
        Float64,
        Float64MultiArray,
        MultiArrayLayout,
        MultiArrayDimension,
        DiagnosticArray,
        DiagnosticStatus,
        KeyValue,
    )
}

_TYPES = {
    "double": ParameterType.PARAMETER_DOUBLE,
    "integer": ParameterType.PARAMETER_INTEGER,
    "string": ParameterType.PARAMETER_STRING,
    "bool": ParameterType.PARAMETER_BOOL,
}


def descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """The ``ParameterDescriptor`` of a parameter specification (type, range, read-only)."""
    desc = ParameterDescriptor(
        name=spec.name,
        type=_TYPES[spec.kind],
        description=spec.description,
        additional_constraints=spec.constraints,
        read_only=spec.read_only,
    )
    if spec.bounds is not None and spec.kind == "double":
        low, high = spec.bounds
        desc.floating_point_range = [
            FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)
        ]
    elif spec.bounds is not None and spec.kind == "integer":
        low, high = spec.bounds
        desc.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
    return desc


class WEFilterNode(Node):
    """The ``we_filter`` node; keyword arguments go to ``rclpy.node.Node``.

    Raises at construction when the parameters are refused: rclpy's
    ``InvalidParameterValueException`` / ``InvalidParameterTypeException`` for a value outside
    its descriptor, :class:`WEFilterError` for one the session refuses (e.g. an unknown mode).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("we_filter", **kwargs)
        try:
            for spec in PARAMETERS:
                self.declare_parameter(spec.name, spec.default, descriptor(spec))
            config = SessionConfig.from_parameters(
                {spec.name: self.get_parameter(spec.name).value for spec in PARAMETERS}
            )
            self._session = FilterSession(config)
        except Exception:
            self.destroy_node()  # a refused start must not leave a half-built node in the graph
            raise
        self._build = MessageBuilder(
            lambda name: _MESSAGE_CLASSES[name.rpartition("/")[2]],
            float_array=lambda values: array.array("d", values),
            byte=lambda level: bytes([level]),
        )
        self._status_name = status_name(self.get_name())

        self._twist_pub = self.create_publisher(TwistStamped, "filtered_twist", OUTPUT_QOS_DEPTH)
        self._gripper_pub = self.create_publisher(Float64, "filtered_gripper", OUTPUT_QOS_DEPTH)
        self._debug_pub = self.create_publisher(Float64MultiArray, "filter_debug", OUTPUT_QOS_DEPTH)
        self._diagnostics_pub = self.create_publisher(
            DiagnosticArray, "/diagnostics", OUTPUT_QOS_DEPTH
        )
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_timer(WATCHDOG_PERIOD_S, self._on_watchdog)
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._on_diagnostics)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        if config.human_input_stamped:
            self.create_subscription(
                TwistStamped, "human_twist", self._on_human_twist, qos_profile_sensor_data
            )
        else:
            self.create_subscription(
                Twist, "human_twist", self._on_human_plain_twist, qos_profile_sensor_data
            )
        self.create_subscription(
            TwistStamped, "robot_twist", self._on_robot_twist, qos_profile_sensor_data
        )
        self.create_subscription(
            Float64, "human_gripper", self._on_human_gripper, qos_profile_sensor_data
        )
        self.create_subscription(
            Float64, "robot_gripper", self._on_robot_gripper, qos_profile_sensor_data
        )
        self.get_logger().info(
            f"filtering in mode {config.mode!r}, frame {config.frame_id or '(first seen)'!r}, "
            f"output limiter {config.max_linear_accel} m/s^2, {config.max_angular_accel} rad/s^2 "
            "(0: off)"
        )

    @property
    def session(self) -> FilterSession:
        """The session this node drives."""
        return self._session

    # ------------------------------------------------------------------ callbacks

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _run(self, step: Callable[[int], SessionOutput]) -> None:
        """Call the session and publish; nothing escapes, a failure publishes a zero twist."""
        now = self._now_ns()
        try:
            self._publish(step(now))
        except Exception as err:  # never let a callback die: stop the arm instead
            self.get_logger().error(
                f"internal error, publishing zero: {err!r}", throttle_duration_sec=1.0
            )
            self._publish_zero(now)

    def _on_human_twist(self, msg: TwistStamped) -> None:
        self._run(lambda now: self._session.on_human_twist(twist_from_twist_stamped(msg), now))

    def _on_human_plain_twist(self, msg: Twist) -> None:
        self._run(lambda now: self._session.on_human_twist(twist_from_msg(msg, now, ""), now))

    def _on_robot_twist(self, msg: TwistStamped) -> None:
        self._run(lambda now: self._session.on_robot_twist(twist_from_twist_stamped(msg), now))

    def _on_human_gripper(self, msg: Float64) -> None:
        self._run(lambda now: self._session.on_human_gripper(scalar_from_float64(msg, now), now))

    def _on_robot_gripper(self, msg: Float64) -> None:
        self._run(lambda now: self._session.on_robot_gripper(scalar_from_float64(msg, now), now))

    def _on_watchdog(self) -> None:
        self._run(self._session.tick)

    def _on_diagnostics(self) -> None:
        report = self._session.diagnostics(self._now_ns())
        self._diagnostics_pub.publish(self._build.diagnostics(report, self._status_name))

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._session.reset()
        response.success = True
        response.message = "filter state reset; holding until the next human input"
        self.get_logger().info(response.message)
        return response

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        names = {spec.name for spec in PARAMETERS}
        changes = {p.name: p.value for p in parameters if p.name in names}
        if not changes:
            return SetParametersResult(successful=True)
        old = self._session.config
        try:
            self._session.reconfigure(old.with_changes(changes))
        except WEFilterError as err:
            self.get_logger().warning(f"refused parameter change {changes}: {err}")
            return SetParametersResult(successful=False, reason=str(err))
        if self._session.config.filter_parameters != old.filter_parameters:
            self.get_logger().info(f"filter rebuilt ({changes}); state reset")
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ publishing

    def _publish(self, out: SessionOutput) -> None:
        if out.twist is not None:
            self._twist_pub.publish(self._build.twist_stamped(out.twist))
        if out.gripper is not None:
            self._gripper_pub.publish(self._build.float64(out.gripper.value))
        # Building the debug array costs as much as the twist: only for an actual subscriber.
        if out.debug is not None and self._debug_pub.get_subscription_count() > 0:
            self._debug_pub.publish(self._build.debug(out.debug))
        # One call site per severity: real rclpy raises when a site changes severity between calls.
        logger = self.get_logger()
        for event in out.events:
            if event.level == "error":
                logger.error(event.message)
            else:
                logger.warning(event.message)

    def _publish_zero(self, now_ns: int) -> None:
        msg = TwistStamped()
        msg.header.stamp = self._build.time(now_ns)
        msg.header.frame_id = self._session.frame_id
        if msg.header.frame_id:  # MoveIt Servo refuses an empty frame anyway
            self._twist_pub.publish(msg)


def main(args: list[str] | None = None) -> int:
    """Console script: spin the node until shutdown; status 1 when its start-up is refused."""
    return spin_node(WEFilterNode, name="we_filter", refused=(WEFilterError,), args=args)


if __name__ == "__main__":
    raise SystemExit(main())
