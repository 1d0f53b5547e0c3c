"""The node's messages from plain data, and its commands from messages (no simulator, no DDS)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, TwistStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState
from sim_robot import Observation, SimRobotError, TaskStatus
from sim_robot.messages import (
    OUTPUT_TYPES,
    MessageBuilder,
    gripper_from_msg,
    task_status_json,
    twist_from_msg,
)
from std_msgs.msg import Float64, String
from we_common.interfaces import BASE_FRAME, SIM_CAMERA_FRAME

STAMP_NS = 12 * 10**9 + 345_678_901
NAMES = tuple(f"joint{i}" for i in range(9))
BUILD = MessageBuilder.for_rclpy()


@pytest.fixture
def obs() -> Observation:
    return Observation(
        sim_time=1.5,
        ee_position=np.array([0.3, -0.1, 0.45]),
        ee_orientation=np.array([1.0, 0.0, 0.0, 0.0]),
        ee_twist=np.zeros(6),
        gripper_opening=0.042,
        joint_names=NAMES,
        joint_positions=np.arange(9.0) / 10.0,
        joint_velocities=-np.arange(9.0) / 100.0,
        object_position=np.zeros(3),
        object_orientation=np.array([0.0, 0.0, 0.0, 1.0]),
        bin_position=np.zeros(3),
        bin_orientation=np.array([0.0, 0.0, 0.0, 1.0]),
    )


def test_time_splits_nanoseconds_into_seconds_and_nanoseconds():
    stamp = BUILD.time(STAMP_NS)
    assert (stamp.sec, stamp.nanosec) == (12, 345_678_901)


def test_clock_carries_the_stamp():
    assert BUILD.clock(STAMP_NS).clock == BUILD.time(STAMP_NS)


def test_joint_state_has_names_positions_and_velocities_without_a_frame(obs):
    msg = BUILD.joint_state(obs.joint_names, obs.joint_positions, obs.joint_velocities, STAMP_NS)
    assert msg.header.stamp == BUILD.time(STAMP_NS)
    assert msg.header.frame_id == ""
    assert tuple(msg.name) == NAMES
    assert list(msg.position) == pytest.approx(obs.joint_positions.tolist())
    assert list(msg.velocity) == pytest.approx(obs.joint_velocities.tolist())
    assert list(msg.effort) == []


def test_ee_pose_is_the_tool_pose_in_the_base_frame(obs):
    msg = BUILD.ee_pose(obs.ee_position, obs.ee_orientation, STAMP_NS)
    assert msg.header.frame_id == BASE_FRAME
    assert msg.header.stamp == BUILD.time(STAMP_NS)
    p, q = msg.pose.position, msg.pose.orientation
    assert (p.x, p.y, p.z) == (0.3, -0.1, 0.45)
    assert (q.x, q.y, q.z, q.w) == (1.0, 0.0, 0.0, 0.0)


def test_object_pose_is_the_objects_base_pose_in_the_base_frame():
    yawed = (0.0, 0.0, 0.2588190451, 0.9659258263)  # 30 degrees about z
    msg = BUILD.object_pose(np.array([0.55, -0.15, 0.1]), np.array(yawed), STAMP_NS)
    assert msg.header.frame_id == BASE_FRAME
    assert msg.header.stamp == BUILD.time(STAMP_NS)
    p, q = msg.pose.position, msg.pose.orientation
    assert (p.x, p.y, p.z) == (0.55, -0.15, 0.1)
    assert (q.x, q.y, q.z, q.w) == yawed


def test_gripper_opening_is_the_finger_distance(obs):
    assert BUILD.gripper_opening(obs.gripper_opening).data == 0.042


def test_task_status_is_the_status_json_with_episode_and_seed():
    status = TaskStatus(elapsed=2.5, grasped=True, tilt=0.1)
    document = json.loads(BUILD.task_status(task_status_json(status, episode=3, seed=7)).data)
    assert document == {**status.to_dict(), "episode": 3, "seed": 7}
    assert document["done"] is False


def test_camera_image_is_rgb8_in_the_sim_camera_frame():
    image = np.arange(4 * 5 * 3, dtype=np.uint8).reshape(4, 5, 3)
    msg = BUILD.camera_image(image, STAMP_NS)
    assert msg.header.frame_id == SIM_CAMERA_FRAME
    assert msg.header.stamp == BUILD.time(STAMP_NS)
    assert (msg.height, msg.width, msg.step, msg.is_bigendian) == (4, 5, 15, 0)
    assert msg.encoding == "rgb8"
    assert bytes(msg.data) == image.tobytes()


@pytest.mark.parametrize(
    "image",
    [np.zeros((4, 5), dtype=np.uint8), np.zeros((4, 5, 4), dtype=np.uint8), np.zeros((4, 5, 3))],
    ids=["grey", "rgba", "float"],
)
def test_camera_image_that_is_not_rgb8_is_refused(image):
    with pytest.raises(SimRobotError, match="uint8"):
        BUILD.camera_image(image, STAMP_NS)


def test_twist_command_is_frame_linear_and_angular():
    msg = TwistStamped()
    msg.header.frame_id = "world"
    msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z = 0.1, -0.2, 0.3
    msg.twist.angular.x, msg.twist.angular.y, msg.twist.angular.z = 0.4, 0.5, -0.6
    assert twist_from_msg(msg) == ("world", (0.1, -0.2, 0.3), (0.4, 0.5, -0.6))


def test_gripper_command_is_the_opening_velocity():
    assert gripper_from_msg(Float64(data=-0.03)) == -0.03


def test_camera_image_of_a_non_contiguous_view_carries_its_pixels_in_row_order():
    image = np.arange(4 * 6 * 3, dtype=np.uint8).reshape(4, 6, 3)[:, ::2]
    assert bytes(BUILD.camera_image(image, STAMP_NS).data) == np.ascontiguousarray(image).tobytes()


def test_rclpy_builder_builds_rclpy_messages_of_the_output_types():
    assert {topic: BUILD.message_class(kind) for topic, kind in OUTPUT_TYPES.items()} == {
        "/joint_states": JointState,
        "ee_pose": PoseStamped,
        "object_pose": PoseStamped,
        "gripper_opening": Float64,
        "task_status": String,
        "camera/image_raw": Image,
        "/clock": Clock,
    }
    assert isinstance(BUILD.time(STAMP_NS), Time)


def test_builder_fills_array_fields_with_the_providers_representation(obs):
    # Every class a dict of its fields: what a builder hands its provider, field by field.
    build = MessageBuilder(lambda _kind: dict, float_array=tuple, byte_array=bytes)
    joints = build.joint_state(obs.joint_names, obs.joint_positions, obs.joint_velocities, 0)
    assert joints["position"] == tuple(obs.joint_positions.tolist())
    assert joints["velocity"] == tuple(obs.joint_velocities.tolist())
    assert joints["effort"] == ()
    image = np.arange(2 * 2 * 3, dtype=np.uint8).reshape(2, 2, 3)
    assert build.camera_image(image, 0)["data"] == image.tobytes()
