"""ROS 2 node `hand_tracker`: camera frames in, the operator's twist and gripper command out.

Thin layer over `hand_tracker.session`: declares the parameters (read once, read-only), converts
messages to plain data and publishes what the session returns. Input is either the image topic
`hand_camera/image_raw` (sensor_msgs/Image bgr8, rgb8 or mono8; optionally the aligned depth
`hand_camera/depth/image_raw`, 16UC1 or 32FC1) or, with the `source` parameter, an OpenCV
source (device index, video file or folder of images) polled at `source_fps`.
Publishes `human_twist`, `human_gripper`, `hand_pose`, `hand_tracked` and, when
`publish_image` is true, `hand_image`. Parameters: docs/hand_tracker.md.
"""

from __future__ import annotations

from typing import Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, TwistStamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image
from std_msgs.msg import Bool, Float64
from we_common.node_main import spin_node

from .detector import LandmarkDetector
from .errors import HandTrackerError
from .image import ImageData
from .session import FrameOutput, HandTrackerSession, SessionConfig, build_tracker
from .source import open_source

__all__ = ["HandTrackerNode", "main"]

_NS = 1_000_000_000


def _text(description: str) -> ParameterDescriptor:
    return ParameterDescriptor(description=description, read_only=True)


def _real(low: float, high: float, description: str) -> ParameterDescriptor:
    return ParameterDescriptor(
        description=description,
        read_only=True,
        floating_point_range=[FloatingPointRange(from_value=low, to_value=high, step=0.0)],
    )


def _int(low: int, high: int, description: str) -> ParameterDescriptor:
    return ParameterDescriptor(
        description=description,
        read_only=True,
        integer_range=[IntegerRange(from_value=low, to_value=high, step=1)],
    )


def _stamp_ns(stamp: Time) -> int:
    return int(stamp.sec) * _NS + int(stamp.nanosec)


def _time(stamp_ns: int) -> Time:
    return Time(sec=stamp_ns // _NS, nanosec=stamp_ns % _NS)


class HandTrackerNode(Node):
    """The `hand_tracker` node. `detector` replaces MediaPipe (tests); other keywords go to Node."""

    def __init__(self, *, detector: LandmarkDetector | None = None, **kwargs: Any) -> None:
        super().__init__("hand_tracker", **kwargs)
        self._source = None
        self._declare_parameters()
        params = {
            name: parameter.value for name, parameter in self.get_parameters_by_prefix("").items()
        }
        try:
            self.session = HandTrackerSession(
                build_tracker(params, detector),
                SessionConfig(
                    robot_frame=params["robot_frame"],
                    camera_frame=params["camera_frame"],
                    publish_image=params["publish_image"],
                    depth_scale=params["depth_scale"],
                    depth_max_age_s=params["depth_max_age_s"],
                ),
            )
            self._source = (
                open_source(params["source"], loop=params["source_loop"])
                if params["source"]
                else None
            )
        except HandTrackerError as err:
            self.get_logger().error(f"hand_tracker cannot start: {err}")
            self.destroy_node()
            raise
        self._zero_stamp_warned = False

        self._twist_pub = self.create_publisher(TwistStamped, "human_twist", 10)
        self._gripper_pub = self.create_publisher(Float64, "human_gripper", 10)
        self._pose_pub = self.create_publisher(PoseStamped, "hand_pose", 10)
        self._tracked_pub = self.create_publisher(Bool, "hand_tracked", 10)
        self._image_pub = (
            self.create_publisher(Image, "hand_image", qos_profile_sensor_data)
            if params["publish_image"]
            else None
        )
        if self._source is not None:
            self.get_logger().info(f"reading frames from {self._source.description}")
            self._timer = self.create_timer(1.0 / params["source_fps"], self._on_timer)
        else:
            if params["use_depth"]:
                self.create_subscription(
                    Image, "hand_camera/depth/image_raw", self._on_depth, qos_profile_sensor_data
                )
            self.create_subscription(
                Image, "hand_camera/image_raw", self._on_image, qos_profile_sensor_data
            )

    def _declare_parameters(self) -> None:
        # Names are literal so that tools can read them; defaults match the library defaults.
        # Dynamically typed: `-p source:=0` arrives as an integer, a path as a string.
        self.declare_parameter(
            "source",
            "",
            ParameterDescriptor(
                description="OpenCV source: device index, video file or image folder; '' = topic",
                read_only=True,
                dynamic_typing=True,
            ),
        )
        self.declare_parameter(
            "source_fps", 30.0, _real(1.0, 240.0, "rate at which the OpenCV source is read (Hz)")
        )
        self.declare_parameter(
            "source_loop", False, _text("restart a video file or image folder at its end")
        )
        self.declare_parameter("use_depth", False, _text("subscribe to the aligned depth image"))
        self.declare_parameter("robot_frame", "panda_link0", _text("frame id of human_twist"))
        self.declare_parameter(
            "camera_frame",
            "hand_camera_optical_frame",
            _text("frame id of hand_pose when the image has none (OpenCV sources)"),
        )
        self.declare_parameter("publish_image", False, _text("publish the annotated hand_image"))
        self.declare_parameter(
            "depth_scale", 0.001, _real(1e-6, 1.0, "metres per unit of a 16UC1 depth image")
        )
        self.declare_parameter(
            "depth_max_age_s", 0.05, _real(0.0, 1.0, "max stamp difference depth vs colour (s)")
        )
        self.declare_parameter("model_complexity", 1, _int(0, 1, "MediaPipe model: 0 lite, 1 full"))
        self.declare_parameter(
            "min_detection_confidence", 0.5, _real(0.0, 1.0, "MediaPipe palm detection threshold")
        )
        self.declare_parameter(
            "min_tracking_confidence", 0.5, _real(0.0, 1.0, "MediaPipe tracking threshold")
        )
        self.declare_parameter(
            "horizontal_fov_deg", 60.0, _real(10.0, 170.0, "camera horizontal field of view (deg)")
        )
        self.declare_parameter(
            "palm_size_m", 0.08, _real(0.03, 0.2, "operator's palm size (m) for depth from size")
        )
        self.declare_parameter(
            "aperture_closed_ratio", 0.5, _real(0.0, 3.0, "fingertip/palm ratio of aperture 0")
        )
        self.declare_parameter(
            "aperture_open_ratio", 1.2, _real(0.0, 3.0, "fingertip/palm ratio of aperture 1")
        )
        self.declare_parameter("min_cutoff", 1.5, _real(0.01, 30.0, "One Euro cutoff at rest (Hz)"))
        self.declare_parameter(
            "beta", 0.5, _real(0.0, 100.0, "One Euro speed coefficient (Hz per unit/s)")
        )
        self.declare_parameter(
            "d_cutoff", 1.0, _real(0.01, 30.0, "One Euro cutoff of the derivative estimate (Hz)")
        )
        self.declare_parameter(
            "axis_map", "-z,x,-y", _text("robot x,y,z as signed camera axes, e.g. '-z,x,-y'")
        )
        self.declare_parameter("linear_gain", 1.0, _real(0.0, 10.0, "robot m/s per hand m/s"))
        self.declare_parameter("angular_gain", 1.0, _real(0.0, 10.0, "robot rad/s per hand rad/s"))
        self.declare_parameter(
            "gripper_gain", 0.08, _real(0.0, 1.0, "gripper opening (m) per unit of aperture")
        )
        self.declare_parameter("dead_band_linear", 0.01, _real(0.0, 1.0, "linear dead band (m/s)"))
        self.declare_parameter(
            "dead_band_angular", 0.05, _real(0.0, 2.0, "angular dead band (rad/s)")
        )
        self.declare_parameter(
            "dead_band_gripper", 0.005, _real(0.0, 0.5, "gripper dead band (m/s)")
        )
        self.declare_parameter(
            "max_linear_speed", 0.25, _real(0.0, 2.0, "linear speed limit (m/s)")
        )
        self.declare_parameter(
            "max_angular_speed", 1.0, _real(0.0, 5.0, "angular speed limit (rad/s)")
        )
        self.declare_parameter(
            "max_gripper_speed", 0.1, _real(0.0, 1.0, "gripper speed limit (m/s)")
        )
        self.declare_parameter(
            "max_frame_gap_s", 0.5, _real(0.01, 10.0, "a longer gap re-anchors the clutch (s)")
        )
        self.declare_parameter(
            "max_hand_speed", 3.0, _real(0.1, 20.0, "faster palm motion is a glitch (m/s)")
        )
        self.declare_parameter(
            "engage_frames", 5, _int(1, 100, "frames with a hand before the clutch engages")
        )

    def _on_image(self, msg: Image) -> None:
        stamp_ns = _stamp_ns(msg.header.stamp)
        if stamp_ns == 0:
            stamp_ns = self.get_clock().now().nanoseconds
            if not self._zero_stamp_warned:
                self.get_logger().warning("image stamps are zero: using the node's clock instead")
                self._zero_stamp_warned = True
        self._publish(self.session.on_image(self._plain(msg), stamp_ns, msg.header.frame_id))

    def _on_depth(self, msg: Image) -> None:
        refusal = self.session.on_depth(self._plain(msg), _stamp_ns(msg.header.stamp))
        if refusal is not None:
            self.get_logger().warning(refusal, throttle_duration_sec=1.0)

    def _on_timer(self) -> None:
        assert self._source is not None
        try:
            frame = self._source.read()
        except HandTrackerError as err:
            self.get_logger().warning(f"frame source failed: {err}", throttle_duration_sec=1.0)
            frame = None
        stamp_ns = self.get_clock().now().nanoseconds
        if frame is None:
            self.get_logger().info(f"{self._source.description} ended: zero twist, stopping")
            self._timer.cancel()
            self._publish(self.session.zero_output(stamp_ns))
            return
        self._publish(self.session.on_frame(frame, stamp_ns))

    @staticmethod
    def _plain(msg: Image) -> ImageData:
        return ImageData(
            height=int(msg.height),
            width=int(msg.width),
            encoding=str(msg.encoding),
            step=int(msg.step),
            data=bytes(msg.data),
            is_bigendian=bool(msg.is_bigendian),
        )

    def _publish(self, out: FrameOutput) -> None:
        if out.refusal is not None:
            self.get_logger().warning(out.refusal, throttle_duration_sec=1.0)
        stamp = _time(out.stamp_ns if out.stamp_ns > 0 else self.get_clock().now().nanoseconds)
        twist = TwistStamped()
        twist.header.stamp = stamp
        twist.header.frame_id = out.twist_frame_id
        v = [float(x) for x in out.twist]
        twist.twist.linear.x, twist.twist.linear.y, twist.twist.linear.z = v[:3]
        twist.twist.angular.x, twist.twist.angular.y, twist.twist.angular.z = v[3:]
        self._twist_pub.publish(twist)
        self._gripper_pub.publish(Float64(data=float(out.gripper_velocity)))
        self._tracked_pub.publish(Bool(data=bool(out.tracked)))
        if out.position is not None and out.orientation is not None:
            pose = PoseStamped()
            pose.header.stamp = stamp
            pose.header.frame_id = out.pose_frame_id
            p, q = [float(x) for x in out.position], [float(x) for x in out.orientation]
            pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = p
            o = pose.pose.orientation
            o.x, o.y, o.z, o.w = q
            self._pose_pub.publish(pose)
        if self._image_pub is not None and out.annotated is not None:
            image = Image()
            image.header.stamp = stamp
            image.header.frame_id = out.pose_frame_id
            image.height, image.width = out.annotated.height, out.annotated.width
            image.encoding, image.step = out.annotated.encoding, out.annotated.step
            image.data = out.annotated.data
            self._image_pub.publish(image)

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
