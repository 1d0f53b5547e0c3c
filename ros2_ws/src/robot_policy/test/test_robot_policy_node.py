"""The robot_policy node on real rclpy (the fixtures of we_common.testing)."""

from __future__ import annotations

import math

import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.parameter import Parameter
from robot_policy import PolicyError
from robot_policy.robot_policy_node import RobotPolicyNode, main
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

SIM_TIME = [Parameter("use_sim_time", value=True), Parameter("goal_noise_m", value=0.0)]


@pytest.fixture
def probe(make_node):
    node = make_node("probe", namespace="/teleop")
    node.twists, node.grippers = [], []
    node.create_subscription(TwistStamped, "robot_twist", node.twists.append, 10)
    node.create_subscription(Float64, "robot_gripper", node.grippers.append, 10)
    node.pose_pub = node.create_publisher(PoseStamped, "ee_pose", 10)
    node.opening_pub = node.create_publisher(Float64, "gripper_opening", 10)
    return node


def _pose(frame="panda_link0", x=0.31, z=0.49):
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.z = x, z
    msg.pose.orientation.x, msg.pose.orientation.w = 1.0, 0.0
    return msg


def _send_state(probe, spin_some, **pose):
    probe.pose_pub.publish(_pose(**pose))
    probe.opening_pub.publish(Float64(data=0.08))
    spin_some()


def test_nothing_is_published_before_the_first_pose(make_node, probe, sim_clock, spin_some):
    make_node(RobotPolicyNode, namespace="/teleop", parameter_overrides=SIM_TIME)
    sim_clock.set(1.0)
    for _ in range(10):
        sim_clock.advance(0.05)
    spin_some()
    assert probe.twists == []
    assert probe.grippers == []


def test_twist_towards_the_pick_pose_follows_the_first_pose(
    make_node, probe, sim_clock, spin_some, spin_until
):
    make_node(RobotPolicyNode, namespace="/teleop", parameter_overrides=SIM_TIME)
    sim_clock.set(1.0)
    _send_state(probe, spin_some)

    def published() -> bool:
        sim_clock.advance(0.02)
        return bool(probe.twists)

    assert spin_until(published)
    msg = probe.twists[-1]
    assert msg.header.frame_id == "panda_link0"
    assert msg.twist.linear.x > 0.05  # the pick pose is further out in x
    assert msg.twist.linear.z < 0.0
    assert msg.header.stamp.sec >= 1


def test_stale_pose_gives_zero_twists(make_node, probe, sim_clock, spin_some, spin_until):
    make_node(RobotPolicyNode, namespace="/teleop", parameter_overrides=SIM_TIME)
    sim_clock.set(1.0)
    _send_state(probe, spin_some)
    for _ in range(40):  # 0.8 s without a new pose; state_timeout_s is 0.5 s
        sim_clock.advance(0.02)
    spin_some()
    last = probe.twists[-1].twist
    assert (last.linear.x, last.linear.y, last.linear.z) == (0.0, 0.0, 0.0)
    assert probe.grippers[-1].data == 0.0
    assert any(t.twist.linear.x > 0.0 for t in probe.twists)  # before it went stale


def test_pose_in_a_wrong_frame_is_refused_and_logged(make_node, probe, sim_clock, spin_some, capfd):
    make_node(RobotPolicyNode, namespace="/teleop", parameter_overrides=SIM_TIME)
    sim_clock.set(1.0)
    _send_state(probe, spin_some, frame="world")
    for _ in range(10):
        sim_clock.advance(0.02)
    spin_some()
    assert probe.twists == []
    assert "'world'" in capfd.readouterr().err


def test_non_finite_pose_is_refused_without_a_crash(make_node, probe, sim_clock, spin_some, capfd):
    make_node(RobotPolicyNode, namespace="/teleop", parameter_overrides=SIM_TIME)
    sim_clock.set(1.0)
    _send_state(probe, spin_some, x=math.nan)
    sim_clock.advance(0.05)
    spin_some()
    assert probe.twists == []
    assert "non-finite" in capfd.readouterr().err


def test_planner_error_publishes_zero_and_is_logged(
    make_node, probe, sim_clock, spin_some, spin_until, capfd
):
    make_node(RobotPolicyNode, namespace="/teleop", parameter_overrides=SIM_TIME)
    sim_clock.set(1.0)
    _send_state(probe, spin_some, x=-1.7e308)  # finite, but K_p e_p overflows

    def published() -> bool:
        sim_clock.advance(0.02)
        return bool(probe.twists) and bool(probe.grippers)

    assert spin_until(published)
    last = probe.twists[-1]
    assert last.header.frame_id == "panda_link0"
    assert (last.twist.linear.x, last.twist.linear.y, last.twist.linear.z) == (0.0, 0.0, 0.0)
    assert probe.grippers[-1].data == 0.0
    assert "planner step failed, publishing zero" in capfd.readouterr().err


def test_reset_service_restarts_the_planner(make_node, probe, spin_until):
    make_node(RobotPolicyNode, namespace="/teleop")
    client = probe.create_client(Trigger, "/teleop/robot_policy/reset")
    assert spin_until(client.service_is_ready)
    future = client.call_async(Trigger.Request())
    assert spin_until(future.done)
    assert future.result().success
    assert "episode 1" in future.result().message


def test_goal_out_of_reach_is_refused_at_start(make_node):
    with pytest.raises(PolicyError, match="out of reach"):
        make_node(
            RobotPolicyNode,
            parameter_overrides=[Parameter("pick_position_m", value=[1.5, 0.0, 0.2])],
        )


def test_gain_out_of_its_range_is_refused_at_start(make_node):
    with pytest.raises(Exception, match="k_position"):
        make_node(RobotPolicyNode, parameter_overrides=[Parameter("k_position", value=-1.0)])


def test_main_refuses_an_integer_for_a_double_parameter_with_one_line(capfd):
    status = main(["robot_policy_node", "--ros-args", "-p", "rate_hz:=60"])
    err = capfd.readouterr().err
    assert status == 1
    assert "refusing to start" in err
    assert "rate_hz" in err
    assert "Traceback" not in err


def test_main_refuses_a_renamed_parameter_by_its_old_name_naming_the_new_one(capfd):
    status = main(["robot_policy_node", "--ros-args", "-p", "max_linear_speed:=0.2"])
    err = capfd.readouterr().err
    assert status == 1
    assert "refusing to start: parameter 'max_linear_speed' was renamed 'max_linear'" in err
    assert "Traceback" not in err
