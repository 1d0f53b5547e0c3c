"""Which topics we_record records and with what QoS (ROS-free TopicTracker)."""

from __future__ import annotations

import pytest
from we_bringup.errors import BringupError
from we_bringup.recording import (
    PublisherInfo,
    QosChoice,
    TopicTracker,
    resolve_topic,
    subscription_qos,
)

TWIST = "geometry_msgs/msg/TwistStamped"
CLOCK = "rosgraph_msgs/msg/Clock"
FLOAT64 = "std_msgs/msg/Float64"
RELIABLE = PublisherInfo(TWIST)
BEST_EFFORT = PublisherInfo(TWIST, reliable=False)


def known(_msgtype: str) -> str | None:
    return None


def tracker(*explicit: str, problem=known) -> TopicTracker:
    return TopicTracker("/teleop", problem, explicit)


def test_every_reliable_publisher_gives_a_reliable_volatile_subscription():
    assert subscription_qos([RELIABLE, RELIABLE]) == QosChoice(reliable=True, transient_local=False)


def test_one_best_effort_publisher_makes_the_subscription_best_effort():
    assert not subscription_qos([RELIABLE, BEST_EFFORT]).reliable


def test_transient_local_only_when_every_publisher_is_latched():
    latched = PublisherInfo(TWIST, transient_local=True)
    assert subscription_qos([latched, latched]).transient_local
    assert not subscription_qos([latched, RELIABLE]).transient_local


@pytest.mark.parametrize(
    ("name", "expected"),
    [("filtered_twist", "/teleop/filtered_twist"), ("/clock", "/clock"), ("a/b", "/teleop/a/b")],
)
def test_relative_topic_names_resolve_under_the_namespace(name, expected):
    assert resolve_topic(name, "/teleop") == expected


@pytest.mark.parametrize("name", ["", "/", "~/x", "a//b", "9lives", "with space"])
def test_an_invalid_topic_name_is_refused_by_name(name):
    with pytest.raises(BringupError, match="not a valid"):
        resolve_topic(name, "/teleop")


@pytest.mark.parametrize(
    ("topic", "wanted"),
    [
        ("/teleop/human_twist", True),
        ("/teleop/camera/image_raw", True),
        ("/clock", True),
        ("/diagnostics", True),
        ("/joint_states", True),
        ("/teleopx/human_twist", False),
        ("/other/human_twist", False),
        ("/rosout", False),
        ("/parameter_events", False),
        ("/teleop/_hidden", False),
    ],
)
def test_without_topics_the_namespace_and_the_global_topics_are_wanted(topic, wanted):
    assert tracker().wanted(topic) is wanted


def test_with_topics_only_those_are_wanted():
    t = tracker("filtered_twist", "/clock")
    assert [t.wanted(n) for n in ("/teleop/filtered_twist", "/clock")] == [True, True]
    assert [t.wanted(n) for n in ("/teleop/human_twist", "/diagnostics")] == [False, False]


def test_a_new_topic_with_a_publisher_is_subscribed_once():
    t = tracker()
    first = t.update({"/teleop/a": [RELIABLE]})
    assert [(s.topic, s.msgtype, s.new) for s in first.subscribe] == [("/teleop/a", TWIST, True)]
    assert t.update({"/teleop/a": [RELIABLE]}).subscribe == ()
    assert t.recorded == {"/teleop/a": TWIST}


def test_a_topic_without_publishers_is_not_subscribed_yet():
    t = tracker()
    assert t.update({"/teleop/a": []}).subscribe == ()
    assert t.update({"/teleop/a": [RELIABLE]}).subscribe[0].topic == "/teleop/a"


def test_a_best_effort_publisher_joining_resubscribes_with_best_effort():
    t = tracker()
    t.update({"/teleop/a": [RELIABLE]})
    (again,) = t.update({"/teleop/a": [RELIABLE, BEST_EFFORT]}).subscribe
    assert (again.new, again.qos.reliable) == (False, False)


def test_an_unknown_type_is_skipped_with_one_warning_and_never_retried():
    t = tracker(problem=lambda m: "not in the typestore" if m == CLOCK else None)
    graph = {"/clock": [PublisherInfo(CLOCK)], "/teleop/a": [RELIABLE]}
    first = t.update(graph)
    assert [s.topic for s in first.subscribe] == ["/teleop/a"]
    assert first.warnings == (f"not recording /clock [{CLOCK}]: not in the typestore",)
    assert t.update(graph).warnings == ()
    assert "/clock" not in t.recorded


def test_publishers_of_a_second_type_are_ignored_with_one_warning():
    t = tracker()
    t.update({"/teleop/a": [RELIABLE]})
    mixed = {"/teleop/a": [RELIABLE, PublisherInfo("std_msgs/msg/Float64", reliable=False)]}
    update = t.update(mixed)
    assert update.subscribe == ()  # the other type's best-effort QoS does not count
    assert update.warnings == (
        f"topic /teleop/a also has publishers of type {FLOAT64}: only {TWIST} is recorded",
    )
    assert t.update(mixed).warnings == ()


def test_unwanted_topics_in_the_graph_are_ignored():
    assert tracker().update({"/other/a": [RELIABLE], "/rosout": [RELIABLE]}).subscribe == ()


def test_explicit_topics_not_seen_are_reported_missing():
    t = tracker("a", "b")
    t.update({"/teleop/a": [RELIABLE]})
    assert t.missing_explicit() == ["/teleop/b"]


def test_a_relative_namespace_is_refused():
    with pytest.raises(BringupError, match="'teleop'"):
        TopicTracker("teleop", known)
