"""rclpy.utilities and the top-level life-cycle functions (init, shutdown, ok, spin...)."""

from __future__ import annotations

import threading

from .context import Context
from .names import remove_ros_args
from .unimplemented import module_getattr

__all__ = [
    "get_default_context",
    "get_global_executor",
    "init",
    "ok",
    "remove_ros_args",
    "shutdown",
    "spin",
    "spin_once",
    "spin_until_future_complete",
    "try_shutdown",
]

_lock = threading.Lock()
_default_context = Context()
_global_executor = None


def get_default_context(*, shutting_down: bool = False) -> Context:
    return _default_context


def _reset_default_context() -> None:
    """A fresh default context and global executor (the plugin calls this between tests)."""
    global _default_context, _global_executor
    with _lock:
        _default_context.try_shutdown()
        _default_context = Context()
        _global_executor = None


def init(*, args=None, context=None, domain_id=None, signal_handler_options=None) -> None:
    """Returns None, as on Jazzy: ``with rclpy.init():`` fails there and here."""
    context = get_default_context() if context is None else context
    context.init(args, domain_id=domain_id)


def shutdown(*, context=None, uninstall_handlers=None) -> None:
    global _global_executor
    context = get_default_context() if context is None else context
    context.shutdown()
    if context is _default_context and _global_executor is not None:
        _global_executor.shutdown()
        _global_executor = None


def try_shutdown(*, context=None, uninstall_handlers=None) -> None:
    context = get_default_context() if context is None else context
    if context.ok():
        shutdown(context=context, uninstall_handlers=uninstall_handlers)


def ok(*, context=None) -> bool:
    context = get_default_context() if context is None else context
    return context.ok()


def get_global_executor():
    global _global_executor
    with _lock:
        if _global_executor is None or _global_executor._is_shutdown:
            from .executors import SingleThreadedExecutor

            _global_executor = SingleThreadedExecutor()
        return _global_executor


def spin(node, executor=None) -> None:
    executor = get_global_executor() if executor is None else executor
    try:
        executor.add_node(node)
        while executor.context.ok():
            executor.spin_once()
    finally:
        executor.remove_node(node)


def spin_once(node, *, executor=None, timeout_sec=None) -> None:
    executor = get_global_executor() if executor is None else executor
    try:
        executor.add_node(node)
        executor.spin_once(timeout_sec=timeout_sec)
    finally:
        executor.remove_node(node)


def spin_until_future_complete(node, future, executor=None, timeout_sec=None) -> None:
    executor = get_global_executor() if executor is None else executor
    try:
        executor.add_node(node)
        executor.spin_until_future_complete(future, timeout_sec)
    finally:
        executor.remove_node(node)


__getattr__ = module_getattr(
    "rclpy.utilities", ["get_rmw_implementation_identifier", "timeout_sec_to_nsec"]
)
