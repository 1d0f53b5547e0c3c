"""The fault matrix's node in its own process: it records what the pipeline publishes and plays
the parts a fault case needs (an operator, a planner, a simulated ``/clock``).

:class:`FaultProbeNode` subscribes to the topics it is given (relative names resolve under its
namespace, ``/teleop`` in the matrix) and keeps, for every message, its receive time
(``time.time_ns()``, the system clock the nodes stamp with when they are not on simulated time)
and what the topic's converter makes of it: a topic with a converter is subscribed as serialised
bytes (``raw=True``) and keeps ``convert(receipt_ns, data)``, one without keeps the message.
Reading a few fields out of the bytes costs microseconds where building the message costs tens,
and keeping numbers instead of thousands of message objects keeps the garbage collector's pauses
short: at a 1 kHz burst a slow or paused recorder falls behind, loses what the publisher's
history no longer holds, and looks, by its receive times, as if the pipeline had paused.
:meth:`FaultProbeNode.publisher` adds a publisher. :mod:`.fault_matrix` spins the node
on a thread of its own (its own ``rclpy`` context) and publishes from other threads.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Collection, Mapping
from functools import partial
from typing import Any

from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

__all__ = ["NODE_NAME", "RECORD_DEPTH", "FaultProbeNode"]

NODE_NAME = "we_fault_probe"
RECORD_DEPTH = 1000  # a 1 kHz burst must not overflow the queue while the thread is busy


Converter = Callable[[int, Any], Any]


class FaultProbeNode(Node):
    """Records ``record`` (topic name to message class), each topic through its converter of
    ``convert`` if it has one; keyword arguments go to ``Node``.

    Subscriptions are reliable. A topic of ``best_effort`` has a second, best-effort
    subscription, kept apart (:meth:`received` with ``best_effort=True``): it sees what a
    best-effort subscriber (the filter, on its inputs) sees, when it sees it, while a reliable one
    waits for a lost sample to be sent again and holds back the ones after it meanwhile.
    """

    def __init__(
        self,
        record: Mapping[str, type],
        convert: Mapping[str, Converter] | None = None,
        best_effort: Collection[str] = (),
        **kwargs: Any,
    ) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self._lock = threading.Lock()
        self._received: dict[tuple[str, bool], list[tuple[int, Any]]] = {}
        converters = dict(convert or {})
        for topic, msg_class in record.items():
            for unreliable in (False, True) if topic in best_effort else (False,):
                self._received[(topic, unreliable)] = []
                keep = partial(self._keep, (topic, unreliable), converters.get(topic))
                qos = QoSProfile(depth=RECORD_DEPTH)
                if unreliable:
                    qos.reliability = ReliabilityPolicy.BEST_EFFORT
                raw = topic in converters
                self.create_subscription(msg_class, topic, keep, qos, raw=raw)

    def _keep(self, key: tuple[str, bool], convert: Converter | None, msg: Any) -> None:
        receipt = time.time_ns()
        value = msg if convert is None else convert(receipt, msg)
        with self._lock:
            self._received[key].append((receipt, value))

    def received(
        self, topic: str, since_ns: int = 0, *, best_effort: bool = False
    ) -> list[tuple[int, Any]]:
        """``(receive time ns, converted message)`` of ``topic`` received at or after
        ``since_ns`` by its reliable subscription (its best-effort one: ``best_effort``)."""
        with self._lock:
            items = list(self._received[(topic, best_effort)])
        return [item for item in items if item[0] >= since_ns]

    def counts(self) -> dict[str, int]:
        """Messages received so far, per recorded topic (its reliable subscription)."""
        with self._lock:
            return {
                topic: len(items) for (topic, extra), items in self._received.items() if not extra
            }

    def publisher(self, msg_class: type, topic: str, depth: int = 10) -> Any:
        """A reliable, volatile publisher of ``msg_class`` on ``topic``."""
        return self.create_publisher(msg_class, topic, QoSProfile(depth=depth))
