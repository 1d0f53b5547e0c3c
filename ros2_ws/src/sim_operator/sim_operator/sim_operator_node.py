"""``sim_operator_node``: the simulated operator as a ROS 2 node (I/O only; the logic is
:mod:`sim_operator.session`'s, the conversions :mod:`sim_operator.messages`').

It stands where the hand tracker stands (node ``sim_operator``; the pipeline's namespace
``/teleop``) and publishes what the hand tracker would (topic names from
:mod:`we_common.interfaces`, the tracker's types and QoS):

* out, at ``rate_hz``: ``hand_tracked`` (std_msgs/Bool) every tick; ``human_twist``
  (geometry_msgs/TwistStamped, u_H in ``panda_link0``, stamped now) and ``human_gripper``
  (std_msgs/Float64, m/s) while the operator steers, plus one zero when it stops;
* in (sensor-data QoS): ``ee_pose`` and ``object_pose`` (geometry_msgs/PoseStamped,
  ``panda_link0``), ``gripper_opening`` (std_msgs/Float64, m), from sim_robot; ``task_status``
  (std_msgs/String, JSON) with the default reliable QoS: its ``done`` ends the episode;
* service ``~/reset`` (std_srvs/Trigger): the operator of the next episode (episode k of base
  seed ``seed``: ``we_common.episode_seeds(seed, k)``'s stream, the offline evaluation's).
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import Bool, Float64, String
from std_srvs.srv import Trigger
from we_common.interfaces import (
    EE_POSE,
    GRIPPER_OPENING,
    HAND_TRACKED,
    HUMAN_GRIPPER,
    HUMAN_TWIST,
    OBJECT_POSE,
    TASK_STATUS,
)
from we_common.node_main import spin_node
from we_common.parameters import declare_parameters

from sim_operator.errors import SimOperatorError
from sim_operator.messages import opening_from_msg, output_messages, pose_from_msg, status_from_msg
from sim_operator.parameters import PARAMETERS, settings_from_parameters
from sim_operator.session import OperatorSession, Verdict

__all__ = ["SimOperatorNode", "main"]

_QOS_DEPTH = 10  # the hand tracker's
_LOG_THROTTLE_S = 1.0


class SimOperatorNode(Node):
    """Publishes the simulated operator's u_H from what it sees of the arm and the object."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("sim_operator", **kwargs)
        try:
            config = settings_from_parameters(declare_parameters(self, PARAMETERS))
            self.session = OperatorSession(config)
        except SimOperatorError as err:
            self.get_logger().error(f"sim_operator cannot start: {err}")
            self.destroy_node()
            raise
        self._episode = 0
        self._twist_pub = self.create_publisher(TwistStamped, HUMAN_TWIST, _QOS_DEPTH)
        self._gripper_pub = self.create_publisher(Float64, HUMAN_GRIPPER, _QOS_DEPTH)
        self._tracked_pub = self.create_publisher(Bool, HAND_TRACKED, _QOS_DEPTH)
        self._reset_srv = self.create_service(Trigger, "~/reset", self._on_reset)
        self._timer = self.create_timer(1.0 / config.rate_hz, self._on_tick)
        self.get_logger().info(
            f"sim_operator: profile {config.profile}, seed {config.seed}, "
            f"{'adaptive' if config.adaptive else 'not adaptive'}, {config.rate_hz:g} Hz"
        )
        sensor = qos_profile_sensor_data
        self.create_subscription(PoseStamped, EE_POSE, self._on_ee_pose, sensor)
        self.create_subscription(PoseStamped, OBJECT_POSE, self._on_object_pose, sensor)
        self.create_subscription(Float64, GRIPPER_OPENING, self._on_opening, sensor)
        self.create_subscription(String, TASK_STATUS, self._on_status, _QOS_DEPTH)

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _refused(self, topic: str, verdict: Verdict) -> None:
        if not verdict.accepted:
            self.get_logger().warning(
                f"refused {topic}: {verdict.reason}", throttle_duration_sec=_LOG_THROTTLE_S
            )

    def _on_ee_pose(self, msg: PoseStamped) -> None:
        self._refused(EE_POSE, self.session.on_ee_pose(*pose_from_msg(msg), self._now_ns()))

    def _on_object_pose(self, msg: PoseStamped) -> None:
        verdict = self.session.on_object_pose(*pose_from_msg(msg), self._now_ns())
        self._refused(OBJECT_POSE, verdict)

    def _on_opening(self, msg: Float64) -> None:
        verdict = self.session.on_gripper_opening(opening_from_msg(msg), self._now_ns())
        self._refused(GRIPPER_OPENING, verdict)

    def _on_status(self, msg: String) -> None:
        self._refused(
            TASK_STATUS, self.session.on_task_status(status_from_msg(msg), self._now_ns())
        )

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._episode += 1
        message = self.session.reset(self.session.config.seed, self._episode)
        response.success = True
        response.message = f"episode {self._episode}: {message}"
        self.get_logger().info(response.message)
        return response

    def _on_tick(self) -> None:
        out = self.session.tick(self._now_ns())
        if out.notice:
            self.get_logger().info(out.notice)
        msgs = output_messages(out)
        if out.send_command:
            self._twist_pub.publish(msgs.twist)
            self._gripper_pub.publish(msgs.gripper)
        self._tracked_pub.publish(msgs.tracked)


def main(args: list[str] | None = None) -> int:
    """Console script: spin the node until shutdown; status 1 when its start-up is refused."""
    return spin_node(SimOperatorNode, name="sim_operator", refused=(SimOperatorError,), args=args)
