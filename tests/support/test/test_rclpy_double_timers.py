"""Timers on simulated time (/clock) and on wall-clock time."""

from rclpy.clock import Clock, ClockType
from rclpy.parameter import Parameter
from rclpy.time import Time

SIM = [Parameter("use_sim_time", value=True)]


def test_sim_time_node_clock_follows_clock_topic(make_node, sim_clock):
    node = make_node("n", parameter_overrides=SIM)
    assert sim_clock.set(12.5)
    assert node.get_clock().now() == Time(seconds=12.5, clock_type=ClockType.ROS_TIME)
    assert node.get_clock().now().to_msg().sec == 12


def test_sim_time_timer_fires_only_as_clock_advances(make_node, sim_clock, spin_some):
    node = make_node("n", parameter_overrides=SIM)
    sim_clock.set(1.0)
    ticks = []
    node.create_timer(0.1, lambda: ticks.append(node.get_clock().now().nanoseconds))
    spin_some()
    assert ticks == []
    for _ in range(3):
        sim_clock.advance(0.1)
        spin_some()
    assert ticks == [1_100_000_000, 1_200_000_000, 1_300_000_000]


def test_sim_time_jump_skips_missed_periods(make_node, sim_clock, spin_some):
    node = make_node("n", parameter_overrides=SIM)
    sim_clock.set(1.0)
    ticks = []
    node.create_timer(0.1, lambda: ticks.append(1))
    sim_clock.advance(0.55)
    spin_some()
    assert len(ticks) == 1


def test_setting_use_sim_time_at_run_time_switches_clock(make_node, sim_clock):
    node = make_node("n")
    assert node.get_clock().now().nanoseconds > 1_000_000_000_000_000_000
    assert node.set_parameters([Parameter("use_sim_time", value=True)])[0].successful
    assert sim_clock.set(3.0)
    assert node.get_clock().now().nanoseconds == 3_000_000_000


def test_wall_timer_fires_repeatedly(make_node, spin_until):
    node = make_node("n")
    ticks = []
    node.create_timer(0.01, lambda: ticks.append(1))
    assert spin_until(lambda: len(ticks) >= 3)


def test_canceled_timer_does_not_fire_until_reset(make_node, spin_until):
    node = make_node("n")
    ticks = []
    timer = node.create_timer(0.01, lambda: ticks.append(1), autostart=False)
    assert timer.is_canceled()
    assert not spin_until(lambda: ticks, timeout_sec=0.05)
    timer.reset()
    assert spin_until(lambda: ticks)


def test_steady_clock_timer_ignores_sim_time(make_node, spin_until):
    node = make_node("n", parameter_overrides=SIM)
    ticks = []
    node.create_timer(0.01, lambda: ticks.append(1), clock=Clock(clock_type=ClockType.STEADY_TIME))
    assert spin_until(lambda: ticks)


def test_jump_of_exact_whole_periods_fires_twice_as_rcl_does(make_node, sim_clock, spin_some):
    # rcl_timer_call rounds the next call up to the jump target itself, which is then ready.
    node = make_node("n", parameter_overrides=SIM)
    sim_clock.set(1.0)
    ticks = []
    node.create_timer(0.1, lambda: ticks.append(node.get_clock().now().nanoseconds))
    sim_clock.advance(0.5)
    spin_some()
    assert ticks == [1_500_000_000, 1_500_000_000]
