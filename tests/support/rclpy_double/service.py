"""rclpy.service.Service (Jazzy): requests queue up until an executor runs the callback."""

from __future__ import annotations

import threading
from collections import deque

from .unimplemented import mark_unimplemented, module_getattr

__all__ = ["Service"]


class Service:
    def __init__(self, node, srv_type, srv_name: str, callback, callback_group, qos_profile):
        self._node = node
        self.srv_type = srv_type
        self.srv_name = node.resolve_service_name(srv_name)
        self.callback = callback
        self.callback_group = callback_group
        self.qos_profile = qos_profile
        self._requests: deque = deque()
        self._lock = threading.Lock()
        self._destroyed = False
        node.context._graph.add_service(self)

    @property
    def service_name(self) -> str:
        return self.srv_name

    def _enqueue(self, request, client, future) -> None:
        with self._lock:
            self._requests.append((request, client, future))

    def _is_ready(self) -> bool:
        return bool(self._requests) and not self._destroyed

    def _take(self):
        with self._lock:
            return self._requests.popleft() if self._requests else None

    def send_response(self, response, header) -> None:
        client, future = header
        client._enqueue_response(response, future)

    def destroy(self) -> None:
        if not self._destroyed:
            self._destroyed = True
            graph = self._node.context._graph
            graph.remove(graph.services, self)


mark_unimplemented(
    Service,
    ["handle", "configure_introspection", "destroy_when_not_in_use", "logger_name"],
    owner="rclpy.service.Service",
)

__getattr__ = module_getattr("rclpy.service", [])
