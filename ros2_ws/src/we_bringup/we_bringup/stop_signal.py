"""SIGINT and SIGTERM as a flag that a polling loop reads, so a tool can finish cleanly.

rclpy's own handler (which shuts the context down) is not used: the recorder must still close its
bag after the signal, and the player must still report what it played. The handler only sets a
flag (no lock, so it cannot deadlock with the interrupted code); loops read it at least every
:data:`POLL_S`.
"""

from __future__ import annotations

import signal
import time

__all__ = ["POLL_S", "StopFlag"]

POLL_S = 0.05


class StopFlag:
    """``StopFlag.install()`` makes SIGINT and SIGTERM set the flag; ``bool(flag)`` reads it."""

    def __init__(self) -> None:
        self.signal_name: str | None = None
        self._set = False

    @classmethod
    def install(cls) -> StopFlag:
        flag = cls()
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, flag._on_signal)
        return flag

    def _on_signal(self, signum: int, _frame: object) -> None:
        self.signal_name = signal.Signals(signum).name
        self._set = True

    def set(self) -> None:
        self._set = True

    def sleep(self, seconds: float) -> bool:
        """Sleep ``seconds`` (in slices of at most :data:`POLL_S`), less once the flag is set;
        returns the flag."""
        deadline = time.monotonic() + seconds
        while not self._set:
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                break
            time.sleep(min(remaining, POLL_S))
        return self._set

    def __bool__(self) -> bool:
        return self._set
