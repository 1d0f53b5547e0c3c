"""``we_bag_play``: a rosbag2 bag published with its recorded timing, message bytes unchanged.

Usage::

    we_bag_play INPUT_BAG [--rate R] [--topics NAME ...] [--start-delay S]
                [--wait-for-subscribers S] [--clock HZ] [--hold S] --ros-args -r __ns:=/teleop

Each message's stored CDR bytes are published as they are, in recorded order, at its recorded log
time relative to the first message, divided by ``--rate`` (:class:`we_bringup.playback.Schedule`).
Names: a recorded ``/ns/rest`` is published as ``rest`` under the player's namespace (default
``/teleop``, so the project's bags play under their recorded names), a one-segment name such as
``/clock`` unchanged; ``--topics`` takes recorded names (see :mod:`we_bringup.playback`).
Publishers are reliable and volatile (depth 100), which every reliable or best-effort, volatile
subscriber matches (a transient-local subscriber does not).

Before the first message the player waits until every publisher has a matched subscriber, at
most ``--wait-for-subscribers`` s (5; 0: do not wait), so that the first messages are not lost
to DDS discovery, then ``--start-delay`` s (0). ``--clock HZ`` publishes the bag time on
``/clock`` at HZ and before each message (a recorded ``/clock`` is then not played);
``--hold S`` keeps the player (and that clock) running S s of bag time after the last message, so
that timers of a node on ``use_sim_time`` can fire. At the end, or on SIGINT/SIGTERM, it prints
``played N messages on K topics from INPUT_BAG`` and exits 0. Exit 1 (one ``we_bag_play:
error:`` line) for a missing or unreadable bag, a ``--topics`` name the bag lacks or whose type
cannot be published, or a bag with nothing playable; 2 for a usage error.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.time import Time
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock
from we_bags.bag_io import BagRecord, bag_topics, read_bag
from we_filter.errors import WEFilterError

from we_bringup.errors import BringupError
from we_bringup.message_types import message_class
from we_bringup.playback import Schedule, playback_name, select_topics
from we_bringup.recording import DEFAULT_NAMESPACE
from we_bringup.stop_signal import POLL_S, StopFlag

__all__ = ["PROG", "BagPlayerNode", "main", "parse_args", "play"]

PROG = "we_bag_play"
NODE_NAME = "we_bag_play"
CLOCK_TOPIC = "/clock"
PUBLISHER_QOS = QoSProfile(
    depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE
)
ACK_TIMEOUT_S = 1.0  # at the end: time for reliable subscribers to take the last messages


class BagPlayerNode(Node):
    """One publisher per recorded topic in ``topics`` (recorded name to type), optionally one on
    ``/clock``. Keyword arguments go to ``rclpy.node.Node`` (namespace defaults to ``/teleop``)."""

    def __init__(self, topics: Mapping[str, str], *, clock: bool = False, **kwargs: Any) -> None:
        kwargs.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__(NODE_NAME, **kwargs)
        self._players = {
            recorded: self.create_publisher(
                message_class(msgtype), playback_name(recorded), PUBLISHER_QOS
            )
            for recorded, msgtype in topics.items()
        }
        self._clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, 10) if clock else None

    def topic_names(self) -> dict[str, str]:
        """Recorded name to the name it is published under."""
        return {recorded: pub.topic_name for recorded, pub in self._players.items()}

    def unmatched(self) -> list[str]:
        """Published names that have no matched subscriber yet."""
        pubs = list(self._players.values())
        if self._clock_pub is not None:
            pubs.append(self._clock_pub)
        return sorted(p.topic_name for p in pubs if p.get_subscription_count() == 0)

    def publish_raw(self, recorded: str, data: bytes) -> None:
        self._players[recorded].publish(data)

    def publish_clock(self, bag_ns: int) -> None:
        if self._clock_pub is not None:
            self._clock_pub.publish(Clock(clock=Time(nanoseconds=bag_ns).to_msg()))

    def wait_for_acks(self, timeout_s: float) -> None:
        """Give reliable subscribers up to ``timeout_s`` s to acknowledge what was published."""
        deadline = time.monotonic() + timeout_s
        for pub in self._players.values():
            remaining = max(deadline - time.monotonic(), 0.0)
            pub.wait_for_all_acked(Duration(nanoseconds=round(remaining * 1e9)))


def play(
    node: BagPlayerNode,
    records: Iterator[BagRecord],
    *,
    rate: float = 1.0,
    clock_hz: float = 0.0,
    hold_s: float = 0.0,
    stop: StopFlag | None = None,
) -> dict[str, int]:
    """Publish ``records`` on ``node`` with their recorded timing; messages played per topic.

    Stops early, between messages, when ``stop`` is set.
    """
    stop = StopFlag() if stop is None else stop
    played: dict[str, int] = {}
    first = next(records, None)
    if first is None:
        return played
    schedule = Schedule(first.log_time_ns, time.monotonic(), rate)
    period = 1.0 / clock_hz if clock_hz > 0.0 else None
    next_tick = schedule.start_s
    last_clock = first.log_time_ns

    def wait_until(due_s: float, next_log_ns: int | None) -> bool:
        """Sleep until ``due_s``, publishing /clock ticks meanwhile; False when stopped."""
        nonlocal next_tick, last_clock
        while not stop:
            now = time.monotonic()
            if period is not None and now >= next_tick:
                last_clock = schedule.clock_ns(now, last_clock, next_log_ns)
                node.publish_clock(last_clock)
                next_tick = max(next_tick + period, now)
            if now >= due_s:
                return True
            wake = due_s if period is None else min(due_s, next_tick)
            stop.sleep(min(wake - now, POLL_S))
        return False

    record: BagRecord | None = first
    while record is not None:
        if not wait_until(schedule.due_s(record.log_time_ns), record.log_time_ns):
            return played
        if period is not None:
            last_clock = max(last_clock, record.log_time_ns)
            node.publish_clock(last_clock)
        node.publish_raw(record.topic, record.msg)
        played[record.topic] = played.get(record.topic, 0) + 1
        last_log = record.log_time_ns
        record = next(records, None)
    if hold_s > 0.0:
        wait_until(schedule.due_s(last_log + round(hold_s * 1e9)), None)
    return played


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    """The non-ROS arguments; a usage error exits with status 2."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Publish a rosbag2 bag's messages with their recorded timing.",
        epilog="ROS arguments after --ros-args, e.g. -r __ns:=/teleop (recorded /ns/x -> <ns>/x)",
    )
    parser.add_argument("input_bag", type=Path, help="rosbag2 directory (mcap or sqlite3)")
    parser.add_argument("--rate", type=float, default=1.0, help="playback speed factor (1.0)")
    parser.add_argument(
        "--topics", nargs="+", default=None, metavar="NAME", help="recorded names to play (all)"
    )
    parser.add_argument(
        "--start-delay", type=float, default=0.0, metavar="S", help="seconds before playing (0)"
    )
    parser.add_argument(
        "--wait-for-subscribers",
        type=float,
        default=5.0,
        metavar="S",
        help="wait at most S s for every topic to have a matched subscriber (5; 0: no wait)",
    )
    parser.add_argument(
        "--clock",
        type=float,
        default=0.0,
        metavar="HZ",
        help="publish the bag time on /clock at HZ and before each message (off)",
    )
    parser.add_argument(
        "--hold",
        type=float,
        default=0.0,
        metavar="S",
        help="keep running (and publishing /clock) S s of bag time after the last message (0)",
    )
    ns = parser.parse_args(list(argv))
    if not ns.rate > 0.0:
        parser.error(f"--rate must be positive, got {ns.rate}")
    for flag in ("start_delay", "wait_for_subscribers", "clock", "hold"):
        if not getattr(ns, flag) >= 0.0:
            parser.error(f"--{flag.replace('_', '-')} must be >= 0, got {getattr(ns, flag)}")
    return ns


def _playable(opts: argparse.Namespace, warn: list[str]) -> dict[str, str]:
    """The topics to play; unknown types are refused when named, skipped otherwise."""
    topics = select_topics(bag_topics(opts.input_bag), opts.topics)
    if opts.clock > 0.0 and topics.pop(CLOCK_TOPIC, None) is not None:
        warn.append(f"not playing the recorded {CLOCK_TOPIC}: --clock publishes the bag time")
    playable = {}
    for topic, msgtype in topics.items():
        try:
            message_class(msgtype)
        except BringupError as err:
            if opts.topics:
                raise BringupError(f"cannot play {topic}: {err}") from err
            warn.append(f"not playing {topic}: {err}")
            continue
        playable[topic] = msgtype
    if not playable:
        raise BringupError(f"bag {str(opts.input_bag)!r} has no topic this player can publish")
    return playable


def main(args: Sequence[str] | None = None) -> int:
    """Console script; ``args`` are the command-line arguments after the program name."""
    argv = [PROG, *(sys.argv[1:] if args is None else args)]
    opts = parse_args(remove_ros_args(argv)[1:])
    stop = StopFlag.install()
    warnings: list[str] = []
    try:
        topics = _playable(opts, warnings)
        played = _run(opts, argv, topics, warnings, stop)
    except (BringupError, WEFilterError) as err:
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return 1
    print(
        f"played {sum(played.values())} messages on {len(played)} topics from {opts.input_bag}",
        flush=True,
    )
    return 0


def _run(
    opts: argparse.Namespace,
    argv: list[str],
    topics: dict[str, str],
    warnings: list[str],
    stop: StopFlag,
) -> dict[str, int]:
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = BagPlayerNode(topics, clock=opts.clock > 0.0)
        log = node.get_logger()
        for warning in warnings:
            log.warning(warning)
        start = time.monotonic()
        while node.unmatched() and time.monotonic() < start + opts.wait_for_subscribers:
            if stop.sleep(0.01):
                return {}
        if unmatched := node.unmatched():
            log.warning(f"playing without a matched subscriber on: {', '.join(unmatched)}")
        elif opts.wait_for_subscribers > 0.0:
            log.info(f"every topic has a subscriber ({time.monotonic() - start:.2f} s)")
        if stop.sleep(opts.start_delay):
            return {}
        records = read_bag(opts.input_bag, topics, deserialize=False)
        played = play(
            node, records, rate=opts.rate, clock_hz=opts.clock, hold_s=opts.hold, stop=stop
        )
        ack_start = time.monotonic()
        node.wait_for_acks(ACK_TIMEOUT_S)
        log.debug(f"acknowledged in {time.monotonic() - ack_start:.2f} s")
        return played
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
