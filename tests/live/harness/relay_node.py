"""The relay (node ``we_relay``): a lossy, slow link for fault injection between two nodes.

Usage::

    python -m tests.live.harness.relay_node --ros-args -r __ns:=/teleop \\
        -p message_type:=geometry_msgs/msg/TwistStamped \\
        -r in:=human_twist_raw -r out:=human_twist -p drop_fraction:=0.3 -p delay_s:=0.1 -p seed:=1

It subscribes to ``in`` and republishes on ``out`` (remap both), any message type, as serialised
bytes (``raw=True``: the message, its stamp included, is passed on unchanged). What is lost and
when the rest comes out is decided by :class:`.relay.LinkModel` (seeded, independent
drops with probability ``drop_fraction``; every message ``delay_s`` late, order kept) on the
monotonic clock, so a delay is real time even under ``use_sim_time``. Delayed messages leave from a
thread of their own that sleeps until the next one is due, so the delay does not depend on the
executor's timers.

QoS: the subscription is best effort (it matches reliable and best-effort publishers) with a
queue of 100, so that the relay itself loses nothing in a burst; the publisher is reliable, depth
100 (it matches both kinds of subscribers). On shutdown it logs how many messages it relayed and
dropped. Exit status 1 when a parameter is refused.
"""

from __future__ import annotations

import threading
import time
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from we_bringup.errors import BringupError
from we_bringup.message_types import message_class
from we_common.node_main import spin_node

from .relay import MAX_DELAY_S, LinkModel, LinkSettings

__all__ = ["NODE_NAME", "RelayNode", "main"]

NODE_NAME = "we_relay"
QUEUE_DEPTH = 100
SUBSCRIPTION_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=QUEUE_DEPTH,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
PUBLISHER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=QUEUE_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def _descriptor(description: str, *, low=None, high=None, integer=False) -> ParameterDescriptor:
    desc = ParameterDescriptor(description=description, read_only=True)
    if integer:
        desc.integer_range = [IntegerRange(from_value=low, to_value=high, step=1)]
    elif low is not None:
        desc.floating_point_range = [FloatingPointRange(from_value=low, to_value=high, step=0.0)]
    return desc


class RelayNode(Node):
    """The ``we_relay`` node; keyword arguments go to ``rclpy.node.Node``.

    Raises :class:`BringupError` (an unknown message type, bad settings) or rclpy's parameter
    exceptions at construction.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        try:
            msgtype = self.declare_parameter(
                "message_type",
                "geometry_msgs/msg/TwistStamped",
                _descriptor("Type of the relayed topic (package/msg/Name)."),
            ).value
            settings = LinkSettings(
                drop_fraction=self.declare_parameter(
                    "drop_fraction",
                    0.0,
                    _descriptor("Share of messages lost, each independently.", low=0.0, high=1.0),
                ).value,
                delay_s=self.declare_parameter(
                    "delay_s",
                    0.0,
                    _descriptor("Delay of every message (s).", low=0.0, high=MAX_DELAY_S),
                ).value,
                seed=self.declare_parameter(
                    "seed",
                    0,
                    _descriptor("Seed of the drops.", low=0, high=2**31 - 1, integer=True),
                ).value,
            )
            msg_class = message_class(msgtype)
        except Exception:
            self.destroy_node()
            raise
        self._link: LinkModel[bytes] = LinkModel(settings)
        self._wake = threading.Condition()
        self._closing = False
        self._publisher = self.create_publisher(msg_class, "out", PUBLISHER_QOS)
        self._thread: threading.Thread | None = None
        if settings.delay_ns > 0:
            self._thread = threading.Thread(target=self._release_loop, daemon=True)
            self._thread.start()
        self.create_subscription(msg_class, "in", self._on_message, SUBSCRIPTION_QOS, raw=True)
        self.get_logger().info(
            f"relaying {msgtype} from {self.resolve_topic_name('in')} to "
            f"{self.resolve_topic_name('out')}: drop {settings.drop_fraction:g}, delay "
            f"{settings.delay_s:g} s, seed {settings.seed}"
        )

    @property
    def link(self) -> LinkModel[bytes]:
        return self._link

    def _on_message(self, data: bytes) -> None:
        with self._wake:
            now = time.monotonic_ns()
            if not self._link.offer(data, now):
                return
            if self._thread is not None:
                self._wake.notify()
                return
            for message in self._link.due(now):
                self._publisher.publish(message)

    def _release_loop(self) -> None:
        with self._wake:
            while not self._closing:
                now = time.monotonic_ns()
                for message in self._link.due(now):
                    self._publisher.publish(message)
                due = self._link.next_release_ns()
                self._wake.wait(None if due is None else max(due - time.monotonic_ns(), 0) / 1e9)

    def destroy_node(self) -> None:
        thread = getattr(self, "_thread", None)
        if thread is not None:
            with self._wake:
                self._closing = True
                self._wake.notify()
            thread.join(timeout=5.0)
        link = getattr(self, "_link", None)
        if link is not None:
            counts = link.counts
            self.get_logger().info(
                f"relayed {counts.released} of {counts.received} messages (dropped "
                f"{counts.dropped}, {counts.in_flight} still delayed)"
            )
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Console script: spin the relay until shutdown, as every node of the project does
    (``we_common.node_main.spin_node``: SIGINT ends the spin in this thread, so no signal thread
    shuts the context down under the executor); status 1 when a parameter is refused."""
    return spin_node(RelayNode, name=NODE_NAME, refused=(BringupError,), args=args)


if __name__ == "__main__":
    raise SystemExit(main())
