"""The sim_operator node on real rclpy over DDS (the fixtures of we_common.testing).

A probe node plays sim_robot (ee_pose, gripper_opening, object_pose, task_status) and records
what the operator publishes; the node runs on simulated time, so its rate is counted exactly."""

from __future__ import annotations

import json

import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.parameter import Parameter
from sim_operator.errors import SimOperatorError
from sim_operator.sim_operator_node import SimOperatorNode, main
from std_msgs.msg import Bool, Float64, String
from std_srvs.srv import Trigger
from we_common.interfaces import (
    BASE_FRAME,
    EE_POSE,
    GRIPPER_OPENING,
    HAND_TRACKED,
    HUMAN_GRIPPER,
    HUMAN_TWIST,
    OBJECT_POSE,
    TASK_STATUS,
)
from we_common.scene_layout import PICK_POSITION

SIM_TIME = [Parameter("use_sim_time", value=True)]
PERIOD = 1.0 / 30.0
OBJECT = (0.55, -0.15, 0.10)
# 20 cm to the left (+y) of the operator's approach point above the grasp point
LEFT_OF_APPROACH = (PICK_POSITION[0], PICK_POSITION[1] + 0.2, PICK_POSITION[2] + 0.10)


@pytest.fixture
def probe(make_node):
    """sim_robot's outputs in /teleop, and the recorder of the operator's outputs."""
    node = make_node("probe", namespace="/teleop")
    node.got = {"twist": [], "gripper": [], "tracked": []}
    for topic, kind, key in (
        (HUMAN_TWIST, TwistStamped, "twist"),
        (HUMAN_GRIPPER, Float64, "gripper"),
        (HAND_TRACKED, Bool, "tracked"),
    ):
        node.create_subscription(kind, topic, lambda m, key=key: node.got[key].append(m), 10)
    node.pose_pub = node.create_publisher(PoseStamped, EE_POSE, 10)
    node.object_pub = node.create_publisher(PoseStamped, OBJECT_POSE, 10)
    node.opening_pub = node.create_publisher(Float64, GRIPPER_OPENING, 10)
    node.status_pub = node.create_publisher(String, TASK_STATUS, 10)
    return node


def _pose(position, orientation=(1.0, 0.0, 0.0, 0.0), frame=BASE_FRAME):
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = position
    q = msg.pose.orientation
    q.x, q.y, q.z, q.w = orientation
    return msg


def _feed(probe, ee=LEFT_OF_APPROACH, obj=OBJECT, done=False, episode=0):
    """One sim_robot tick's messages."""
    probe.pose_pub.publish(_pose(ee))
    probe.opening_pub.publish(Float64(data=0.08))
    probe.object_pub.publish(_pose(obj, (0.0, 0.0, 0.0, 1.0)))
    document = {"done": done, "episode": episode, "seed": episode, "success": False}
    probe.status_pub.publish(String(data=json.dumps(document)))


def _steering(probe, sim_clock, spin_some, spin_until, **feed):
    """Feed the sim's messages tick by tick until the operator publishes a twist."""
    count = len(probe.got["twist"])

    def published() -> bool:
        _feed(probe, **feed)
        spin_some()
        sim_clock.advance(PERIOD)
        return len(probe.got["twist"]) > count and probe.got["tracked"][-1].data

    assert spin_until(published, timeout_sec=20.0)


def _vector(msg):
    t = msg.twist
    return (t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z)


def test_without_the_sim_it_publishes_hand_tracked_false_at_its_rate_and_no_command(
    make_node, probe, sim_clock, spin_some, spin_until
):
    make_node(SimOperatorNode, namespace="/teleop", parameter_overrides=SIM_TIME)
    sim_clock.set(1.0)
    assert spin_until(lambda: probe.got["tracked"] or not sim_clock.advance(PERIOD))
    before = len(probe.got["tracked"])
    for _ in range(100):  # one second of simulated time in 10 ms steps
        sim_clock.advance(0.01)
    assert spin_until(lambda: len(probe.got["tracked"]) - before >= 29, timeout_sec=10.0)
    spin_some()
    assert len(probe.got["tracked"]) - before in (29, 30, 31)  # 30 Hz
    assert not any(m.data for m in probe.got["tracked"])
    assert probe.got["twist"] == []
    assert probe.got["gripper"] == []


def test_it_steers_towards_its_approach_point_from_what_the_sim_publishes(
    make_node, probe, sim_clock, spin_some, spin_until
):
    make_node(SimOperatorNode, namespace="/teleop", parameter_overrides=SIM_TIME)
    sim_clock.set(1.0)
    _steering(probe, sim_clock, spin_some, spin_until)
    twist = probe.got["twist"][-1]
    assert twist.header.frame_id == BASE_FRAME
    assert twist.header.stamp.sec >= 1  # stamped with the node's (simulated) clock
    vx, vy, vz, *_ = _vector(twist)
    assert vy < -0.05  # back to the right, towards the approach point, at speed
    assert abs(vy) > 5.0 * abs(vx)
    assert len(probe.got["gripper"]) == len(probe.got["twist"])
    assert probe.got["gripper"][-1].data >= 0.0  # open (or opening) while reaching
    assert probe.got["tracked"][-1].data is True


def test_it_follows_the_object_pose(make_node, probe, sim_clock, spin_some, spin_until):
    make_node(SimOperatorNode, namespace="/teleop", parameter_overrides=SIM_TIME)
    sim_clock.set(1.0)
    ee = (LEFT_OF_APPROACH[0] + 0.05, PICK_POSITION[1], LEFT_OF_APPROACH[2])  # 5 cm in front
    _steering(probe, sim_clock, spin_some, spin_until, ee=ee)
    assert _vector(probe.got["twist"][-1])[0] < -0.03  # back towards the object
    moved = (OBJECT[0] + 0.15, OBJECT[1], OBJECT[2])  # the object now 10 cm beyond the hand

    def follows() -> bool:
        _feed(probe, ee=ee, obj=moved)
        spin_some()
        sim_clock.advance(PERIOD)
        return _vector(probe.got["twist"][-1])[0] > 0.03

    assert spin_until(follows, timeout_sec=20.0)


def test_the_end_of_the_episode_sends_one_zero_then_only_hand_tracked_false(
    make_node, probe, sim_clock, spin_some, spin_until
):
    make_node(SimOperatorNode, namespace="/teleop", parameter_overrides=SIM_TIME)
    sim_clock.set(1.0)
    _steering(probe, sim_clock, spin_some, spin_until)

    def ended() -> bool:
        _feed(probe, done=True)
        spin_some()
        sim_clock.advance(PERIOD)
        return not probe.got["tracked"][-1].data

    assert spin_until(ended, timeout_sec=20.0)
    spin_until(lambda: False, timeout_sec=0.5)  # what is in flight arrives
    count = len(probe.got["twist"])
    for _ in range(10):
        _feed(probe, done=True)
        sim_clock.advance(PERIOD)
    spin_until(lambda: False, timeout_sec=0.5)
    assert len(probe.got["twist"]) == count  # nothing after the zero
    vectors = [_vector(m) for m in probe.got["twist"]]
    assert vectors[-1] == (0.0,) * 6
    assert all(v != (0.0,) * 6 for v in vectors[:-1])  # the steering commands, then one zero
    assert probe.got["gripper"][-1].data == 0.0
    assert not probe.got["tracked"][-1].data


def test_reset_restarts_the_operator_with_the_next_seed_for_the_next_episode(
    make_node, probe, sim_clock, spin_some, spin_until
):
    overrides = [*SIM_TIME, Parameter("seed", value=7)]
    node = make_node(SimOperatorNode, namespace="/teleop", parameter_overrides=overrides)
    sim_clock.set(1.0)
    _steering(probe, sim_clock, spin_some, spin_until)
    client = probe.create_client(Trigger, "/teleop/sim_operator/reset")
    assert spin_until(client.service_is_ready)
    future = client.call_async(Trigger.Request())
    assert spin_until(future.done)
    assert future.result().success
    message = "episode 1: operator careful restarted for episode 1 of seed 7"
    assert future.result().message == message
    assert node.session.seed == 7
    count = len(probe.got["twist"])
    for _ in range(10):  # sim_robot not reset yet: its episode 0 has ended
        _feed(probe, done=True)
        spin_some()
        sim_clock.advance(PERIOD)
    spin_some()
    assert not probe.got["tracked"][-1].data
    assert len(probe.got["twist"]) <= count + 1  # at most the one zero
    _steering(probe, sim_clock, spin_some, spin_until, episode=1)
    assert node.session.operator is not None


def test_an_input_in_a_wrong_frame_is_refused_and_logged(
    make_node, probe, sim_clock, spin_some, capfd
):
    make_node(SimOperatorNode, namespace="/teleop", parameter_overrides=SIM_TIME)
    sim_clock.set(1.0)
    for _ in range(10):
        probe.pose_pub.publish(_pose(LEFT_OF_APPROACH, frame="world"))
        spin_some()
        sim_clock.advance(PERIOD)
    spin_some()
    assert probe.got["twist"] == []
    assert "refused ee_pose: ee_pose frame 'world' is not 'panda_link0'" in capfd.readouterr().err


def test_an_unknown_profile_is_refused_at_start_naming_the_choices(make_node):
    with pytest.raises(SimOperatorError, match="'profile' = 'sloppy' is not one of careful"):
        make_node(SimOperatorNode, parameter_overrides=[Parameter("profile", value="sloppy")])


def test_a_rate_out_of_its_range_is_refused_at_start(make_node):
    with pytest.raises(Exception, match="rate_hz"):
        make_node(SimOperatorNode, parameter_overrides=[Parameter("rate_hz", value=0.0)])


@pytest.mark.parametrize(
    ("argument", "named"),
    [("rate_hz:=30", "rate_hz"), ("profile:=sloppy", "sloppy"), ("seed:=-3", "seed")],
)
def test_main_refuses_a_bad_parameter_with_one_line(capfd, argument, named):
    status = main(["sim_operator_node", "--ros-args", "-p", argument])
    err = capfd.readouterr().err
    assert status == 1
    assert "refusing to start" in err
    assert named in err
    assert "Traceback" not in err
