"""``robot_policy_node``: the autonomous planner as a ROS 2 node (I/O only; logic in ``session``).

Topics (node-relative; the launch file uses namespace ``/teleop``):

* in: ``ee_pose`` (geometry_msgs/PoseStamped, frame ``panda_link0``) and ``gripper_opening``
  (std_msgs/Float64, m), sensor-data QoS;
* out: ``robot_twist`` (geometry_msgs/TwistStamped, frame ``panda_link0``, stamped now) and
  ``robot_gripper`` (std_msgs/Float64, m/s) at ``rate_hz``: nothing before the first pose and
  opening, zero while they are stale;
* service ``~/reset`` (std_srvs/Trigger): restart the task with the next seed's goal noise.
"""

from __future__ import annotations

from geometry_msgs.msg import PoseStamped, TwistStamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import Float64
from std_srvs.srv import Trigger
from we_common.node_main import spin_node

from robot_policy.errors import PolicyError
from robot_policy.parameters import PARAMETERS, PolicyParameter, settings_from_parameters
from robot_policy.planner import Planner
from robot_policy.session import BASE_FRAME, PolicySession

__all__ = ["RobotPolicyNode", "main"]

_QOS_DEPTH = 10
_LOG_THROTTLE_S = 1.0


def _descriptor(spec: PolicyParameter) -> ParameterDescriptor:
    default = spec.default
    if isinstance(default, list):
        kind = ParameterType.PARAMETER_DOUBLE_ARRAY
    elif isinstance(default, int):
        kind = ParameterType.PARAMETER_INTEGER
    else:
        kind = ParameterType.PARAMETER_DOUBLE
    descriptor = ParameterDescriptor(
        name=spec.name, type=kind, description=spec.description, read_only=True
    )
    if spec.bounds is not None:
        low, high = spec.bounds
        descriptor.additional_constraints = f"in [{low}, {high}]"
        if kind == ParameterType.PARAMETER_INTEGER:
            descriptor.integer_range = [
                IntegerRange(from_value=int(low), to_value=int(high), step=1)
            ]
        else:
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)
            ]
    return descriptor


class RobotPolicyNode(Node):
    """Publishes the planner's action u_R from the arm's measured state."""

    def __init__(self, **kwargs) -> None:
        super().__init__("robot_policy", **kwargs)
        values = {}
        for spec in PARAMETERS:
            self.declare_parameter(spec.name, spec.default, _descriptor(spec))
            values[spec.name] = self.get_parameter(spec.name).value
        settings = settings_from_parameters(values)
        self._episode = 0
        self._session = PolicySession(Planner(settings.planner), settings.session)
        self._twist_pub = self.create_publisher(TwistStamped, "robot_twist", _QOS_DEPTH)
        self._gripper_pub = self.create_publisher(Float64, "robot_gripper", _QOS_DEPTH)
        self._reset_srv = self.create_service(Trigger, "~/reset", self._on_reset)
        self._timer = self.create_timer(1.0 / settings.rate_hz, self._on_tick)
        self.create_subscription(PoseStamped, "ee_pose", self._on_pose, qos_profile_sensor_data)
        self.create_subscription(
            Float64, "gripper_opening", self._on_opening, qos_profile_sensor_data
        )
        self.get_logger().info(
            f"robot_policy: {settings.rate_hz:g} Hz, goal noise +-{settings.planner.goal_noise:g} m"
        )

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _on_pose(self, msg: PoseStamped) -> None:
        p, q = msg.pose.position, msg.pose.orientation
        verdict = self._session.on_pose(
            msg.header.frame_id, (p.x, p.y, p.z), (q.x, q.y, q.z, q.w), self._now_ns()
        )
        if not verdict.accepted:
            self.get_logger().warning(
                f"refused ee_pose: {verdict.reason}", throttle_duration_sec=_LOG_THROTTLE_S
            )

    def _on_opening(self, msg: Float64) -> None:
        verdict = self._session.on_opening(msg.data, self._now_ns())
        if not verdict.accepted:
            self.get_logger().warning(
                f"refused gripper_opening: {verdict.reason}", throttle_duration_sec=_LOG_THROTTLE_S
            )

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._episode += 1
        seed = self._session.planner.config.seed + self._episode
        self._session.reset(seed)
        response.success = True
        response.message = f"planner restarted for episode {self._episode} (seed {seed})"
        return response

    def _on_tick(self) -> None:
        now = self.get_clock().now()
        try:
            tick = self._session.tick(now.nanoseconds)
        except PolicyError as err:
            self.get_logger().error(
                f"planner step failed, publishing zero: {err}", throttle_duration_sec=1.0
            )
            action = (0.0,) * 7
        else:
            if tick is None:
                return
            if tick.stale:
                self.get_logger().warning(
                    "ee_pose or gripper_opening is stale, publishing zero",
                    throttle_duration_sec=_LOG_THROTTLE_S,
                )
            action = tuple(float(a) for a in tick.action)
        msg = TwistStamped()
        msg.header.stamp = now.to_msg()
        msg.header.frame_id = BASE_FRAME
        msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z = action[:3]
        msg.twist.angular.x, msg.twist.angular.y, msg.twist.angular.z = action[3:6]
        self._twist_pub.publish(msg)
        self._gripper_pub.publish(Float64(data=action[6]))


def main(args: list[str] | None = None) -> int:
    """Console script: spin the node until shutdown; status 1 when its start-up is refused."""
    return spin_node(RobotPolicyNode, name="robot_policy", refused=(PolicyError,), args=args)
