"""rclpy.logging (Jazzy): named loggers with severity filtering, once/throttle/skip_first.

Messages go to ``sys.stderr`` in rcutils' default format ``[LEVEL] [time] [name]: message``,
so a test can read them with ``capfd`` (or ``capsys``) both here and with real rclpy.
Filters keep their state per call site, as rclpy does.
"""

from __future__ import annotations

import sys
import threading
import time as _walltime
from enum import IntEnum
from typing import Any

from .unimplemented import module_getattr

__all__ = [
    "LoggingSeverity",
    "RcutilsLogger",
    "get_logger",
    "get_logger_effective_level",
    "set_logger_level",
]


class LoggingSeverity(IntEnum):
    UNSET = 0
    DEBUG = 10
    INFO = 20
    WARN = 30
    ERROR = 40
    FATAL = 50


_LEVEL_NAMES = {
    LoggingSeverity.DEBUG: "DEBUG",
    LoggingSeverity.INFO: "INFO",
    LoggingSeverity.WARN: "WARN",
    LoggingSeverity.ERROR: "ERROR",
    LoggingSeverity.FATAL: "FATAL",
}
_SUPPORTED = {"once", "throttle_duration_sec", "throttle_time_source_type", "skip_first"}

_levels: dict[str, LoggingSeverity] = {}
_default_level = LoggingSeverity.INFO
_filter_state: dict[tuple, dict[str, Any]] = {}
_lock = threading.Lock()


def _effective_level(name: str) -> LoggingSeverity:
    while name:
        level = _levels.get(name, LoggingSeverity.UNSET)
        if level != LoggingSeverity.UNSET:
            return level
        name = name.rpartition(".")[0]
    return _default_level


class RcutilsLogger:
    """A named logger; ``get_child`` appends ``.suffix`` to the name."""

    def __init__(self, name: str = "") -> None:
        self.name = name

    def get_child(self, name: str) -> RcutilsLogger:
        if not name:
            raise ValueError("Child logger name must not be empty.")
        return RcutilsLogger(f"{self.name}.{name}" if self.name else name)

    def set_level(self, level) -> None:
        _levels[self.name] = LoggingSeverity(level)

    def get_effective_level(self) -> LoggingSeverity:
        return _effective_level(self.name)

    def is_enabled_for(self, severity) -> bool:
        return LoggingSeverity(severity) >= self.get_effective_level()

    def _passes_filters(self, caller: tuple, kwargs: dict[str, Any]) -> bool:
        with _lock:
            state = _filter_state.setdefault(caller, {})
            if kwargs.get("once"):
                if state.get("once_done"):
                    return False
                state["once_done"] = True
            duration = kwargs.get("throttle_duration_sec")
            if duration is not None:
                source = kwargs.get("throttle_time_source_type")
                now_ns = source.now().nanoseconds if source is not None else _walltime.time_ns()
                last = state.get("throttle_last_ns")
                if last is not None and now_ns < last + int(float(duration) * 1e9):
                    return False
                state["throttle_last_ns"] = now_ns
            if kwargs.get("skip_first") and not state.get("skipped"):
                state["skipped"] = True
                return False
        return True

    def log(self, message, level, **kwargs) -> bool:
        unknown = set(kwargs) - _SUPPORTED
        if unknown:
            raise TypeError(
                f"parameter(s) {sorted(unknown)} are not among the recognized logging options "
                f"{sorted(_SUPPORTED)}"
            )
        level = LoggingSeverity(level)
        frame = sys._getframe(1)
        while frame is not None and frame.f_code.co_filename == __file__:
            frame = frame.f_back
        caller = (
            self.name,
            frame.f_code.co_filename if frame else "",
            frame.f_lineno if frame else 0,
            frame.f_code.co_name if frame else "",
        )
        if not self._passes_filters(caller, kwargs):
            return False
        if not self.is_enabled_for(level):
            return False
        stamp = _walltime.time()
        sys.stderr.write(f"[{_LEVEL_NAMES[level]}] [{stamp:.9f}] [{self.name}]: {message}\n")
        sys.stderr.flush()
        return True

    def debug(self, message, **kwargs) -> bool:
        return self.log(message, LoggingSeverity.DEBUG, **kwargs)

    def info(self, message, **kwargs) -> bool:
        return self.log(message, LoggingSeverity.INFO, **kwargs)

    def warning(self, message, **kwargs) -> bool:
        return self.log(message, LoggingSeverity.WARN, **kwargs)

    def warn(self, message, **kwargs) -> bool:
        return self.log(message, LoggingSeverity.WARN, **kwargs)

    def error(self, message, **kwargs) -> bool:
        return self.log(message, LoggingSeverity.ERROR, **kwargs)

    def fatal(self, message, **kwargs) -> bool:
        return self.log(message, LoggingSeverity.FATAL, **kwargs)


def get_logger(name: str) -> RcutilsLogger:
    if not name:
        raise ValueError("Logger name must not be empty.")
    return RcutilsLogger(name)


def set_logger_level(name: str, level, detailed_error: bool = False) -> None:
    _levels[name] = LoggingSeverity(level)


def get_logger_effective_level(name: str) -> LoggingSeverity:
    return _effective_level(name)


def _reset() -> None:
    """Forget levels and per-call-site filter state (the plugin calls this between tests)."""
    _levels.clear()
    _filter_state.clear()


__getattr__ = module_getattr(
    "rclpy.logging",
    [
        "initialize",
        "shutdown",
        "clear_config",
        "get_logging_directory",
        "get_rmw_logging_severity",
    ],
)
