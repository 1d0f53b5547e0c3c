"""rclpy.subscription.Subscription (Jazzy): a queue of received messages, depth per QoS."""

from __future__ import annotations

import threading
from collections import deque

from .unimplemented import mark_unimplemented, module_getattr

__all__ = ["Subscription"]


class Subscription:
    def __init__(
        self, node, msg_type, topic: str, callback, callback_group, qos_profile, raw: bool
    ) -> None:
        self._node = node
        self.msg_type = msg_type
        self.topic = topic
        self._topic_name = node.resolve_topic_name(topic)
        self.callback = callback
        self.callback_group = callback_group
        self.qos_profile = qos_profile
        self.raw = raw
        self.event_handlers: list = []
        self._queue: deque = deque(maxlen=qos_profile._effective_depth())
        self._lock = threading.Lock()
        self._destroyed = False
        node.context._graph.add_subscription(self)

    @property
    def topic_name(self) -> str:
        return self._topic_name

    def _enqueue(self, message) -> None:
        with self._lock:
            self._queue.append(message)

    def _is_ready(self) -> bool:
        return bool(self._queue) and not self._destroyed

    def _take(self):
        with self._lock:
            message = self._queue.popleft() if self._queue else None
        if message is not None and self.raw:
            from .serialization import serialize_message

            return serialize_message(message)
        return message

    def destroy(self) -> None:
        if not self._destroyed:
            self._destroyed = True
            graph = self._node.context._graph
            graph.remove(graph.subscriptions, self)


mark_unimplemented(
    Subscription,
    ["handle", "get_publisher_count", "destroy_when_not_in_use"],
    owner="rclpy.subscription.Subscription",
)

__getattr__ = module_getattr("rclpy.subscription", [])
