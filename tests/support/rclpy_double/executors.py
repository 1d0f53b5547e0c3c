"""rclpy.executors (Jazzy): Executor, SingleThreadedExecutor, MultiThreadedExecutor.

Callbacks run only inside ``spin*`` calls, one ready entity per ``spin_once``, in rclpy's order
(per node: timers, subscriptions, clients, services), the batch of one wait worked off before
waiting again. A subscription takes one message at a time. An exception raised by a callback
propagates out of ``spin_once``, as in rclpy; a context shut down while waiting raises
``ExternalShutdownException``. The MultiThreadedExecutor runs its callbacks one after another
in the spinning thread: the order differs from a thread pool, the semantics a test can rely on
(no callback runs outside spin, every ready callback runs) do not.
"""

# ruff: noqa: N818  (rclpy's own exception names)

from __future__ import annotations

import threading
import time as _walltime

from .task import Future
from .unimplemented import mark_unimplemented, module_getattr

__all__ = [
    "ConditionReachedException",
    "Executor",
    "ExternalShutdownException",
    "MultiThreadedExecutor",
    "ShutdownException",
    "SingleThreadedExecutor",
    "TimeoutException",
]


class ExternalShutdownException(Exception):
    """Context has been shutdown."""


class ShutdownException(Exception):
    """Signal that executor was shut down."""


class TimeoutException(Exception):
    """Signal that a timeout occurred."""


class ConditionReachedException(Exception):
    """Future has been completed."""


class Executor:
    def __init__(self, *, context=None) -> None:
        from .utilities import get_default_context

        self._context = get_default_context() if context is None else context
        self._nodes: list = []
        self._nodes_lock = threading.RLock()
        self._is_shutdown = False
        self._batch: list = []
        self._context.on_shutdown(self.wake)

    @property
    def context(self):
        return self._context

    def add_node(self, node) -> bool:
        with self._nodes_lock:
            if node in self._nodes:
                return False
            self._nodes.append(node)
            node.executor = self
        self.wake()
        return True

    def remove_node(self, node) -> None:
        with self._nodes_lock:
            if node in self._nodes:
                self._nodes.remove(node)
                node._executor_weakref = None
        self.wake()

    def get_nodes(self) -> list:
        with self._nodes_lock:
            return list(self._nodes)

    def wake(self) -> None:
        self._context._graph.wake()

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        self._is_shutdown = True
        with self._nodes_lock:
            for node in list(self._nodes):
                node._executor_weakref = None
            self._nodes = []
        self.wake()
        return True

    def create_task(self, callback, *args, **kwargs) -> Future:
        from .unimplemented import DoubleNotImplementedError

        raise DoubleNotImplementedError("rclpy.executors.Executor.create_task")

    # -- waiting -----------------------------------------------------------------------------
    def _collect_ready(self) -> list:
        ready = []
        for node in self.get_nodes():
            ready += [("timer", t, node) for t in node._timers if t.is_ready()]
            ready += [("sub", s, node) for s in node._subscriptions if s._queue]
            ready += [("client", c, node) for c in node._clients if c._responses]
            ready += [("service", s, node) for s in node._services if s._requests]
        return ready

    def _wall_wait_hint(self) -> float | None:
        hints = [
            h
            for node in self.get_nodes()
            for t in list(node._timers)
            if (h := t._wall_seconds_until_ready()) is not None
        ]
        return min(hints) if hints else None

    def _next_work(self, timeout_sec: float | None, condition=lambda: False):
        """Return one ready (kind, entity, node), or None on timeout; raise on shutdown."""
        if timeout_sec is not None and timeout_sec < 0:
            timeout_sec = None
        deadline = None if timeout_sec is None else _walltime.monotonic() + timeout_sec
        graph = self._context._graph
        while True:
            if self._is_shutdown:
                raise ShutdownException()
            if not self._context.ok():
                raise ExternalShutdownException()
            if condition():
                raise ConditionReachedException()
            while self._batch:
                item = self._batch.pop(0)
                if item[2] in self._nodes and self._still_ready(item):
                    return item
            with graph.changed:
                self._batch = self._collect_ready()
                if self._batch:
                    continue
                remaining = None if deadline is None else deadline - _walltime.monotonic()
                if remaining is not None and remaining <= 0:
                    raise TimeoutException()
                hint = self._wall_wait_hint()
                waits = [w for w in (remaining, hint) if w is not None]
                graph.changed.wait(min(waits) if waits else None)

    @staticmethod
    def _still_ready(item) -> bool:
        kind, entity, _ = item
        if kind == "timer":
            return entity.is_ready()
        return entity._is_ready()

    def _execute(self, item) -> None:
        kind, entity, _node = item
        if kind == "timer":
            if entity._call() and entity.callback is not None:
                entity.callback()
        elif kind == "sub":
            message = entity._take()
            if message is not None:
                entity.callback(message)
        elif kind == "client":
            taken = entity._take()
            if taken is not None:
                response, future = taken
                if not future.done():
                    future.set_result(response)
        elif kind == "service":
            taken = entity._take()
            if taken is not None:
                request, client, future = taken
                response = entity.callback(request, entity.srv_type.Response())
                if not isinstance(response, entity.srv_type.Response):
                    raise TypeError(
                        f"service callback of '{entity.srv_name}' returned {response!r}, "
                        f"expected {entity.srv_type.Response.__name__}"
                    )
                entity.send_response(response, (client, future))

    def wait_for_ready_callbacks(self, timeout_sec=None, nodes=None, condition=lambda: False):
        from .unimplemented import DoubleNotImplementedError

        raise DoubleNotImplementedError("rclpy.executors.Executor.wait_for_ready_callbacks")

    # -- spinning ----------------------------------------------------------------------------
    def spin(self) -> None:
        while self._context.ok() and not self._is_shutdown:
            self.spin_once()

    def spin_once(self, timeout_sec: float | None = None) -> None:
        try:
            item = self._next_work(timeout_sec)
        except (ShutdownException, TimeoutException, ConditionReachedException):
            return
        self._execute(item)

    def spin_until_future_complete(self, future: Future, timeout_sec: float | None = None):
        if timeout_sec is None or timeout_sec < 0:
            while self._context.ok() and not future.done() and not self._is_shutdown:
                self.spin_once_until_future_complete(future, timeout_sec)
            return
        end = _walltime.monotonic() + timeout_sec
        remaining = timeout_sec
        while remaining >= 0.0 and self._context.ok() and not future.done():
            if self._is_shutdown:
                return
            self.spin_once_until_future_complete(future, remaining)
            remaining = end - _walltime.monotonic()

    def spin_once_until_future_complete(self, future: Future, timeout_sec=None) -> None:
        future.add_done_callback(lambda _: self.wake())
        try:
            item = self._next_work(timeout_sec, condition=future.done)
        except (ShutdownException, TimeoutException, ConditionReachedException):
            return
        self._execute(item)


class SingleThreadedExecutor(Executor):
    """Runs callbacks in the thread that calls spin."""

    def __init__(self, *, context=None) -> None:
        super().__init__(context=context)


class MultiThreadedExecutor(Executor):
    """``MultiThreadedExecutor(num_threads=None, *, context=None)``; runs callbacks serially."""

    def __init__(self, num_threads: int | None = None, *, context=None) -> None:
        super().__init__(context=context)
        if num_threads is not None and num_threads <= 0:
            raise ValueError("num_threads must be greater than 0")
        self._num_threads = num_threads or 2

    def spin_once(self, timeout_sec: float | None = None) -> None:
        # rclpy's MultiThreadedExecutor swallows ExternalShutdownException in spin_once.
        try:
            super().spin_once(timeout_sec)
        except ExternalShutdownException:
            return


mark_unimplemented(Executor, ["can_execute", "spin_once_until"], owner="rclpy.executors.Executor")

__getattr__ = module_getattr("rclpy.executors", ["await_or_execute", "TaskData"])
