"""Helpers of the live tests: the probe node, the pipeline's parameters, what flowing means.

The processes are started through ``we_bringup.runner`` (``prepare`` + ``ProcessGroup``), the
code ``we_pipeline`` and ``make pipeline`` run, in this test run's isolated DDS domain (tests/
conftest.py imports ``we_common.testing``, which isolates ``os.environ``; the runner keeps an
inherited domain). Only the processes a fixture started are ever signalled, by their process id.

:class:`Probe` is an rclpy node in the test process that subscribes to the pipeline's topics and
keeps every message with its receive time (``time.time_ns()``, the clock the nodes stamp with);
an executor spins it in a thread. Every wait is bounded (``Probe.wait_until``).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from we_bringup.runner import ProcessGroup
from we_bringup.video import default_hands_dir
from we_filter.parameters import PARAMETERS as FILTER_PARAMETERS

from .harness.fault_matrix import parameters_of

NAMESPACE = "/teleop"
STARTUP_TIMEOUT_S = 90.0  # MediaPipe and PyBullet start in a few seconds; a loaded 2-core machine
HANDS = default_hands_dir()
NEEDS_HANDS = pytest.mark.skipif(
    HANDS is None,
    reason="the hand photographs ../shared/data/hands/four (beside the repository) are absent: "
    "the video has no hand for MediaPipe to track",
)
NO_HAND = (
    "the generated hand video shows no hand (../shared/data/hands/four absent, or no hand found "
    "in it): hand_tracker publishes no human_twist while no hand is tracked, so there is no "
    "operator input to filter"
)


@dataclass(frozen=True, slots=True)
class Received:
    """A message and the time the probe received it (ns, system clock)."""

    t_ns: int
    msg: Any

    @property
    def stamp_ns(self) -> int:
        return int(self.msg.header.stamp.sec) * 1_000_000_000 + int(self.msg.header.stamp.nanosec)


def twist_values(msg: Any) -> tuple[float, ...]:
    t = msg.twist
    return (t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z)


def is_zero_twist(msg: Any) -> bool:
    return all(v == 0.0 for v in twist_values(msg))


class Probe:
    """Subscribes to ``topics`` (name -> message class) under the namespace and keeps what
    arrives; :meth:`close` stops the spin thread and the node."""

    def __init__(self, topics: dict[str, type]) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile

        self._context = Context()
        rclpy.init(context=self._context)
        self.node = rclpy.create_node("live_probe", namespace=NAMESPACE, context=self._context)
        self._lock = threading.Lock()
        self._received: dict[str, list[Received]] = {topic: [] for topic in topics}
        for topic, msg_type in topics.items():
            self.node.create_subscription(
                msg_type, topic, self._keeper(topic), QoSProfile(depth=500)
            )
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _keeper(self, topic: str) -> Callable[[Any], None]:
        store = self._received[topic]

        def keep(msg: Any) -> None:
            stamp = time.time_ns()
            with self._lock:
                store.append(Received(stamp, msg))

        return keep

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        try:
            while self._context.ok():
                self._executor.spin_once(timeout_sec=0.05)
        except ExternalShutdownException:
            pass

    def messages(
        self, topic: str, since_ns: int = 0, until_ns: int | None = None
    ) -> list[Received]:
        """What arrived on ``topic`` in ``[since_ns, until_ns]`` (receive times)."""
        with self._lock:
            items = list(self._received[topic])
        return [r for r in items if r.t_ns >= since_ns and (until_ns is None or r.t_ns <= until_ns)]

    def wait_until(self, predicate: Callable[[], bool], timeout_s: float) -> bool:
        """Poll ``predicate`` every 20 ms until it holds or ``timeout_s`` passes; its value."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if predicate():
                return True
            time.sleep(0.02)
        return bool(predicate())

    def flowing(self, topic: str, min_count: int, within_s: float = 1.0) -> bool:
        """Whether ``min_count`` messages arrived on ``topic`` in the last ``within_s``."""
        return len(self.messages(topic, time.time_ns() - int(within_s * 1e9))) >= min_count

    def close(self) -> None:
        import rclpy

        rclpy.try_shutdown(context=self._context)
        self._thread.join(timeout=5.0)
        self._executor.shutdown()
        self.node.destroy_node()


def filter_parameters(group: ProcessGroup) -> dict:
    """The we_filter node's start-up parameters in ``group``."""
    defaults = {spec.name: spec.default for spec in FILTER_PARAMETERS}
    return parameters_of(group.commands["we_filter"], defaults)


def pipeline_messages() -> dict[str, type]:
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from std_msgs.msg import Bool, Float64MultiArray

    return {
        "human_twist": TwistStamped,
        "robot_twist": TwistStamped,
        "filtered_twist": TwistStamped,
        "filter_debug": Float64MultiArray,  # published only for real filter steps
        "ee_pose": PoseStamped,
        "hand_tracked": Bool,
    }


@dataclass
class LivePipeline:
    """The four nodes running (``group``) and the probe watching them."""

    group: ProcessGroup
    probe: Probe
    out: Path

    def wait_flowing(self, timeout_s: float = STARTUP_TIMEOUT_S) -> None:
        """Fail unless human, robot and filtered twists and real filter steps all flow."""
        ok = self.probe.wait_until(
            lambda: all(
                self.probe.flowing(topic, 10)
                for topic in ("human_twist", "robot_twist", "filtered_twist", "filter_debug")
            ),
            timeout_s,
        )
        if not ok:
            counts = {t: len(self.probe.messages(t)) for t in pipeline_messages()}
            pytest.fail(
                f"the pipeline did not flow within {timeout_s} s (received: {counts}; exited: "
                f"{self.group.exited()}; logs in {self.group.log_dir})"
            )
