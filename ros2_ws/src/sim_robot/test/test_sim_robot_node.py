"""The sim_robot node on real rclpy (the fixtures of we_common.testing)."""

from __future__ import annotations

import json
import math

import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState
from sim_robot import SimRobotError
from sim_robot.sim_robot_node import SimRobotNode, main
from std_msgs.msg import Float64, String
from std_srvs.srv import Trigger
from we_common.interfaces import (
    BASE_FRAME,
    CAMERA_IMAGE,
    CLOCK,
    DEFAULT_NAMESPACE,
    EE_POSE,
    FILTERED_GRIPPER,
    FILTERED_TWIST,
    GRIPPER_OPENING,
    JOINT_STATES,
    OBJECT_POSE,
    SIM_CAMERA_FRAME,
    TASK_STATUS,
)

FAST = [Parameter("real_time_factor", value=100.0)]


@pytest.fixture
def probe(make_node):
    node = make_node("probe", namespace=DEFAULT_NAMESPACE)
    got = {"pose": [], "joints": [], "opening": [], "status": [], "image": [], "clock": []}
    got["object"] = []
    node.create_subscription(PoseStamped, EE_POSE, got["pose"].append, 10)
    node.create_subscription(PoseStamped, OBJECT_POSE, got["object"].append, 10)
    node.create_subscription(JointState, JOINT_STATES, got["joints"].append, 10)
    node.create_subscription(Float64, GRIPPER_OPENING, got["opening"].append, 10)
    node.create_subscription(String, TASK_STATUS, got["status"].append, 10)
    node.create_subscription(Image, CAMERA_IMAGE, got["image"].append, 10)
    node.create_subscription(Clock, CLOCK, got["clock"].append, 10)
    node.got = got
    node.twist_pub = node.create_publisher(TwistStamped, FILTERED_TWIST, 10)
    node.gripper_pub = node.create_publisher(Float64, FILTERED_GRIPPER, 10)
    return node


def _twist(frame=BASE_FRAME, vx=0.0, vy=0.0):
    msg = TwistStamped()
    msg.header.frame_id = frame
    msg.twist.linear.x = vx
    msg.twist.linear.y = vy
    return msg


def test_node_publishes_pose_joints_opening_and_status(make_node, probe, spin_until):
    make_node(SimRobotNode, namespace=DEFAULT_NAMESPACE, parameter_overrides=FAST)
    got = probe.got
    assert spin_until(lambda: got["pose"] and got["joints"] and got["opening"] and got["status"])
    pose = got["pose"][-1]
    assert pose.header.frame_id == BASE_FRAME
    assert 0.25 < pose.pose.position.x < 0.35
    assert len(got["joints"][-1].name) == 9
    assert got["opening"][-1].data == pytest.approx(0.08, abs=1e-3)
    status = json.loads(got["status"][-1].data)
    assert status["done"] is False
    assert status["episode"] == 0


def test_node_publishes_the_object_pose_each_tick_with_the_ee_pose(make_node, probe, spin_until):
    make_node(SimRobotNode, namespace=DEFAULT_NAMESPACE, parameter_overrides=FAST)
    got = probe.got
    assert spin_until(lambda: len(got["object"]) >= 5 and len(got["pose"]) >= 5)
    obj = got["object"][-1]
    assert obj.header.frame_id == BASE_FRAME
    p, q = obj.pose.position, obj.pose.orientation
    # upright in its holder at (0.55, -0.15): its centre of mass half its 18 cm above the floor
    assert (p.x, p.y) == (pytest.approx(0.55, abs=0.01), pytest.approx(-0.15, abs=0.01))
    assert p.z == pytest.approx(0.01 + 0.09, abs=0.01)
    assert q.x**2 + q.y**2 + q.z**2 + q.w**2 == pytest.approx(1.0)
    assert abs(q.x) < 0.05  # upright: at most a yaw
    assert abs(q.y) < 0.05
    stamps = {(m.header.stamp.sec, m.header.stamp.nanosec) for m in got["pose"]}
    assert (obj.header.stamp.sec, obj.header.stamp.nanosec) in stamps  # the same tick's stamp


def test_filtered_twist_moves_the_end_effector(make_node, probe, spin_until):
    make_node(SimRobotNode, namespace=DEFAULT_NAMESPACE, parameter_overrides=FAST)
    got = probe.got
    assert spin_until(lambda: got["pose"])
    start = got["pose"][-1].pose.position.y

    def pushed() -> bool:
        probe.twist_pub.publish(_twist(vy=0.2))
        return got["pose"][-1].pose.position.y - start > 0.03

    assert spin_until(pushed)


def test_twist_in_a_wrong_frame_is_refused_and_logged(make_node, probe, spin_until, capfd):
    make_node(SimRobotNode, namespace=DEFAULT_NAMESPACE, parameter_overrides=FAST)
    got = probe.got
    assert spin_until(lambda: got["pose"])
    start = got["pose"][-1].pose.position.y
    count = len(got["pose"])

    def sent_many() -> bool:
        probe.twist_pub.publish(_twist(frame="world", vy=0.2))
        return len(got["pose"]) > count + 30

    assert spin_until(sent_many)
    assert abs(got["pose"][-1].pose.position.y - start) < 2e-3
    assert "'world'" in capfd.readouterr().err


def test_non_finite_twist_is_refused_without_a_crash(make_node, probe, spin_until, capfd):
    make_node(SimRobotNode, namespace=DEFAULT_NAMESPACE, parameter_overrides=FAST)
    got = probe.got
    assert spin_until(lambda: got["pose"])
    count = len(got["pose"])

    def sent() -> bool:
        probe.twist_pub.publish(_twist(vx=math.nan))
        probe.gripper_pub.publish(Float64(data=math.inf))
        return len(got["pose"]) > count + 10

    assert spin_until(sent)
    assert all(math.isfinite(p.pose.position.x) for p in got["pose"])
    err = capfd.readouterr().err
    assert "non-finite" in err
    assert "gripper velocity inf" in err


def test_reset_service_starts_the_next_episode(make_node, probe, spin_until):
    make_node(SimRobotNode, namespace=DEFAULT_NAMESPACE, parameter_overrides=FAST)
    client = probe.create_client(Trigger, f"{DEFAULT_NAMESPACE}/sim_robot/reset")
    assert spin_until(client.service_is_ready)
    future = client.call_async(Trigger.Request())
    assert spin_until(future.done)
    assert future.result().success
    assert "episode 1" in future.result().message
    got = probe.got
    assert spin_until(lambda: got["status"] and json.loads(got["status"][-1].data)["episode"] == 1)


def test_clock_and_camera_are_published_when_asked(make_node, probe, spin_until):
    overrides = [
        *FAST,
        Parameter("publish_clock", value=True),
        Parameter("camera_rate_hz", value=30.0),
        Parameter("camera_width", value=32),
        Parameter("camera_height", value=24),
    ]
    make_node(SimRobotNode, namespace=DEFAULT_NAMESPACE, parameter_overrides=overrides)
    got = probe.got
    assert spin_until(lambda: len(got["clock"]) >= 3 and got["image"])
    stamps = [c.clock.sec * 10**9 + c.clock.nanosec for c in got["clock"]]
    assert stamps == sorted(stamps)
    assert stamps[1] - stamps[0] == pytest.approx(1e9 / 60, abs=1)
    image = got["image"][-1]
    assert (image.width, image.height, image.encoding, image.step) == (32, 24, "rgb8", 96)
    assert image.header.frame_id == SIM_CAMERA_FRAME
    assert len(image.data) == 32 * 24 * 3


def test_the_simulation_ticks_on_the_wall_clock_even_on_simulated_time(
    make_node, probe, spin_until
):
    # The node is the clock source: a tick timer on its own ROS clock (use_sim_time) would wait
    # for a /clock that only its ticks publish, and a /clock jump of several periods would fire
    # it once (rcl) yet stand for several ticks of simulated time.
    overrides = [
        *FAST,
        Parameter("publish_clock", value=True),
        Parameter("use_sim_time", value=True),
    ]
    make_node(SimRobotNode, namespace=DEFAULT_NAMESPACE, parameter_overrides=overrides)
    got = probe.got
    assert spin_until(lambda: len(got["clock"]) >= 3 and got["pose"])
    stamps = [c.clock.sec * 10**9 + c.clock.nanosec for c in got["clock"]]
    assert stamps[1] - stamps[0] == pytest.approx(1e9 / 60, abs=1)


def test_parameter_out_of_its_range_is_refused_at_start(make_node):
    with pytest.raises(Exception, match="max_linear"):
        make_node(SimRobotNode, parameter_overrides=[Parameter("max_linear", value=50.0)])


def test_inconsistent_parameters_are_refused_with_a_clear_message(make_node):
    with pytest.raises(SimRobotError, match="divide"):
        make_node(SimRobotNode, parameter_overrides=[Parameter("control_rate_hz", value=100.0)])


def test_main_refuses_an_integer_for_a_double_parameter_with_one_line(capfd):
    status = main(["sim_robot_node", "--ros-args", "-p", "control_rate_hz:=60"])
    err = capfd.readouterr().err
    assert status == 1
    assert "refusing to start" in err
    assert "control_rate_hz" in err
    assert "Traceback" not in err


def test_main_refuses_a_renamed_parameter_by_its_old_name_naming_the_new_one(capfd):
    status = main(["sim_robot_node", "--ros-args", "-p", "camera_rate:=10.0"])
    err = capfd.readouterr().err
    assert status == 1
    assert "refusing to start: parameter 'camera_rate' was renamed 'camera_rate_hz'" in err
    assert "Traceback" not in err
