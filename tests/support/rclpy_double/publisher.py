"""rclpy.publisher.Publisher (Jazzy) on the in-memory graph."""

from __future__ import annotations

import copy
from collections import deque

from .unimplemented import mark_unimplemented, module_getattr

__all__ = ["Publisher"]


class Publisher:
    def __init__(self, node, msg_type, topic: str, qos_profile, *, callback_group=None) -> None:
        self._node = node
        self.msg_type = msg_type
        self.topic = topic
        self._topic_name = node.resolve_topic_name(topic)
        self.qos_profile = qos_profile
        self.callback_group = callback_group
        self.event_handlers: list = []
        self._graph = node.context._graph
        self._history: deque = deque(maxlen=qos_profile._effective_depth())
        self._destroyed = False
        self._graph.add_publisher(self)

    @property
    def topic_name(self) -> str:
        return self._topic_name

    def publish(self, msg) -> None:
        if self._destroyed:
            raise RuntimeError(f"publisher on '{self._topic_name}' has been destroyed")
        if isinstance(msg, bytes | bytearray):
            from .serialization import deserialize_message

            msg = deserialize_message(bytes(msg), self.msg_type)
        if not isinstance(msg, self.msg_type):
            raise TypeError(
                f"Expected {self.msg_type.__module__}.{self.msg_type.__name__}, " f"got {type(msg)}"
            )
        if not self._node.context.ok():
            raise RuntimeError("publish() after the context was shut down")
        if self.qos_profile._is_transient_local():
            self._history.append(copy.deepcopy(msg))
        self._graph.deliver(self, msg)

    def get_subscription_count(self) -> int:
        return self._graph.count(self._graph.subscriptions, self._topic_name)

    def destroy(self) -> None:
        if not self._destroyed:
            self._destroyed = True
            self._graph.remove(self._graph.publishers, self)


mark_unimplemented(
    Publisher,
    ["handle", "assert_liveliness", "wait_for_all_acked", "get_logger_name"],
    owner="rclpy.publisher.Publisher",
)

__getattr__ = module_getattr("rclpy.publisher", [])
