"""The simulator's plain data as Jazzy messages, and its commands from messages: the one
conversion of the node and the evaluation's bags.

Plain data to messages. :class:`MessageBuilder` builds the node's outputs (:data:`OUTPUT_TYPES`,
topics of :mod:`we_common.interfaces`) from the session's plain data, with the message classes of
either provider:

* :meth:`MessageBuilder.for_rclpy`: rclpy's generated classes (``sim_robot_node``);
* :meth:`MessageBuilder.for_typestore`: a rosbags typestore's (the evaluation's bags; the caller
  passes the typestore, sim_robot does not depend on rosbags).

The outputs: ``/joint_states`` (no frame), ``ee_pose`` (:data:`~we_common.interfaces.BASE_FRAME`),
``object_pose`` (the object's base pose, the same frame),
``gripper_opening`` (m), ``task_status`` (a JSON object, :func:`task_status_json`),
``camera/image_raw`` (rgb8, :data:`~we_common.interfaces.SIM_CAMERA_FRAME`) and ``/clock``.
Stamps are integer nanoseconds (the session's clock, or the node's). Both providers construct
messages from keyword arguments (rosbags needs every field); they differ in the representation of
a ``float64[]`` field (rclpy: ``array.array('d')``, rosbags: a numpy array) and of a ``uint8[]``
one (rclpy: ``array.array('B')``, rosbags: a numpy array).

Messages to plain data. ``filtered_twist`` and ``filtered_gripper`` as the plain values
:meth:`sim_robot.session.SimSession.on_twist` and ``on_gripper`` take (:func:`twist_from_msg`,
:func:`gripper_from_msg`); any object shaped like the Jazzy message will do. No check happens
here, the session judges them.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from we_common.interfaces import (
    BASE_FRAME,
    CAMERA_IMAGE,
    CLOCK,
    EE_POSE,
    GRIPPER_OPENING,
    JOINT_STATES,
    OBJECT_POSE,
    SIM_CAMERA_FRAME,
    TASK_STATUS,
)
from we_common.message_source import MessageSource

from sim_robot.errors import SimRobotError

if TYPE_CHECKING:  # reading only touches the fields; the builder takes classes from its provider
    from geometry_msgs.msg import TwistStamped
    from std_msgs.msg import Float64

    from sim_robot.monitor import TaskStatus

__all__ = [
    "CLOCK_TYPE",
    "FLOAT64",
    "IMAGE",
    "JOINT_STATE",
    "OUTPUT_TYPES",
    "POSE_STAMPED",
    "STRING",
    "MessageBuilder",
    "gripper_from_msg",
    "task_status_json",
    "twist_from_msg",
]

JOINT_STATE = "sensor_msgs/msg/JointState"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
FLOAT64 = "std_msgs/msg/Float64"
STRING = "std_msgs/msg/String"
IMAGE = "sensor_msgs/msg/Image"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"

OUTPUT_TYPES: dict[str, str] = {
    JOINT_STATES: JOINT_STATE,
    EE_POSE: POSE_STAMPED,
    OBJECT_POSE: POSE_STAMPED,
    GRIPPER_OPENING: FLOAT64,
    TASK_STATUS: STRING,
    CAMERA_IMAGE: IMAGE,
    CLOCK: CLOCK_TYPE,
}
"""The node's outputs: topic (node-relative, ``/joint_states`` and ``/clock`` global) to Jazzy
message type (``/clock`` only with ``publish_clock``)."""

_NS_PER_S = 1_000_000_000

Vector3 = tuple[float, float, float]


# ---------------------------------------------------------------------- messages to plain data


def twist_from_msg(msg: TwistStamped) -> tuple[str, Vector3, Vector3]:
    """``filtered_twist`` as ``(frame_id, linear (m/s), angular (rad/s))``."""
    linear, angular = msg.twist.linear, msg.twist.angular
    return (
        msg.header.frame_id,
        (linear.x, linear.y, linear.z),
        (angular.x, angular.y, angular.z),
    )


def gripper_from_msg(msg: Float64) -> float:
    """``filtered_gripper`` as the opening velocity (m/s, positive opens)."""
    return msg.data


# ---------------------------------------------------------------------- plain data to messages


def task_status_json(status: TaskStatus, episode: int, seed: int) -> str:
    """The node's ``task_status`` document: the status's JSON object (keys sorted) with
    ``episode`` and ``seed``."""
    document = {**status.to_dict(), "episode": int(episode), "seed": int(seed)}
    return json.dumps(document, sort_keys=True)


class MessageBuilder(MessageSource):
    """Builds the node's Jazzy messages; ``get_type("sensor_msgs/msg/Image")`` returns a class.

    ``float_array`` turns a sequence of floats into a ``float64[]`` field value, ``byte_array`` a
    1-D uint8 array into a ``uint8[]`` field value. :meth:`for_rclpy` and :meth:`for_typestore`
    give both.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        t = self.message_class
        self._point = t("geometry_msgs/msg/Point")
        self._quaternion = t("geometry_msgs/msg/Quaternion")
        self._pose = t("geometry_msgs/msg/Pose")
        self._pose_stamped = t(POSE_STAMPED)
        self._joint_state = t(JOINT_STATE)
        self._float64 = t(FLOAT64)
        self._string = t(STRING)
        self._image = t(IMAGE)
        self._clock = t(CLOCK_TYPE)

    def joint_state(
        self,
        names: Sequence[str],
        positions: npt.ArrayLike,
        velocities: npt.ArrayLike,
        stamp_ns: int,
    ) -> Any:
        """``/joint_states``: the 7 arm and 2 finger joints (rad, rad/s; m, m/s), no frame, no
        efforts."""
        return self._joint_state(
            header=self.header(stamp_ns, ""),
            name=list(names),
            position=self._float_array(np.asarray(positions, dtype=np.float64).tolist()),
            velocity=self._float_array(np.asarray(velocities, dtype=np.float64).tolist()),
            effort=self._float_array([]),
        )

    def ee_pose(self, position: npt.ArrayLike, orientation: npt.ArrayLike, stamp_ns: int) -> Any:
        """``ee_pose``: the tool centre point (m, quaternion x, y, z, w) in the base frame."""
        return self._pose_in_base(position, orientation, stamp_ns)

    def object_pose(
        self, position: npt.ArrayLike, orientation: npt.ArrayLike, stamp_ns: int
    ) -> Any:
        """``object_pose``: the object's base (centre of mass, m; quaternion x, y, z, w) in the
        base frame, as PyBullet reports it (what the simulated operator sees of the object)."""
        return self._pose_in_base(position, orientation, stamp_ns)

    def _pose_in_base(
        self, position: npt.ArrayLike, orientation: npt.ArrayLike, stamp_ns: int
    ) -> Any:
        x, y, z = (float(v) for v in np.asarray(position).reshape(3))
        qx, qy, qz, qw = (float(v) for v in np.asarray(orientation).reshape(4))
        return self._pose_stamped(
            header=self.header(stamp_ns, BASE_FRAME),
            pose=self._pose(
                position=self._point(x=x, y=y, z=z),
                orientation=self._quaternion(x=qx, y=qy, z=qz, w=qw),
            ),
        )

    def gripper_opening(self, opening: float) -> Any:
        """``gripper_opening``: the distance between the fingers (m)."""
        return self._float64(data=float(opening))

    def task_status(self, document: str) -> Any:
        """``task_status``: a JSON object (the node's is :func:`task_status_json`)."""
        return self._string(data=str(document))

    def camera_image(self, image: npt.NDArray[np.uint8], stamp_ns: int) -> Any:
        """``camera/image_raw``: an (height, width, 3) uint8 RGB image as rgb8."""
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise SimRobotError(
                f"camera image must be (height, width, 3) uint8, got {image.shape} {image.dtype}"
            )
        height, width, _ = image.shape
        return self._image(
            header=self.header(stamp_ns, SIM_CAMERA_FRAME),
            height=height,
            width=width,
            encoding="rgb8",
            is_bigendian=0,
            step=width * 3,
            data=self._byte_array(np.ascontiguousarray(image).reshape(-1)),
        )

    def clock(self, stamp_ns: int) -> Any:
        """``/clock`` at ``stamp_ns``."""
        return self._clock(clock=self.time(stamp_ns))
