"""Messages of the robot_policy node to and from plain data (real message classes, no node)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from rclpy.time import Time
from robot_policy import PolicyError
from robot_policy.messages import Pose, action_msgs, opening_from_msg, pose_from_msg, stamp_msg
from std_msgs.msg import Float64

ACTION = (0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.07)


def test_a_pose_message_becomes_the_arguments_of_on_pose():
    msg = PoseStamped()
    msg.header.frame_id = "panda_link0"
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = 0.3, -0.1, 0.45
    msg.pose.orientation.x, msg.pose.orientation.w = 1.0, 0.0
    assert pose_from_msg(msg) == Pose("panda_link0", (0.3, -0.1, 0.45), (1.0, 0.0, 0.0, 0.0))


def test_an_opening_message_becomes_its_width():
    assert opening_from_msg(Float64(data=0.035)) == 0.035


def test_an_action_becomes_a_twist_in_the_base_frame_and_a_gripper_speed():
    twist, gripper = action_msgs(np.array(ACTION), 2_500_000_000)
    assert twist.header.frame_id == "panda_link0"
    assert (twist.header.stamp.sec, twist.header.stamp.nanosec) == (2, 500_000_000)
    linear, angular = twist.twist.linear, twist.twist.angular
    assert (linear.x, linear.y, linear.z, angular.x, angular.y, angular.z) == ACTION[:6]
    assert gripper.data == 0.07


@pytest.mark.parametrize("now_ns", [0, 1, 999_999_999, 1_000_000_000, 1_700_000_000_123_456_789])
def test_stamps_are_those_of_rclpy(now_ns):
    assert stamp_msg(now_ns) == Time(nanoseconds=now_ns).to_msg()


@pytest.mark.parametrize(
    "action", [ACTION[:6], (*ACTION[:6], math.nan), (math.inf, *ACTION[1:]), "fast"]
)
def test_an_action_that_is_not_7_finite_numbers_is_refused(action):
    with pytest.raises(PolicyError, match="action must be 7 finite numbers"):
        action_msgs(action, 0)
