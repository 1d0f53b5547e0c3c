"""we_bag_play's names, topic selection and schedule (ROS-free)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from we_bringup.errors import BringupError
from we_bringup.playback import Schedule, playback_name, select_topics

TOPICS = {
    "/teleop/human_twist": "geometry_msgs/msg/TwistStamped",
    "/clock": "rosgraph_msgs/msg/Clock",
}


@pytest.mark.parametrize(
    ("recorded", "published"),
    [
        ("/teleop/human_twist", "human_twist"),
        ("/teleop/camera/image_raw", "camera/image_raw"),
        ("/clock", "/clock"),
        ("/diagnostics", "/diagnostics"),
    ],
)
def test_the_recorded_namespace_is_replaced_and_global_names_are_kept(recorded, published):
    assert playback_name(recorded) == published


@pytest.mark.parametrize("recorded", ["relative", "/a//b", ""])
def test_a_recorded_name_that_is_not_absolute_is_refused(recorded):
    with pytest.raises(BringupError, match="not a valid absolute name"):
        playback_name(recorded)


def test_all_topics_are_played_by_default():
    assert select_topics(TOPICS, None) == TOPICS


def test_selected_topics_are_played_alone():
    assert select_topics(TOPICS, ["/clock"]) == {"/clock": "rosgraph_msgs/msg/Clock"}


def test_a_selected_topic_the_bag_lacks_is_refused_with_what_the_bag_has():
    with pytest.raises(BringupError, match=r"no topic /teleop/x; it has: /clock \[rosgraph"):
        select_topics(TOPICS, ["/teleop/x"])


def test_messages_are_due_at_their_log_time_offset_divided_by_the_rate():
    s = Schedule(first_log_ns=5_000_000_000, start_s=100.0, rate=2.0)
    assert s.due_s(5_000_000_000) == 100.0
    assert s.due_s(6_000_000_000) == pytest.approx(100.5)


@given(
    st.integers(0, 10**12),
    st.floats(0.01, 100.0),
    st.floats(0.0, 1e4),
)
def test_bag_time_inverts_the_due_time(offset_ns, rate, start):
    s = Schedule(first_log_ns=10**15, start_s=start, rate=rate)
    assert abs(s.bag_ns(s.due_s(10**15 + offset_ns)) - (10**15 + offset_ns)) <= 2


@pytest.mark.parametrize("rate", [0.0, -1.0, math.nan, math.inf])
def test_a_rate_that_is_not_positive_and_finite_is_refused(rate):
    with pytest.raises(BringupError, match="rate must be a positive number"):
        Schedule(0, 0.0, rate)


def test_the_clock_never_passes_the_next_message_nor_goes_back():
    s = Schedule(first_log_ns=1_000, start_s=0.0, rate=1.0)
    assert s.clock_ns(1.0, last_ns=1_000, next_log_ns=2_000) == 2_000  # bag time is far ahead
    assert s.clock_ns(0.0, last_ns=1_500, next_log_ns=2_000) == 1_500  # bag time 1_000 is behind
    assert s.clock_ns(1e-6, last_ns=1_000, next_log_ns=None) == 2_000  # after the last message
