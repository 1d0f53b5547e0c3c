"""we_common.testing: the node-test fixtures on real rclpy, and no fallback without it."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64, String

TOPIC = "/we_common_test/fixtures"
SUBPROCESS_TIMEOUT_S = 60.0
NO_RCLPY = "import sys; sys.modules['rclpy'] = None  # `import rclpy` raises ImportError\n"


class Counter(Node):
    """A node class built through ``make_node``: keyword arguments go to ``Node``."""

    def __init__(self, *, period_s: float = 0.1, **kwargs) -> None:
        super().__init__("we_common_test_counter", **kwargs)
        self.ticks: list[int] = []
        self.create_timer(period_s, lambda: self.ticks.append(self.get_clock().now().nanoseconds))


def _run(*args: str, cwd=None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, *args],
        env=dict(os.environ),
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=SUBPROCESS_TIMEOUT_S,
        check=False,
    )


def test_importing_the_fixtures_without_rclpy_stops_with_the_reason():
    result = _run("-c", NO_RCLPY + "import we_common.testing")
    assert result.returncode != 0
    assert "UsageError" in result.stderr
    assert "rclpy does not import" in result.stderr
    assert "make setup" in result.stderr


def test_a_pytest_run_whose_conftest_loads_the_fixtures_fails_without_rclpy(tmp_path):
    (tmp_path / "conftest.py").write_text(
        NO_RCLPY + "from we_common.testing import *  # noqa: F403\n", encoding="utf-8"
    )
    (tmp_path / "test_nothing.py").write_text("def test_nothing():\n    pass\n", encoding="utf-8")
    result = _run("-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path), cwd=tmp_path)
    assert result.returncode not in (0, 5)  # neither passed nor "no tests collected"
    assert "rclpy does not import" in result.stdout + result.stderr
    assert "1 passed" not in result.stdout


def test_message_fields_are_type_checked():
    assert os.environ["ROS_PYTHON_CHECK_FIELDS"] == "1"
    with pytest.raises(AssertionError):
        Float64(data=1)  # an int in a float64 field
    assert Float64(data=1.0).data == 1.0


def test_make_node_builds_a_plain_node_by_name_in_the_test_context(
    make_node, rclpy_context, rclpy_executor
):
    node = make_node("we_common_test_plain", namespace="/ns")
    assert type(node) is Node
    assert node.get_fully_qualified_name() == "/ns/we_common_test_plain"
    assert node.context is rclpy_context
    assert node in rclpy_executor.get_nodes()


def test_make_node_forwards_arguments_to_a_node_class(make_node, rclpy_context):
    overrides = [Parameter("use_sim_time", value=True)]
    node = make_node(Counter, period_s=0.5, parameter_overrides=overrides)
    assert isinstance(node, Counter)
    assert node.context is rclpy_context
    assert node.get_parameter("use_sim_time").value is True


def test_spin_until_returns_true_once_a_message_arrives(make_node, spin_until):
    node = make_node("we_common_test_pubsub")
    got: list[String] = []
    node.create_subscription(String, TOPIC, got.append, 10)
    publisher = node.create_publisher(String, TOPIC, 10)

    def received() -> bool:
        publisher.publish(String(data="hello"))
        return bool(got)

    assert spin_until(received)
    assert got[0].data == "hello"


def test_spin_until_returns_false_when_the_predicate_never_holds(spin_until):
    calls = []

    def never() -> bool:
        calls.append(1)
        return False

    assert spin_until(never, timeout_sec=30.0, max_iterations=5) is False
    assert len(calls) == 6  # once per iteration, and once more at the end


def test_spin_some_runs_what_is_ready(make_node, spin_some):
    node = make_node("we_common_test_guard")
    calls = []
    guard = node.create_guard_condition(lambda: calls.append(1))
    guard.trigger()
    spin_some(5)
    assert calls == [1]


def test_sim_clock_drives_the_timer_of_a_use_sim_time_node(
    make_node, sim_clock, spin_until, spin_some
):
    node = make_node(Counter, parameter_overrides=[Parameter("use_sim_time", value=True)])
    assert sim_clock.set(10.0)
    assert node.get_clock().now().nanoseconds == 10_000_000_000
    assert spin_until(lambda: node.ticks)
    ticks = len(node.ticks)
    assert sim_clock.advance(0.05)
    spin_some()
    assert len(node.ticks) == ticks  # half a period: no tick
    assert sim_clock.advance(0.05)
    assert spin_until(lambda: len(node.ticks) > ticks)
    assert node.ticks[ticks:] == [10_100_000_000]


def test_a_sim_clock_jump_of_several_periods_fires_a_timer_once(
    make_node, sim_clock, spin_until, spin_some
):
    node = make_node(Counter, parameter_overrides=[Parameter("use_sim_time", value=True)])
    assert sim_clock.set(1.0)
    assert spin_until(lambda: node.ticks)
    ticks = len(node.ticks)
    assert sim_clock.advance(0.3)  # three periods of the 0.1 s timer
    assert spin_until(lambda: len(node.ticks) > ticks)
    spin_some()  # a second firing for the jump would be ready now
    assert node.ticks[ticks:] == [1_300_000_000]
