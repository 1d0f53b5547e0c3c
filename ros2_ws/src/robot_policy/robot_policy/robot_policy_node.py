"""``robot_policy_node``: the autonomous planner as a ROS 2 node (I/O only).

The logic is ``session.PolicySession``'s, the message conversions are ``messages``', the topic
names and the frame ``we_common.interfaces``'. Topics (node-relative; the pipeline runs in
namespace ``/teleop``):

* in: ``ee_pose`` (geometry_msgs/PoseStamped, frame ``panda_link0``) and ``gripper_opening``
  (std_msgs/Float64, m), sensor-data QoS;
* out: ``robot_twist`` (geometry_msgs/TwistStamped, frame ``panda_link0``, stamped now) and
  ``robot_gripper`` (std_msgs/Float64, m/s) at ``rate_hz``: nothing before the first pose and
  opening, zero while they are stale;
* service ``~/reset`` (std_srvs/Trigger): restart the task with the next episode's goal noise
  (episode k of base seed ``seed``: ``we_common.episode_seeds(seed, k).planner``, the offline
  evaluation's).
"""

from __future__ import annotations

from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import Float64
from std_srvs.srv import Trigger
from we_common.episode_seeds import episode_seeds
from we_common.interfaces import EE_POSE, GRIPPER_OPENING, ROBOT_GRIPPER, ROBOT_TWIST
from we_common.node_main import spin_node
from we_common.parameters import declare_parameters

from robot_policy.errors import PolicyError
from robot_policy.messages import action_msgs, opening_from_msg, pose_from_msg
from robot_policy.parameters import PARAMETERS, settings_from_parameters
from robot_policy.planner import Planner
from robot_policy.session import PolicySession

__all__ = ["RobotPolicyNode", "main"]

_QOS_DEPTH = 10
_LOG_THROTTLE_S = 1.0
_ZERO_ACTION = (0.0,) * 7


class RobotPolicyNode(Node):
    """Publishes the planner's action u_R from the arm's measured state."""

    def __init__(self, **kwargs) -> None:
        super().__init__("robot_policy", **kwargs)
        settings = settings_from_parameters(declare_parameters(self, PARAMETERS))
        self._episode = 0
        self._session = PolicySession(Planner(settings.planner), settings.session)
        self._session.reset(episode_seeds(settings.planner.seed, 0).planner)
        self._twist_pub = self.create_publisher(TwistStamped, ROBOT_TWIST, _QOS_DEPTH)
        self._gripper_pub = self.create_publisher(Float64, ROBOT_GRIPPER, _QOS_DEPTH)
        self._reset_srv = self.create_service(Trigger, "~/reset", self._on_reset)
        self._timer = self.create_timer(1.0 / settings.rate_hz, self._on_tick)
        self.get_logger().info(
            f"robot_policy: {settings.rate_hz:g} Hz, goal noise +-{settings.planner.goal_noise:g} m"
        )
        self.create_subscription(PoseStamped, EE_POSE, self._on_pose, qos_profile_sensor_data)
        self.create_subscription(
            Float64, GRIPPER_OPENING, self._on_opening, qos_profile_sensor_data
        )

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _on_pose(self, msg: PoseStamped) -> None:
        verdict = self._session.on_pose(*pose_from_msg(msg), self._now_ns())
        if not verdict.accepted:
            self.get_logger().warning(
                f"refused {EE_POSE}: {verdict.reason}", throttle_duration_sec=_LOG_THROTTLE_S
            )

    def _on_opening(self, msg: Float64) -> None:
        verdict = self._session.on_opening(opening_from_msg(msg), self._now_ns())
        if not verdict.accepted:
            self.get_logger().warning(
                f"refused {GRIPPER_OPENING}: {verdict.reason}",
                throttle_duration_sec=_LOG_THROTTLE_S,
            )

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._episode += 1
        seed = episode_seeds(self._session.planner.config.seed, self._episode).planner
        self._session.reset(seed)
        response.success = True
        response.message = f"planner restarted for episode {self._episode} (seed {seed})"
        return response

    def _on_tick(self) -> None:
        now_ns = self._now_ns()
        try:
            tick = self._session.tick(now_ns)
            if tick is None:
                return
            twist, gripper = action_msgs(tick.action, now_ns)
        except PolicyError as err:
            self.get_logger().error(
                f"planner step failed, publishing zero: {err}",
                throttle_duration_sec=_LOG_THROTTLE_S,
            )
            twist, gripper = action_msgs(_ZERO_ACTION, now_ns)
        else:
            if tick.stale:
                self.get_logger().warning(
                    f"{EE_POSE} or {GRIPPER_OPENING} is stale, publishing zero",
                    throttle_duration_sec=_LOG_THROTTLE_S,
                )
        self._twist_pub.publish(twist)
        self._gripper_pub.publish(gripper)


def main(args: list[str] | None = None) -> int:
    """Console script: spin the node until shutdown; status 1 when its start-up is refused."""
    return spin_node(RobotPolicyNode, name="robot_policy", refused=(PolicyError,), args=args)
