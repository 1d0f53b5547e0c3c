"""Delivery between nodes of one context: names, namespaces, types, QoS, executor rules."""

import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from std_msgs.msg import Float64, String


def _collector(node, msg_type, topic, qos=10):
    received = []
    node.create_subscription(msg_type, topic, lambda m: received.append(m.data), qos)
    return received


@pytest.mark.parametrize(
    ("namespace", "topic", "expected"),
    [
        ("/teleop", "human_twist", "/teleop/human_twist"),
        ("teleop", "human_twist", "/teleop/human_twist"),
        ("/teleop", "~/reset", "/teleop/we_filter/reset"),
        ("/teleop", "/diagnostics", "/diagnostics"),
        (None, "human_twist", "/human_twist"),
        (None, "~/reset", "/we_filter/reset"),
    ],
)
def test_topic_names_resolve_like_ros(make_node, namespace, topic, expected):
    node = make_node("we_filter", namespace=namespace)
    assert node.create_publisher(Float64, topic, 10).topic_name == expected


def test_remap_rule_renames_topic(make_node):
    node = make_node("n", namespace="/teleop", cli_args=["--ros-args", "-r", "in:=/other"])
    assert node.resolve_topic_name("in") == "/other"


def test_messages_are_delivered_only_when_spinning(make_node, spin_some):
    sender, receiver = make_node("sender"), make_node("receiver")
    received = _collector(receiver, Float64, "x")
    sender.create_publisher(Float64, "x", 10).publish(Float64(data=1.0))
    assert received == []
    spin_some()
    assert received == [1.0]


def test_relative_names_meet_only_within_the_same_namespace(make_node, spin_some):
    sender = make_node("sender", namespace="/a")
    same = _collector(make_node("same", namespace="/a"), Float64, "x")
    other = _collector(make_node("other", namespace="/b"), Float64, "x")
    sender.create_publisher(Float64, "x", 10).publish(Float64(data=2.0))
    spin_some()
    assert (same, other) == ([2.0], [])


def test_different_message_type_on_same_topic_is_not_delivered(make_node, spin_some):
    sender, receiver = make_node("sender"), make_node("receiver")
    received = _collector(receiver, String, "x")
    sender.create_publisher(Float64, "x", 10).publish(Float64(data=1.0))
    spin_some()
    assert received == []


def test_publish_rejects_a_message_of_another_type(make_node):
    publisher = make_node("sender").create_publisher(Float64, "x", 10)
    with pytest.raises(TypeError):
        publisher.publish(String(data="no"))


def test_keep_last_depth_drops_oldest_messages(make_node, spin_some):
    sender, receiver = make_node("sender"), make_node("receiver")
    received = _collector(receiver, Float64, "x", qos=2)
    publisher = sender.create_publisher(Float64, "x", 10)
    for value in (1.0, 2.0, 3.0):
        publisher.publish(Float64(data=value))
    spin_some()
    assert received == [2.0, 3.0]


def test_delivered_message_is_a_copy(make_node, spin_some):
    sender, receiver = make_node("sender"), make_node("receiver")
    received = _collector(receiver, Float64, "x")
    message = Float64(data=1.0)
    sender.create_publisher(Float64, "x", 10).publish(message)
    message.data = 5.0
    spin_some()
    assert received == [1.0]


def test_best_effort_publisher_does_not_reach_reliable_subscription(make_node, spin_some):
    sender, receiver = make_node("sender"), make_node("receiver")
    reliable = _collector(receiver, Float64, "x", qos=QoSProfile(depth=10))
    best_effort = _collector(receiver, Float64, "x", qos=qos_profile_sensor_data)
    sender.create_publisher(Float64, "x", qos_profile_sensor_data).publish(Float64(data=1.0))
    spin_some()
    assert (reliable, best_effort) == ([], [1.0])


def test_transient_local_subscription_gets_latched_message(make_node, spin_some):
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    sender = make_node("sender")
    sender.create_publisher(String, "status", latched).publish(String(data="ready"))
    received = _collector(make_node("late"), String, "status", qos=latched)
    spin_some()
    assert received == ["ready"]


def test_one_spin_once_runs_one_callback(make_node, rclpy_executor):
    sender, receiver = make_node("sender"), make_node("receiver")
    received = _collector(receiver, Float64, "x")
    publisher = sender.create_publisher(Float64, "x", 10)
    publisher.publish(Float64(data=1.0))
    publisher.publish(Float64(data=2.0))
    rclpy_executor.spin_once(timeout_sec=0.0)
    assert received == [1.0]


def test_callback_exception_propagates_out_of_spin_once(make_node, rclpy_executor):
    sender, receiver = make_node("sender"), make_node("receiver")

    def explode(msg):
        raise RuntimeError("boom")

    receiver.create_subscription(Float64, "x", explode, 10)
    sender.create_publisher(Float64, "x", 10).publish(Float64(data=1.0))
    with pytest.raises(RuntimeError, match="boom"):
        rclpy_executor.spin_once(timeout_sec=0.0)


def test_destroyed_subscription_receives_nothing(make_node, spin_some):
    sender, receiver = make_node("sender"), make_node("receiver")
    received = []
    sub = receiver.create_subscription(Float64, "x", lambda m: received.append(m.data), 10)
    assert receiver.destroy_subscription(sub)
    sender.create_publisher(Float64, "x", 10).publish(Float64(data=1.0))
    spin_some()
    assert received == []


def test_subscription_count_follows_graph(make_node):
    sender, receiver = make_node("sender"), make_node("receiver")
    publisher = sender.create_publisher(Float64, "x", 10)
    assert publisher.get_subscription_count() == 0
    receiver.create_subscription(Float64, "x", lambda m: None, 10)
    assert publisher.get_subscription_count() == 1
    assert sender.count_subscribers("x") == 1


def test_qos_depth_only_means_keep_last():
    assert QoSProfile(depth=3).history == HistoryPolicy.KEEP_LAST
    assert qos_profile_sensor_data.reliability == ReliabilityPolicy.BEST_EFFORT
    assert qos_profile_sensor_data.depth == 5


def test_qos_profile_requires_history_or_depth():
    from rclpy.qos import InvalidQoSProfileException

    with pytest.raises(InvalidQoSProfileException):
        QoSProfile()


def test_node_without_executor_never_runs_callbacks(rclpy_context):
    from rclpy.node import Node

    sender = Node("sender", context=rclpy_context)
    receiver = Node("receiver", context=rclpy_context)
    received = _collector(receiver, Float64, "x")
    sender.create_publisher(Float64, "x", 10).publish(Float64(data=1.0))
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(sender)
    executor.spin_once(timeout_sec=0.0)
    assert received == []
    executor.add_node(receiver)
    executor.spin_once(timeout_sec=0.0)
    assert received == [1.0]
    executor.shutdown()
    sender.destroy_node()
    receiver.destroy_node()


def test_raw_subscription_receives_cdr_bytes(make_node, spin_some):
    from rclpy.serialization import deserialize_message

    sender, receiver = make_node("sender"), make_node("receiver")
    received = []
    receiver.create_subscription(Float64, "x", received.append, 10, raw=True)
    sender.create_publisher(Float64, "x", 10).publish(Float64(data=2.5))
    spin_some()
    assert len(received) == 1
    assert isinstance(received[0], bytes)
    assert deserialize_message(received[0], Float64).data == 2.5
