"""``sim_robot_node``: the PyBullet Panda as a ROS 2 node (I/O only; logic in ``session``,
messages in ``messages``).

Topics (names from :mod:`we_common.interfaces`, node-relative unless global; the launch file
uses namespace ``/teleop``):

* in: ``filtered_twist`` (geometry_msgs/TwistStamped, frame ``panda_link0``) and
  ``filtered_gripper`` (std_msgs/Float64, m/s), sensor-data QoS;
* out: ``/joint_states`` (sensor_msgs/JointState), ``ee_pose`` and ``object_pose``
  (geometry_msgs/PoseStamped, the tool centre point and the object's base),
  ``gripper_opening`` (std_msgs/Float64, m), ``task_status`` (std_msgs/String, JSON object),
  ``camera/image_raw`` (sensor_msgs/Image, rgb8, frame ``sim_camera_optical_frame``, at
  ``camera_rate_hz``) and ``/clock`` (rosgraph_msgs/Clock) with ``publish_clock:=true``;
* service ``~/reset`` (std_srvs/Trigger): a new episode with the next seed.

Seeds: episode k (after k resets) of base seed ``seed`` takes the scene seed
``we_common.episode_seeds(seed, k).scene``, the one the offline evaluation's episode k of
``--seed seed`` takes; ``task_status`` names the base seed and k (``seed``, ``episode``), the
evaluation's ``(seed, index)``.

A wall-clock timer advances the simulation one control tick per ``1 / (control_rate_hz x
real_time_factor)`` s and publishes the state after each tick. Ticks that a slow one delayed (a
camera render takes longer than a control period) run on the next call
(:class:`sim_robot.pacing.TickPacer`), so simulated time keeps up with the wall clock.
"""

from __future__ import annotations

import time
from dataclasses import replace

from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Float64, String
from std_srvs.srv import Trigger
from we_common.episode_seeds import episode_seeds
from we_common.interfaces import (
    CAMERA_IMAGE,
    CLOCK,
    EE_POSE,
    FILTERED_GRIPPER,
    FILTERED_TWIST,
    GRIPPER_OPENING,
    JOINT_STATES,
    OBJECT_POSE,
    TASK_STATUS,
)
from we_common.node_main import spin_node
from we_common.parameters import declare_parameters

from sim_robot import messages
from sim_robot.errors import SimRobotError
from sim_robot.pacing import TickPacer
from sim_robot.parameters import PARAMETERS, settings_from_parameters
from sim_robot.session import SimSession, SimTick
from sim_robot.sim import PandaSim

__all__ = ["SimRobotNode", "main"]

_QOS_DEPTH = 10
_LOG_THROTTLE_S = 1.0


class SimRobotNode(Node):
    """Publishes the simulated arm's state and executes the filtered commands."""

    def __init__(self, **kwargs) -> None:
        super().__init__("sim_robot", **kwargs)
        settings = settings_from_parameters(declare_parameters(self, PARAMETERS))
        self._publish_clock = settings.publish_clock
        self._seed = settings.sim.seed  # the run's base seed
        self._sim = PandaSim(replace(settings.sim, seed=episode_seeds(self._seed, 0).scene))
        self._session = SimSession(self._sim, settings.session)
        self._build = messages.MessageBuilder.for_rclpy()

        self._joint_pub = self.create_publisher(JointState, JOINT_STATES, _QOS_DEPTH)
        self._pose_pub = self.create_publisher(PoseStamped, EE_POSE, _QOS_DEPTH)
        self._object_pub = self.create_publisher(PoseStamped, OBJECT_POSE, _QOS_DEPTH)
        self._opening_pub = self.create_publisher(Float64, GRIPPER_OPENING, _QOS_DEPTH)
        self._status_pub = self.create_publisher(String, TASK_STATUS, _QOS_DEPTH)
        # Reliable: it matches both reliable and best-effort subscribers.
        self._image_pub = self.create_publisher(Image, CAMERA_IMAGE, 2)
        self._clock_pub = (
            self.create_publisher(Clock, CLOCK, _QOS_DEPTH) if self._publish_clock else None
        )
        self._reset_srv = self.create_service(Trigger, "~/reset", self._on_reset)
        period = settings.sim.control_period / settings.real_time_factor
        self._pacer = TickPacer(period)
        # The steady clock, not the node's: with use_sim_time the ROS clock would wait for the
        # /clock that only these ticks publish (and a jump of n periods fires a timer once).
        self._timer = self.create_timer(
            period, self._on_tick, clock=RosClock(clock_type=ClockType.STEADY_TIME)
        )
        self.create_subscription(
            TwistStamped, FILTERED_TWIST, self._on_twist, qos_profile_sensor_data
        )
        self.create_subscription(
            Float64, FILTERED_GRIPPER, self._on_gripper, qos_profile_sensor_data
        )
        self.get_logger().info(
            f"sim_robot: Panda in PyBullet ({'GUI' if settings.sim.gui else 'DIRECT'}), "
            f"{settings.sim.control_hz:g} Hz control, "
            f"real-time factor {settings.real_time_factor:g}"
        )

    # -- inputs ------------------------------------------------------------------------------------

    def _on_twist(self, msg: TwistStamped) -> None:
        verdict = self._session.on_twist(*messages.twist_from_msg(msg))
        if not verdict.accepted:
            self.get_logger().warning(
                f"refused filtered_twist, commanding zero: {verdict.reason}",
                throttle_duration_sec=_LOG_THROTTLE_S,
            )
        elif verdict.clamped:
            self.get_logger().info(
                "filtered_twist beyond the speed limits, clamped to them",
                throttle_duration_sec=_LOG_THROTTLE_S,
            )

    def _on_gripper(self, msg: Float64) -> None:
        # Its own log calls, not a helper shared with _on_twist: rclpy throttles per call site,
        # so a refused twist must not hide a refused gripper command for a second.
        verdict = self._session.on_gripper(messages.gripper_from_msg(msg))
        if not verdict.accepted:
            self.get_logger().warning(
                f"refused filtered_gripper, commanding zero: {verdict.reason}",
                throttle_duration_sec=_LOG_THROTTLE_S,
            )
        elif verdict.clamped:
            self.get_logger().info(
                "filtered_gripper beyond the speed limit, clamped to it",
                throttle_duration_sec=_LOG_THROTTLE_S,
            )

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        try:
            scene = episode_seeds(self._seed, self._session.episode + 1).scene
            response.message = self._session.reset(scene)
            response.success = True
        except SimRobotError as err:
            response.success = False
            response.message = f"reset failed: {err}"
            self.get_logger().error(response.message)
        return response

    # -- outputs -----------------------------------------------------------------------------------

    def _on_tick(self) -> None:
        dropped = self._pacer.dropped
        for _ in range(self._pacer.due(time.monotonic())):
            try:
                tick = self._session.tick()
            except SimRobotError as err:
                self.get_logger().error(f"simulation tick failed: {err}", throttle_duration_sec=1.0)
                return
            self._publish(tick)
        if self._pacer.dropped > dropped:
            self.get_logger().warning(
                f"simulation fell {self._pacer.dropped - dropped} ticks behind the wall clock: "
                "skipped them",
                throttle_duration_sec=_LOG_THROTTLE_S,
            )

    def _publish(self, tick: SimTick) -> None:
        if self._clock_pub is not None:
            stamp_ns = tick.stamp_ns
            self._clock_pub.publish(self._build.clock(stamp_ns))
        else:
            stamp_ns = self.get_clock().now().nanoseconds
        obs = tick.observation
        build = self._build
        self._joint_pub.publish(
            build.joint_state(obs.joint_names, obs.joint_positions, obs.joint_velocities, stamp_ns)
        )
        self._pose_pub.publish(build.ee_pose(obs.ee_position, obs.ee_orientation, stamp_ns))
        self._object_pub.publish(
            build.object_pose(obs.object_position, obs.object_orientation, stamp_ns)
        )
        self._opening_pub.publish(build.gripper_opening(obs.gripper_opening))
        status = messages.task_status_json(tick.status, self._session.episode, self._seed)
        self._status_pub.publish(build.task_status(status))
        if tick.image is not None:
            self._image_pub.publish(build.camera_image(tick.image, stamp_ns))

    def destroy_node(self) -> None:
        self._sim.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Console script: spin the node until shutdown; status 1 when its start-up is refused."""
    return spin_node(SimRobotNode, name="sim_robot", refused=(SimRobotError,), args=args)
