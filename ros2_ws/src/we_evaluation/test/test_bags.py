"""Recorded episodes as mcap bags: readable with rosbags, Jazzy types, the nodes' topic names."""

from __future__ import annotations

import array
import dataclasses
import json

import numpy as np
import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
from sim_robot.messages import MessageBuilder as SimMessageBuilder
from we_common.interfaces import BASE_FRAME, SIM_CAMERA_FRAME
from we_evaluation.bags import BAG_TOPICS, TIME_ORIGIN, write_episode_bag
from we_evaluation.episode import EpisodeSettings, EpisodeSpec, run_episode
from we_evaluation.errors import EvaluationError

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
SHORT = EpisodeSettings(time_limit=2.0)


@pytest.fixture(scope="module")
def we_episode():
    return run_episode(EpisodeSpec("we", 0, 1, "aggressive", SHORT, record=True))


def _read(path):
    with Reader(path) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        messages: dict[str, list] = {t: [] for t in types}
        for conn, t_ns, raw in reader.messages():
            messages[conn.topic].append((t_ns, TYPESTORE.deserialize_cdr(raw, conn.msgtype)))
    return types, messages


def test_bag_has_every_topic_with_its_jazzy_type(tmp_path, we_episode):
    path = write_episode_bag(we_episode, tmp_path / "bag_we")
    types, _ = _read(path)
    assert types == BAG_TOPICS
    assert list(path.glob("*.mcap"))


def test_bag_carries_one_message_per_tick_with_the_traced_values(tmp_path, we_episode):
    _, messages = _read(write_episode_bag(we_episode, tmp_path / "bag"))
    tr = we_episode.trace
    n = we_episode.steps
    for topic in ("human_twist", "robot_twist", "filtered_twist", "ee_pose", "task_status"):
        assert len(messages[f"/teleop/{topic}"]) == n
    assert len(messages["/teleop/filter_debug"]) == n  # the session's step over the 7 DOF
    _, debug = messages["/teleop/filter_debug"][5]
    assert debug.layout.dim[1].label == "vx,vy,vz,wx,wy,wz,g"
    np.testing.assert_array_equal(np.asarray(debug.data[21:28]) == 1.0, tr.accepted[5])
    t_ns, first = messages["/teleop/human_twist"][5]
    assert first.header.frame_id == "panda_link0"
    assert t_ns == round((TIME_ORIGIN + tr.t[5]) * 1e9)
    lin = first.twist.linear
    np.testing.assert_allclose([lin.x, lin.y, lin.z], tr.u_h[5, :3])
    _, grip = messages["/teleop/filtered_gripper"][5]
    assert grip.data == pytest.approx(tr.u_con[5, 6])
    _, pose = messages["/teleop/ee_pose"][-1]
    np.testing.assert_allclose([pose.pose.position.x, pose.pose.position.z],
                               tr.ee_position[-1, [0, 2]])  # fmt: skip
    _, status = messages["/teleop/task_status"][-1]
    assert json.loads(status.data)["elapsed"] == pytest.approx(we_episode.duration)
    _, joints = messages["/joint_states"][0]
    assert list(joints.name) == list(tr.joint_names)


def test_bag_messages_are_in_time_order_and_the_clock_runs(tmp_path, we_episode):
    path = write_episode_bag(we_episode, tmp_path / "bag")
    with Reader(path) as reader:
        times = [t for _, t, _ in reader.messages()]
    assert times == sorted(times)
    _, messages = _read(path)
    clock = [m.clock.sec + m.clock.nanosec * 1e-9 for _, m in messages["/clock"]]
    assert clock[-1] == pytest.approx(TIME_ORIGIN + we_episode.duration)
    image = messages["/teleop/camera/image_raw"][0][1]
    assert image.encoding == "rgb8"
    assert len(image.data) == image.height * image.step


def test_bag_pose_and_camera_carry_the_frames_of_the_sim_robot_node(tmp_path, we_episode):
    _, messages = _read(write_episode_bag(we_episode, tmp_path / "bag"))
    assert messages["/teleop/ee_pose"][0][1].header.frame_id == BASE_FRAME
    assert messages["/teleop/camera/image_raw"][0][1].header.frame_id == SIM_CAMERA_FRAME


def test_autonomy_bag_has_no_operator_or_filter_topics(tmp_path):
    result = run_episode(EpisodeSpec("autonomy", 0, 1, "careful", SHORT, record=True))
    types, _ = _read(write_episode_bag(result, tmp_path / "bag"))
    assert "/teleop/robot_twist" in types
    assert not any(t.endswith(("human_twist", "filtered_twist", "filter_debug")) for t in types)


def test_an_existing_bag_is_replaced(tmp_path, we_episode):
    path = write_episode_bag(we_episode, tmp_path / "bag")
    write_episode_bag(we_episode, path)
    types, _ = _read(path)
    assert types == BAG_TOPICS


def test_an_episode_without_trace_is_refused(tmp_path):
    result = run_episode(EpisodeSpec("autonomy", 0, 1, "careful", EpisodeSettings(time_limit=0.5)))
    with pytest.raises(EvaluationError, match="not recorded"):
        write_episode_bag(result, tmp_path / "bag")


def test_whole_action_bag_has_one_debug_message_per_tick_and_the_sessions_diagnostics(tmp_path):
    settings = EpisodeSettings(time_limit=1.0, whole_action=True)
    result = run_episode(EpisodeSpec("we", 0, 1, "careful", settings, record=True))
    types, messages = _read(write_episode_bag(result, tmp_path / "bag"))
    assert len(messages["/diagnostics"]) == len(result.trace.diagnostics) == 1
    debug = messages["/teleop/filter_debug"]
    assert len(debug) == result.steps
    assert debug[0][1].layout.dim[1].label == "vx,vy,vz,wx,wy,wz,g"


@pytest.mark.parametrize(
    "limiter",
    [
        False,
        pytest.param(
            True,
            marks=pytest.mark.xfail(
                strict=True,
                reason="the evaluation calls the session once per control step, never its 10 ms "
                "watchdog tick; with the limiter on, the replay's (and the node's) watchdog "
                "catch-up steps between inputs make the commands diverge (known gap)",
            ),
        ),
    ],
    ids=["table_i", "output_limiter"],
)
def test_replaying_the_bag_through_the_filter_gives_the_recorded_commands(
    tmp_path, we_episode, limiter
):
    from we_bags.replay import ReplayOptions, replay

    # Table I's episodes run the filter without the node's output limiter (on by default in the
    # node and the replay); --limiter episodes run it at the node's defaults.
    params = {} if limiter else {"max_linear_accel": 0.0, "max_angular_accel": 0.0}
    if limiter:
        settings = EpisodeSettings(time_limit=2.0, output_limiter=True)
        we_episode = run_episode(EpisodeSpec("we", 0, 1, "aggressive", settings, record=True))
    bag = write_episode_bag(we_episode, tmp_path / "bag")
    replay(ReplayOptions(input_bag=bag, output_bag=tmp_path / "replayed", parameters=params))
    _, recorded = _read(bag)
    _, replayed = _read(tmp_path / "replayed")
    n = we_episode.steps
    for topic in ("/teleop/filtered_twist", "/teleop/filtered_gripper"):
        assert len(replayed[topic]) >= n
        for (t_a, a), (t_b, b) in zip(recorded[topic], replayed[topic][:n], strict=True):
            assert t_a == t_b
            if topic.endswith("twist"):
                assert a.twist.linear.x == pytest.approx(b.twist.linear.x)
                assert a.twist.angular.z == pytest.approx(b.twist.angular.z)
            else:
                assert a.data == pytest.approx(b.data)


STAMP_NS = 3 * 10**9 + 250_000_001
SIM_MESSAGES = {
    "joint_state": lambda build: build.joint_state(
        ("panda_joint1", "panda_finger_joint1"),
        np.array([0.1, 0.02]),
        np.array([-0.3, 0.0]),
        STAMP_NS,
    ),
    "ee_pose": lambda build: build.ee_pose(
        np.array([0.3, -0.1, 0.45]), np.array([1.0, 0.0, 0.0, 0.0]), STAMP_NS
    ),
    "gripper_opening": lambda build: build.gripper_opening(0.042),
    "task_status": lambda build: build.task_status('{"done":false,"elapsed":2.5}'),
    "camera_image": lambda build: build.camera_image(
        np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3), STAMP_NS
    ),
    "clock": lambda build: build.clock(STAMP_NS),
}


def _values(msg):
    """A message's fields as nested dicts and lists, from an rclpy or a rosbags message."""
    if hasattr(msg, "get_fields_and_field_types"):  # rclpy
        return {name: _values(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if dataclasses.is_dataclass(msg):  # rosbags
        fields = (f.name for f in dataclasses.fields(msg) if f.name != "__msgtype__")
        return {name: _values(getattr(msg, name)) for name in fields}
    if isinstance(msg, np.ndarray | array.array | bytes | list | tuple):
        return [_values(v) for v in msg]
    return msg.item() if isinstance(msg, np.generic) else msg


@pytest.mark.parametrize("kind", sorted(SIM_MESSAGES))
def test_sim_messages_of_the_typestore_survive_cdr_as_the_nodes_rclpy_messages(kind):
    build = SIM_MESSAGES[kind]
    ours = build(SimMessageBuilder.for_typestore(TYPESTORE))
    msgtype = ours.__msgtype__
    decoded = TYPESTORE.deserialize_cdr(TYPESTORE.serialize_cdr(ours, msgtype), msgtype)
    assert _values(decoded) == _values(build(SimMessageBuilder.for_rclpy()))
