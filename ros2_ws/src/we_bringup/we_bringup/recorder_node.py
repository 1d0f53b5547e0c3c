"""``we_record``: the topics of a namespace recorded, as received, into a rosbag2 mcap bag.

Usage::

    we_record OUTPUT_BAG [--topic NAME ...] [--poll-interval S] --ros-args -r __ns:=/teleop

Without ``--topic`` it records every topic published in its namespace (default ``/teleop``; with
``-r __ns:=/`` every topic) plus ``/clock``, ``/diagnostics`` and ``/joint_states``, looking at the
graph every ``--poll-interval`` s (0.5) so that topics which appear later are recorded from then
on; with ``--topic`` (repeatable; relative names resolve under the namespace) only those. What is
recorded and with what QoS is decided by :class:`we_bringup.recording.TopicTracker`: the QoS
follows the publishers (best effort if any publisher is, transient local if all are); a topic of
a type the Jazzy typestore or this install does not know is skipped with one warning.

Messages are taken as serialised CDR bytes (``raw=True``) and written unchanged, each with the
recorder's receive time (its node clock; ``-p use_sim_time:=true`` records on ``/clock``) as log
time. The bag is written in a hidden directory beside ``OUTPUT_BAG`` and renamed into place when
the recorder stops on SIGINT or SIGTERM; it then prints ``recorded N messages on K topics to
OUTPUT_BAG`` and exits 0. Exit 1 (one ``we_record: error:`` line) when the output exists or its
directory does not, or a ``--topic`` name is invalid; 2 for a usage error.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from functools import partial
from pathlib import Path
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from we_bags.bag_io import BagWriter
from we_filter.errors import WEFilterError

from we_bringup.errors import BringupError
from we_bringup.message_types import message_class, type_problem
from we_bringup.recording import (
    DEFAULT_NAMESPACE,
    PublisherInfo,
    QosChoice,
    TopicTracker,
    resolve_topic,
)
from we_bringup.stop_signal import POLL_S, StopFlag

__all__ = ["PROG", "RecorderNode", "main", "parse_args"]

PROG = "we_record"
NODE_NAME = "we_record"
QUEUE_DEPTH = 100  # a burst (or a slow disk) must not drop messages


def _qos(choice: QosChoice) -> QoSProfile:
    return QoSProfile(
        depth=QUEUE_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE
        if choice.reliable
        else ReliabilityPolicy.BEST_EFFORT,
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL
            if choice.transient_local
            else DurabilityPolicy.VOLATILE
        ),
    )


class RecorderNode(Node):
    """Subscribes to what :class:`TopicTracker` selects and writes it into ``bag`` (open).

    Keyword arguments go to ``rclpy.node.Node`` (namespace defaults to ``/teleop``).
    """

    def __init__(
        self,
        bag: BagWriter,
        topics: Sequence[str] = (),
        poll_interval_s: float = 0.5,
        **kwargs: Any,
    ) -> None:
        kwargs.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__(NODE_NAME, **kwargs)
        self._bag = bag
        self._tracker = TopicTracker(self.get_namespace(), type_problem, tuple(topics))
        self._recording_subs: dict[str, Any] = {}
        self._write_failed = False
        # Steady time: the graph is polled even while a simulated /clock stands still.
        self.create_timer(
            poll_interval_s, self.poll_graph, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        self.poll_graph()

    @property
    def recorded_topics(self) -> dict[str, str]:
        """Topic to type of every topic subscribed so far."""
        return self._tracker.recorded

    def missing_topics(self) -> list[str]:
        """``--topic`` names not recorded (no publisher seen, or skipped)."""
        return self._tracker.missing_explicit()

    def poll_graph(self) -> None:
        """Subscribe to wanted topics that appeared and re-subscribe those whose QoS changed."""
        graph: dict[str, list[PublisherInfo]] = {}
        for topic, _types in self.get_topic_names_and_types():
            if not self._tracker.wanted(topic):
                continue
            graph[topic] = [
                PublisherInfo(
                    info.topic_type,
                    reliable=info.qos_profile.reliability == ReliabilityPolicy.RELIABLE,
                    transient_local=info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL,
                )
                for info in self.get_publishers_info_by_topic(topic)
            ]
        update = self._tracker.update(graph)
        for warning in update.warnings:
            self.get_logger().warning(warning)
        for sub in update.subscribe:
            old = self._recording_subs.pop(sub.topic, None)
            if old is not None:
                self.destroy_subscription(old)
            if sub.new:
                self._bag.add_topic(sub.topic, sub.msgtype)
            self._recording_subs[sub.topic] = self.create_subscription(
                message_class(sub.msgtype),
                sub.topic,
                partial(self._on_message, sub.topic),
                _qos(sub.qos),
                raw=True,
            )
            self.get_logger().info(f"recording {sub.topic} [{sub.msgtype}] ({sub.qos.describe()})")

    def _on_message(self, topic: str, data: bytes) -> None:
        # Log time 0 (sim time before the first /clock) is an ordinary time for the mcap library.
        now = self.get_clock().now().nanoseconds
        try:
            self._bag.write_raw(topic, now, data)
        except (WEFilterError, OSError) as err:
            if not self._write_failed:
                self.get_logger().error(f"cannot write to the bag, dropping messages: {err}")
            self._write_failed = True


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    """The non-ROS arguments; a usage error exits with status 2."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Record the topics of a namespace (or the given ones) into a rosbag2 mcap bag.",
        epilog="ROS arguments after --ros-args, e.g. -r __ns:=/teleop, -p use_sim_time:=true",
    )
    parser.add_argument("output_bag", type=Path, help="new bag directory (must not exist)")
    parser.add_argument(
        "--topic",
        action="append",
        default=[],
        metavar="NAME",
        help="record only this topic (repeatable; relative names go under the namespace)",
    )
    parser.add_argument(
        "--poll-interval",
        type=float,
        default=0.5,
        metavar="S",
        help="seconds between looks at the graph for new topics (default 0.5)",
    )
    ns = parser.parse_args(list(argv))
    if not ns.poll_interval > 0.0:
        parser.error(f"--poll-interval must be positive, got {ns.poll_interval}")
    return ns


def main(args: Sequence[str] | None = None) -> int:
    """Console script; ``args`` are the command-line arguments after the program name."""
    argv = [PROG, *(sys.argv[1:] if args is None else args)]
    opts = parse_args(remove_ros_args(argv)[1:])
    stop = StopFlag.install()
    try:
        for name in opts.topic:  # refuse a bad name before anything is created
            resolve_topic(name, DEFAULT_NAMESPACE)
        with BagWriter(opts.output_bag, {}) as bag:
            _record(bag, opts, argv, stop)
    except (BringupError, WEFilterError) as err:
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return 1
    print(
        f"recorded {sum(bag.counts.values())} messages on {len(bag.counts)} topics to "
        f"{opts.output_bag}",
        flush=True,
    )
    return 0


def _record(bag: BagWriter, opts: argparse.Namespace, argv: list[str], stop: StopFlag) -> None:
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = RecorderNode(bag, opts.topic, opts.poll_interval)
        while not stop and rclpy.ok():
            rclpy.spin_once(node, timeout_sec=POLL_S)
    finally:
        if node is not None:
            for topic in node.missing_topics():
                node.get_logger().warning(f"--topic {topic} was never recorded (no publisher)")
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
