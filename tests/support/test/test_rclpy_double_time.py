"""Time, Duration, Clock, Future and logger filters."""

import pytest
from rclpy.clock import Clock, ClockType, ROSClock
from rclpy.duration import Duration
from rclpy.logging import get_logger
from rclpy.task import Future
from rclpy.time import Time


def test_time_arithmetic_and_message():
    t = Time(seconds=1, nanoseconds=500_000_000)
    assert (t + Duration(seconds=0.5)).nanoseconds == 2_000_000_000
    assert (t - Time(seconds=1)).nanoseconds == 500_000_000
    msg = t.to_msg()
    assert (msg.sec, msg.nanosec) == (1, 500_000_000)
    assert Time.from_msg(msg).clock_type == ClockType.ROS_TIME


def test_time_rejects_negative_and_mixed_clock_comparison():
    with pytest.raises(ValueError, match="negative"):
        Time(seconds=-1)
    with pytest.raises(TypeError):
        _ = Time(clock_type=ClockType.ROS_TIME) < Time(clock_type=ClockType.SYSTEM_TIME)


def test_duration_allows_negative_and_round_trips_message():
    assert Duration(seconds=-0.5).nanoseconds == -500_000_000
    assert Duration.from_msg(Duration(seconds=2.25).to_msg()) == Duration(seconds=2.25)


def test_ros_clock_uses_override_only_when_active():
    clock = ROSClock()
    clock.set_ros_time_override(Time(seconds=5, clock_type=ClockType.ROS_TIME))
    assert clock.now().nanoseconds != 5_000_000_000
    clock._set_ros_time_is_active(True)
    assert clock.now().nanoseconds == 5_000_000_000
    assert Clock(clock_type=ClockType.ROS_TIME).clock_type == ClockType.ROS_TIME


def test_future_result_and_callbacks():
    future = Future()
    seen = []
    future.add_done_callback(lambda f: seen.append(f.result()))
    assert not future.done()
    future.set_result(3)
    assert future.done()
    assert seen == [3]


def test_logger_once_and_skip_first(capfd):
    logger = get_logger("double_test_once")
    for i in range(3):
        logger.info(f"once {i}", once=True)
    for i in range(3):
        logger.warning(f"skip {i}", skip_first=True)
    err = capfd.readouterr().err
    assert "once 0" in err
    assert "once 1" not in err
    assert "skip 0" not in err
    assert "skip 1" in err
    assert "skip 2" in err


def test_logger_throttle_suppresses_repeats(capfd):
    logger = get_logger("double_test_throttle")
    for i in range(5):
        logger.error(f"throttled {i}", throttle_duration_sec=60.0)
    err = capfd.readouterr().err
    assert "throttled 0" in err
    assert "throttled 1" not in err


def test_logger_debug_is_hidden_at_default_level(capfd):
    get_logger("double_test_debug").debug("hidden message")
    assert "hidden message" not in capfd.readouterr().err


def test_node_logger_is_named_after_namespace_and_node(make_node, capfd):
    make_node("we_filter", namespace="/teleop").get_logger().info("hello")
    assert "[teleop.we_filter]: hello" in capfd.readouterr().err
