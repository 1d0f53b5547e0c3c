"""ROS 2 node `hand_tracker`: camera frames in, the operator's twist and gripper command out.

Thin layer over `hand_tracker.session`: declares `hand_tracker.parameters.PARAMETERS` (read once,
read-only), converts messages with `hand_tracker.messages` and publishes what the session
returns. Input is either the image topic `hand_camera/image_raw` (sensor_msgs/Image bgr8, rgb8
or mono8; optionally the aligned depth `hand_camera/depth/image_raw`, 16UC1 or 32FC1) or, with
the `source` parameter, an OpenCV source (device index, video file or folder of images) polled
at `source_fps`.
Publishes `hand_tracked` every frame; `human_twist` and `human_gripper` only while a hand is
tracked, plus one zero when tracking is lost (`hand_tracker.presence`); `hand_pose` while a hand
is seen and, when `publish_image` is true and someone subscribes to it, `hand_image` (names
from `we_common.interfaces`).
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image
from std_msgs.msg import Bool, Float64
from we_common.interfaces import HAND_IMAGE, HAND_POSE, HAND_TRACKED, HUMAN_GRIPPER, HUMAN_TWIST
from we_common.node_main import spin_node
from we_common.parameters import declare_parameters, descriptor

from .detector import LandmarkDetector
from .errors import HandTrackerError
from .messages import CAMERA_DEPTH, CAMERA_IMAGE, image_data, output_messages, stamp_ns
from .parameters import DYNAMICALLY_TYPED, PARAMETERS, settings_from_parameters
from .session import FrameOutput, HandTrackerSession
from .source import open_source

__all__ = ["HandTrackerNode", "main"]


class HandTrackerNode(Node):
    """The `hand_tracker` node. `detector` replaces MediaPipe (tests); other keywords go to Node."""

    def __init__(self, *, detector: LandmarkDetector | None = None, **kwargs: Any) -> None:
        super().__init__("hand_tracker", **kwargs)
        self._source = None
        try:
            settings = settings_from_parameters(self._declare_parameters())
            self.session = HandTrackerSession(settings.tracker(detector), settings.session)
            inputs = settings.input
            self._source = (
                open_source(inputs.source, loop=inputs.source_loop) if inputs.source else None
            )
        except HandTrackerError as err:
            self.get_logger().error(f"hand_tracker cannot start: {err}")
            self.destroy_node()
            raise
        self._zero_stamp_warned = False

        self._twist_pub = self.create_publisher(TwistStamped, HUMAN_TWIST, 10)
        self._gripper_pub = self.create_publisher(Float64, HUMAN_GRIPPER, 10)
        self._pose_pub = self.create_publisher(PoseStamped, HAND_POSE, 10)
        self._tracked_pub = self.create_publisher(Bool, HAND_TRACKED, 10)
        self._image_pub = (
            self.create_publisher(Image, HAND_IMAGE, qos_profile_sensor_data)
            if settings.session.publish_image
            else None
        )
        if self._source is not None:
            self.get_logger().info(f"reading frames from {self._source.description}")
            self._timer = self.create_timer(1.0 / inputs.source_fps, self._on_timer)
        else:
            if inputs.use_depth:
                self.create_subscription(
                    Image, CAMERA_DEPTH, self._on_depth, qos_profile_sensor_data
                )
            self.create_subscription(Image, CAMERA_IMAGE, self._on_image, qos_profile_sensor_data)

    def _declare_parameters(self) -> dict[str, Any]:
        static = [spec for spec in PARAMETERS if spec.name not in DYNAMICALLY_TYPED]
        values = declare_parameters(self, static)
        for spec in PARAMETERS:
            if spec.name in DYNAMICALLY_TYPED:
                dynamic = descriptor(spec)
                dynamic.dynamic_typing = True
                values[spec.name] = self.declare_parameter(spec.name, spec.default, dynamic).value
        return values

    def _on_image(self, msg: Image) -> None:
        stamp = stamp_ns(msg.header.stamp)
        if stamp == 0:
            stamp = self.get_clock().now().nanoseconds
            if not self._zero_stamp_warned:
                self.get_logger().warning("image stamps are zero: using the node's clock instead")
                self._zero_stamp_warned = True
        self._publish(
            self.session.on_image(
                image_data(msg), stamp, msg.header.frame_id, self._image_subscribed()
            )
        )

    def _on_depth(self, msg: Image) -> None:
        refusal = self.session.on_depth(image_data(msg), stamp_ns(msg.header.stamp))
        if refusal is not None:
            self.get_logger().warning(refusal, throttle_duration_sec=1.0)

    def _on_timer(self) -> None:
        assert self._source is not None
        try:
            frame = self._source.read()
        except HandTrackerError as err:
            self.get_logger().warning(f"frame source failed: {err}", throttle_duration_sec=1.0)
            frame = None
        stamp = self.get_clock().now().nanoseconds
        if frame is None:
            self.get_logger().info(f"{self._source.description} ended: tracking ends, stopping")
            self._timer.cancel()
            self._publish(self.session.zero_output(stamp))
            return
        self._publish(self.session.on_frame(frame, stamp, image_wanted=self._image_subscribed()))

    def _image_subscribed(self) -> bool:
        return self._image_pub is not None and self._image_pub.get_subscription_count() > 0

    def _publish(self, out: FrameOutput) -> None:
        if out.refusal is not None:
            self.get_logger().warning(out.refusal, throttle_duration_sec=1.0)
        stamp = out.stamp_ns if out.stamp_ns > 0 else self.get_clock().now().nanoseconds
        msgs = output_messages(out, stamp)
        if out.send_command:
            self._twist_pub.publish(msgs.twist)
            self._gripper_pub.publish(msgs.gripper)
        self._tracked_pub.publish(msgs.tracked)
        if msgs.pose is not None:
            self._pose_pub.publish(msgs.pose)
        if self._image_pub is not None and msgs.image is not None:
            self._image_pub.publish(msgs.image)

    def destroy_node(self) -> None:
        source = getattr(self, "_source", None)
        if source is not None:
            source.close()
        session = getattr(self, "session", None)
        close = getattr(session.tracker.detector, "close", None) if session else None
        if callable(close):
            close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Console script: spin the node until shutdown; status 1 when its start-up is refused."""
    return spin_node(HandTrackerNode, name="hand_tracker", refused=(HandTrackerError,), args=args)
