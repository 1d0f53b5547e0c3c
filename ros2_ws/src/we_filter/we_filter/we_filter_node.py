"""``we_filter_node``: the WE-Filter between a twist source, a planner and the arm (I/O only).

All behaviour lives in :class:`~we_filter.session.FilterSession`; this node declares the
parameters of :data:`~we_filter.parameters.PARAMETERS`, converts messages to plain data and back
(:mod:`we_filter.messages`), calls the session and publishes what it returns.

Topics (node-relative names of :mod:`we_common.interfaces`; the launch file uses namespace
``/teleop``):

* in: ``human_twist`` (geometry_msgs/TwistStamped, or Twist with ``human_input_stamped:=false``),
  ``robot_twist`` (TwistStamped), ``human_gripper`` and ``robot_gripper`` (std_msgs/Float64,
  optional), all with the sensor-data QoS (best effort matches reliable and best-effort
  publishers; only the newest command matters);
* out: ``filtered_twist`` (TwistStamped), ``filtered_gripper`` (Float64) (reliable, KEEP_LAST 10;
  best effort with ``output_reliable:=false``; from the first command until the final zero of
  a stop never silent longer than ``max_output_gap_s``: the watchdog timer wakes at the
  session's next deadline, :meth:`FilterSession.deadline_ns`, and sleeps while every channel
  is silent),
  ``filter_debug``
  (std_msgs/Float64MultiArray, one per filter step: rows ``e_R, e_c, W_c, accepted`` by columns
  of the channel's DOFs, labelled in ``layout.dim``; see ``FilterDebug.layout``) and
  ``/diagnostics`` (diagnostic_msgs/DiagnosticArray, 1 Hz), and per filter step, while anybody
  subscribes (checked once a second), ``~/debug/twist/<q>`` (TwistStamped, one DOF per field)
  and ``~/debug/gripper/<q>`` (Float64) for each quantity ``q`` of :data:`DEBUG_QUANTITIES`;
* in: ``hand_tracked`` (std_msgs/Bool, sensor-data QoS): false, the operator is absent, stops
  every channel as the dead-man does, in every mode; never received, the dead-man alone;
* service ``~/reset`` (std_srvs/Trigger): filter state back to zero;
* service ``~/pause`` (std_srvs/SetBool): true stops the output with the stop ramp and keeps it
  stopped whatever the inputs do, false resumes (``start_paused`` starts paused).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from geometry_msgs.msg import TwistStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.event_handler import (
    IncompatibleTypeInfo,
    PublisherEventCallbacks,
    QoSOfferedIncompatibleQoSInfo,
    SubscriptionEventCallbacks,
)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (
    QoSProfile,
    ReliabilityPolicy,
    qos_policy_name_from_kind,
    qos_profile_sensor_data,
)
from std_msgs.msg import Bool, Float64
from std_srvs.srv import SetBool, Trigger
from we_common.interfaces import (
    DIAGNOSTICS,
    FILTER_DEBUG,
    FILTERED_GRIPPER,
    FILTERED_TWIST,
    HAND_TRACKED,
    HUMAN_TWIST,
)
from we_common.node_main import spin_node
from we_common.parameters import declare_parameters

from we_filter.errors import WEFilterError
from we_filter.messages import NODE_NAME, OUTPUT_TYPES, MessageBuilder, input_types, reader
from we_filter.parameters import PARAMETERS, FilterSessionConfig
from we_filter.session import (
    GRIPPER_LABELS,
    TWIST_LABELS,
    WATCHDOG_PERIOD_NS,
    WATCHDOG_PERIOD_S,
    FilterDebug,
    FilterSession,
    SessionOutput,
    status_name,
)
from we_filter.stamped import TWIST_DOF, StampedTwist

__all__ = [
    "DEBUG_QUANTITIES",
    "DIAGNOSTICS_PERIOD_S",
    "WATCHDOG_PERIOD_S",
    "WEFilterNode",
    "main",
    "output_qos",
]

DIAGNOSTICS_PERIOD_S = 1.0
OUTPUT_QOS_DEPTH = 10
MIN_WAKE_NS = 1_000_000  # the watchdog's shortest sleep: at most 1 kHz, even for a deadline missed
DEBUG_QUANTITIES = ("u_h", "u_r", "u_con", "e_r", "e_c", "w_c", "accepted")
"""The per-step quantities of ``~/debug/twist/<name>`` (TwistStamped: ``linear.x`` is the value
for ``vx``, ..., ``angular.z`` for ``wz``) and ``~/debug/gripper/<name>`` (Float64)."""


def output_qos(reliable: bool) -> QoSProfile:
    """The QoS of ``filtered_twist`` and ``filtered_gripper``: KEEP_LAST 10, volatile, reliable
    (parameter ``output_reliable`` true, the default: what MoveIt Servo's system-default and
    twist_mux's subscriptions expect) or best effort."""
    policy = ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT
    return QoSProfile(depth=OUTPUT_QOS_DEPTH, reliability=policy)


class WEFilterNode(Node):
    """The ``we_filter`` node; keyword arguments go to ``rclpy.node.Node``.

    Raises at construction when the parameters are refused: rclpy's
    ``InvalidParameterValueException`` / ``InvalidParameterTypeException`` for a value outside
    its descriptor, :class:`WEFilterError` for one the session refuses (e.g. an unknown mode).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        try:
            config = FilterSessionConfig.from_parameters(declare_parameters(self, PARAMETERS))
            self._session = FilterSession(config)
        except Exception:
            self.destroy_node()  # a refused start must not leave a half-built node in the graph
            raise
        self._build = MessageBuilder.for_rclpy()
        self._status_name = status_name(self.get_name())
        self._hardware_id = self.get_fully_qualified_name()

        command_qos = output_qos(config.output_reliable)
        commands = (FILTERED_TWIST, FILTERED_GRIPPER)
        publishers = {
            topic: self.create_publisher(
                self._build.message_class(t),
                topic,
                command_qos if topic in commands else OUTPUT_QOS_DEPTH,
                event_callbacks=self._publisher_events(topic if topic in commands else None),
            )
            for topic, t in OUTPUT_TYPES.items()
        }
        self._twist_pub = publishers[FILTERED_TWIST]
        # Filled in place per output: publish serialises at once, so one message can be reused.
        self._twist_msg = self._build.message_class(OUTPUT_TYPES[FILTERED_TWIST])()
        self._gripper_pub = publishers[FILTERED_GRIPPER]
        self._debug_pub = publishers[FILTER_DEBUG]
        self._diagnostics_pub = publishers[DIAGNOSTICS]
        self._debug_topics = {
            part: {
                # No QoS event handlers: each would be walked at every wait of the executor.
                name: self.create_publisher(
                    msg_class,
                    f"~/debug/{part}/{name}",
                    OUTPUT_QOS_DEPTH,
                    event_callbacks=self._publisher_events(None),
                )
                for name in DEBUG_QUANTITIES
            }
            for part, msg_class in (("twist", TwistStamped), ("gripper", Float64))
        }
        self._debug_wanted = False  # a ~/debug/ topic has a subscriber (checked at 1 Hz)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_service(SetBool, "~/pause", self._on_pause)
        # Started by _schedule at the session's next deadline only: ticks with nothing due
        # cost a wait-set rebuild each (idle CPU 11.8 % at a fixed 100 Hz, H3's profile).
        self._watchdog = self.create_timer(WATCHDOG_PERIOD_S, self._on_watchdog, autostart=False)
        self._armed_ns: int | None = None  # the deadline the watchdog is armed for
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._on_diagnostics)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        # Each topic is the session's input of that name.
        for topic, msgtype in input_types(config.human_input_stamped).items():
            self.create_subscription(
                self._build.message_class(msgtype),
                topic,
                self._input_callback(topic, reader(msgtype)),
                qos_profile_sensor_data,
                event_callbacks=self._subscription_events(topic == HUMAN_TWIST),
            )
        self.create_subscription(
            Bool,
            HAND_TRACKED,
            self._on_hand_tracked,
            qos_profile_sensor_data,
            event_callbacks=self._subscription_events(False),
        )
        self.get_logger().info(
            f"filtering in mode {config.mode!r}, frame {config.frame_id or '(first seen)'!r}, "
            f"output limiter {config.max_linear_accel} m/s^2, {config.max_angular_accel} rad/s^2, "
            f"{config.max_linear_jerk} m/s^3, {config.max_angular_jerk} rad/s^3 (0: off)"
        )

    @property
    def session(self) -> FilterSession:
        """The session this node drives."""
        return self._session

    # ------------------------------------------------------------------ QoS events

    # Each QoS event handler is a waitable that the executor walks in Python at every wait
    # (rclpy's defaults are two per publisher and subscription). Kept: the warnings that a wrong
    # choice of this node's own parameters needs, an incompatible QoS on the command outputs
    # (``output_reliable:=false`` meets a reliable subscriber, e.g. MoveIt Servo's) and an
    # incompatible type on ``human_twist`` (a plain Twist source, ``human_input_stamped``).

    def _publisher_events(self, topic: str | None) -> PublisherEventCallbacks:
        if topic is None:
            return PublisherEventCallbacks(use_default_callbacks=False)

        def incompatible_qos(event: QoSOfferedIncompatibleQoSInfo) -> None:
            policy = qos_policy_name_from_kind(event.last_policy_kind)
            self.get_logger().warning(
                f"a subscriber of {topic!r} requests a QoS incompatible with ours (policy "
                f"{policy}): it receives nothing; output_reliable sets our reliability"
            )

        return PublisherEventCallbacks(
            incompatible_qos=incompatible_qos, use_default_callbacks=False
        )

    def _subscription_events(self, type_warning: bool) -> SubscriptionEventCallbacks:
        if not type_warning:
            return SubscriptionEventCallbacks(use_default_callbacks=False)

        def incompatible_type(event: IncompatibleTypeInfo) -> None:
            self.get_logger().warning(
                f"a publisher of {HUMAN_TWIST!r} has another message type: we receive nothing "
                "from it (human_input_stamped chooses TwistStamped or Twist)"
            )

        return SubscriptionEventCallbacks(
            incompatible_type=incompatible_type, use_default_callbacks=False
        )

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
        self._schedule(now)

    def _schedule(self, now_ns: int | None = None) -> None:
        """Start the watchdog timer for the session's next deadline (a repeat after
        ``max_output_gap_s``, a ramp step, a final zero, the dead-man), or stop it while every
        channel is silent; called after everything that may change the deadline. ``now_ns``:
        the clock read by the caller's callback (it ran for microseconds), else read here."""
        now = self._now_ns() if now_ns is None else now_ns
        try:
            due = self._session.deadline_ns()
        except Exception as err:  # keep ticking as a fixed watchdog rather than go silent
            self.get_logger().error(
                f"internal error, ticking every {WATCHDOG_PERIOD_S} s: {err!r}",
                throttle_duration_sec=1.0,
            )
            due = now + WATCHDOG_PERIOD_NS
        if due is None:
            if self._armed_ns is not None:
                self._watchdog.cancel()
                self._armed_ns = None
            return
        if due == self._armed_ns and not self._watchdog.is_canceled():
            return  # already armed for it (a robot input that moved no deadline)
        self._watchdog.timer_period_ns = max(due - now, MIN_WAKE_NS)
        self._watchdog.reset()
        self._armed_ns = due

    def _input_callback(self, name: str, read: Callable[[Any, int], Any]) -> Callable[[Any], None]:
        def callback(msg: Any) -> None:
            # A step's debug record only for a reader (filter_debug: now; ~/debug/: at 1 Hz).
            self._session.debug_wanted = (
                self._debug_wanted or self._debug_pub.get_subscription_count() > 0
            )
            self._run(lambda now: self._session.handle(name, read(msg, now), now))

        return callback

    def _on_watchdog(self) -> None:
        self._armed_ns = None  # fired: a periodic timer, re-armed (or cancelled) by _schedule
        self._run(self._session.tick)

    def _on_diagnostics(self) -> None:
        # Off the hot path: whether anybody reads ~/debug/ is asked once a second.
        self._debug_wanted = any(
            pub.get_subscription_count() > 0
            for pubs in self._debug_topics.values()
            for pub in pubs.values()
        )
        report = self._session.diagnostics(self._now_ns())
        self._diagnostics_pub.publish(
            self._build.diagnostics(report, self._status_name, self._hardware_id)
        )

    def _on_hand_tracked(self, msg: Bool) -> None:
        self._run(lambda now: self._session.on_hand_tracked(bool(msg.data), now))

    def _on_pause(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        if request.data:
            self._run(self._session.pause)
            response.message = "paused: stopping with the stop ramp; holding until resumed"
        else:
            self._run(self._session.resume)
            response.message = "resumed: the next fresh human input moves the arm"
        response.success = True
        self.get_logger().info(response.message)
        return response

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._session.reset()
        self._schedule()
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
        self._schedule()  # timeouts and max_output_gap_s move the deadline
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ publishing

    def _publish(self, out: SessionOutput) -> None:
        if out.twist is not None:
            self._twist_pub.publish(self._build.twist_stamped(out.twist, out=self._twist_msg))
        if out.gripper is not None:
            self._gripper_pub.publish(self._build.float64(out.gripper))
        # Building the debug array costs as much as the twist: only for an actual subscriber.
        if out.debug is not None and self._debug_pub.get_subscription_count() > 0:
            self._debug_pub.publish(self._build.debug(out.debug))
        if out.debug is not None and self._debug_wanted:
            self._publish_debug(out.debug)
        # One call site per severity: real rclpy raises when a site changes severity between calls.
        logger = self.get_logger()
        for event in out.events:
            if event.level == "error":
                logger.error(event.message)
            else:
                logger.warning(event.message)

    def _publish_debug(self, debug: FilterDebug) -> None:
        """The step's quantities on ``~/debug/``: the twist DOFs as a TwistStamped, the gripper's
        as a Float64 (a whole-action step on both)."""
        quantities = debug.quantities()
        if debug.labels[:TWIST_DOF] == TWIST_LABELS:
            pubs = self._debug_topics["twist"]
            frame = self._session.frame_id
            for name, values in quantities.items():
                twist = StampedTwist(debug.stamp_ns, frame, values[:TWIST_DOF])
                pubs[name].publish(self._build.twist_stamped(twist))
        if debug.labels[-1] == GRIPPER_LABELS[0]:
            pubs = self._debug_topics["gripper"]
            for name, values in quantities.items():
                pubs[name].publish(self._build.float64(float(values[-1])))

    def _publish_zero(self, now_ns: int) -> None:
        frame = self._session.frame_id
        if frame:  # MoveIt Servo refuses an empty frame anyway
            zero = StampedTwist(now_ns, frame, np.zeros(TWIST_DOF))
            self._twist_pub.publish(self._build.twist_stamped(zero, out=self._twist_msg))


def main(args: list[str] | None = None) -> int:
    """Console script: spin the node until shutdown; status 1 when its start-up is refused."""
    return spin_node(WEFilterNode, name=NODE_NAME, refused=(WEFilterError,), args=args)


if __name__ == "__main__":
    raise SystemExit(main())
