"""rclpy.client.Client (Jazzy): ``call_async`` returns a Future that the client's executor
completes when it takes the response; ``call`` blocks until another thread spins it."""

from __future__ import annotations

import threading
import time as _walltime
from collections import deque

from .task import Future
from .unimplemented import mark_unimplemented, module_getattr

__all__ = ["Client"]


class Client:
    def __init__(self, node, srv_type, srv_name: str, qos_profile, callback_group) -> None:
        self._node = node
        self.context = node.context
        self.srv_type = srv_type
        self.srv_name = node.resolve_service_name(srv_name)
        self.qos_profile = qos_profile
        self.callback_group = callback_group
        self._responses: deque = deque()
        self._pending: set = set()
        self._lock = threading.Lock()
        self._destroyed = False
        node.context._graph.add_client(self)

    @property
    def service_name(self) -> str:
        return self.srv_name

    def call_async(self, request) -> Future:
        if not isinstance(request, self.srv_type.Request):
            raise TypeError(f"Expected {self.srv_type.Request}, got {type(request)}")
        future = Future()
        service = self.context._graph.find_service(self)
        with self._lock:
            self._pending.add(future)
        future.add_done_callback(self._forget)
        if service is not None:
            service._enqueue(request, self, future)
            self.context._graph.wake()
        # Without a server the request is lost, as with DDS: the future never completes.
        return future

    def call(self, request, timeout_sec: float | None = None):
        """Blocks until the response arrives; another thread must spin this client's node."""
        future = self.call_async(request)
        if not future._wait(timeout_sec):
            future.cancel()
            return None
        return future.result()

    def _forget(self, future: Future) -> None:
        with self._lock:
            self._pending.discard(future)

    def remove_pending_request(self, future: Future) -> None:
        future.cancel()

    def _enqueue_response(self, response, future: Future) -> None:
        with self._lock:
            self._responses.append((response, future))
        self.context._graph.wake()

    def _is_ready(self) -> bool:
        return bool(self._responses) and not self._destroyed

    def _take(self):
        with self._lock:
            return self._responses.popleft() if self._responses else None

    def service_is_ready(self) -> bool:
        return self.context._graph.find_service(self) is not None

    def wait_for_service(self, timeout_sec: float | None = None) -> bool:
        deadline = None if timeout_sec is None else _walltime.monotonic() + timeout_sec
        while self.context.ok() and not self.service_is_ready():
            remaining = None if deadline is None else deadline - _walltime.monotonic()
            if remaining is not None and remaining <= 0:
                return False
            self.context._graph.wait(0.1 if remaining is None else min(0.1, remaining))
        return self.service_is_ready()

    def destroy(self) -> None:
        if not self._destroyed:
            self._destroyed = True
            graph = self.context._graph
            graph.remove(graph.clients, self)


mark_unimplemented(
    Client,
    ["handle", "configure_introspection", "destroy_when_not_in_use"],
    owner="rclpy.client.Client",
)

__getattr__ = module_getattr("rclpy.client", [])
