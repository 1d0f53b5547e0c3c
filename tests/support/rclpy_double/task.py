"""rclpy.task.Future (Jazzy): the result of a service call or any deferred work."""

from __future__ import annotations

import threading
from collections.abc import Callable

from .unimplemented import module_getattr

__all__ = ["Future"]


class Future:
    """``Future(*, executor=None)``; done callbacks run as soon as the future is done."""

    def __init__(self, *, executor=None) -> None:
        self._lock = threading.Lock()
        self._done_event = threading.Event()
        self._state = "pending"
        self._result = None
        self._exception: BaseException | None = None
        self._callbacks: list[Callable[[Future], None]] = []
        self._executor = executor

    def __await__(self):
        while not self._done_event.is_set():
            yield
        return self.result()

    def cancel(self) -> None:
        with self._lock:
            if self._state != "pending":
                return
            self._state = "cancelled"
        self._finish()

    def cancelled(self) -> bool:
        return self._state == "cancelled"

    def done(self) -> bool:
        return self._state in ("finished", "cancelled")

    def result(self):
        if self._exception is not None:
            raise self._exception
        return self._result

    def exception(self) -> BaseException | None:
        return self._exception

    def set_result(self, result) -> None:
        with self._lock:
            self._result = result
            self._state = "finished"
        self._finish()

    def set_exception(self, exception: BaseException) -> None:
        with self._lock:
            self._exception = exception
            self._state = "finished"
        self._finish()

    def _finish(self) -> None:
        self._done_event.set()
        callbacks, self._callbacks = self._callbacks, []
        for callback in callbacks:
            callback(self)

    def _wait(self, timeout: float | None) -> bool:
        return self._done_event.wait(timeout)

    def add_done_callback(self, callback: Callable[[Future], None]) -> None:
        with self._lock:
            if not self.done():
                self._callbacks.append(callback)
                return
        callback(self)

    def remove_done_callback(self, callback: Callable[[Future], None]) -> bool:
        with self._lock:
            if callback in self._callbacks:
                self._callbacks.remove(callback)
                return True
        return False


__getattr__ = module_getattr("rclpy.task", ["Task"])
