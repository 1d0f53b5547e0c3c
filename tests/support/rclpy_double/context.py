"""rclpy.context.Context (Jazzy): init/shutdown state, ``--ros-args`` and the in-memory graph."""

from __future__ import annotations

import threading
import weakref
from collections.abc import Callable

from .graph import Graph
from .names import RosArgs, parse_ros_args
from .unimplemented import mark_unimplemented, module_getattr

__all__ = ["Context"]


class Context:
    """``Context()``; ``init(args=None, *, initialize_logging=True, domain_id=None)``."""

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._initialized = False
        self._shut_down = False
        self._callbacks: list = []
        self._domain_id = 0
        self._ros_args = RosArgs()
        self._graph = Graph()

    def init(
        self,
        args: list[str] | None = None,
        *,
        initialize_logging: bool = True,
        domain_id: int | None = None,
    ) -> None:
        with self._lock:
            if self._initialized:
                raise RuntimeError("Context.init() must only be called once")
            self._ros_args = parse_ros_args(list(args) if args is not None else None)
            self._domain_id = 0 if domain_id is None else int(domain_id)
            self._initialized = True

    def ok(self) -> bool:
        with self._lock:
            return self._initialized and not self._shut_down

    def _call_on_shutdown_callbacks(self) -> None:
        for weak_method in self._callbacks:
            callback = weak_method()
            if callback is not None:
                callback()
        self._callbacks = []

    def shutdown(self) -> None:
        with self._lock:
            if not self._initialized:
                raise RuntimeError("Context must be initialized before it can be shutdown")
            if self._shut_down:
                raise RuntimeError("Context has already been shut down")
            self._shut_down = True
        self._call_on_shutdown_callbacks()
        self._graph.wake()

    def try_shutdown(self) -> None:
        with self._lock:
            if not self.ok():
                return
        self.shutdown()

    def _remove_callback(self, weak_method) -> None:
        self._callbacks.remove(weak_method)

    def on_shutdown(self, callback: Callable[[], None]) -> None:
        if not callable(callback):
            raise TypeError("callback should be a callable, got {}", type(callback))
        with self._lock:
            if not self.ok():
                callback()
                return
            if hasattr(callback, "__self__") and hasattr(callback, "__func__"):
                self._callbacks.append(weakref.WeakMethod(callback, self._remove_callback))
            else:
                self._callbacks.append(weakref.ref(callback, self._remove_callback))

    def get_domain_id(self) -> int:
        return self._domain_id


mark_unimplemented(
    Context, ["handle", "track_node", "untrack_node", "destroy"], owner="rclpy.context.Context"
)

__getattr__ = module_getattr("rclpy.context", [])
