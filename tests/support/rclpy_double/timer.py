"""rclpy.timer.Timer (Jazzy) on a Clock, with rcl's timing rules.

A timer is ready once its clock reaches the next call time. Calling it moves the next call time
forward by whole periods, skipping missed ones (a 0.1 s timer fires once, not ten times, when
simulated time jumps by 1 s). Activating or deactivating ROS time keeps the time until the next
call; a backward jump past the last call restarts the period.
"""

from __future__ import annotations

import threading

from .clock import Clock
from .duration import Duration
from .unimplemented import mark_unimplemented, module_getattr

__all__ = ["Timer"]


class Timer:
    def __init__(
        self,
        callback,
        callback_group,
        timer_period_ns: int,
        clock: Clock,
        *,
        context=None,
        autostart: bool = True,
    ) -> None:
        if not isinstance(clock, Clock):
            raise TypeError(f"clock must be an rclpy.clock.Clock, got {clock!r}")
        if timer_period_ns < 0:
            raise ValueError(f"timer period must be non-negative, got {timer_period_ns} ns")
        self._lock = threading.Lock()
        self._clock = clock
        self._context = context
        self.callback = callback
        self.callback_group = callback_group
        self._period_ns = int(timer_period_ns)
        now = clock._now_ns()
        self._last_call_ns = now
        self._next_call_ns = now + self._period_ns
        self._canceled = not autostart
        self._destroyed = False
        clock._add_listener(self)

    @property
    def clock(self) -> Clock:
        return self._clock

    @property
    def timer_period_ns(self) -> int:
        return self._period_ns

    @timer_period_ns.setter
    def timer_period_ns(self, value: int) -> None:
        with self._lock:
            self._period_ns = int(value)
            self._next_call_ns = self._last_call_ns + self._period_ns

    def is_ready(self) -> bool:
        with self._lock:
            return (
                not self._canceled
                and not self._destroyed
                and self._clock._now_ns() >= self._next_call_ns
            )

    def is_canceled(self) -> bool:
        return self._canceled

    def cancel(self) -> None:
        self._canceled = True

    def reset(self) -> None:
        with self._lock:
            now = self._clock._now_ns()
            self._last_call_ns = now
            self._next_call_ns = now + self._period_ns
            self._canceled = False
        if self._context is not None:
            self._context._graph.wake()

    def time_since_last_call(self) -> int:
        return self._clock._now_ns() - self._last_call_ns

    def time_until_next_call(self) -> int | None:
        if self._canceled:
            return None
        return self._next_call_ns - self._clock._now_ns()

    def destroy(self) -> None:
        self._destroyed = True

    # -- used by the executor ----------------------------------------------------------------
    def _call(self) -> bool:
        """rcl_timer_call: advance the schedule; False if the timer is no longer ready."""
        with self._lock:
            now = self._clock._now_ns()
            if self._canceled or self._destroyed or now < self._next_call_ns:
                return False
            self._last_call_ns = now
            next_call = self._next_call_ns + self._period_ns
            if next_call < now:
                if self._period_ns == 0:
                    next_call = now
                else:
                    behind = now - next_call
                    next_call += (1 + (behind - 1) // self._period_ns) * self._period_ns
            self._next_call_ns = next_call
            return True

    def _wall_seconds_until_ready(self) -> float | None:
        """Seconds of wall time until ready, or None if only a clock jump can make it ready."""
        if self._canceled or self._destroyed or not self._clock._follows_wall_time():
            return None
        return max(0.0, (self._next_call_ns - self._clock._now_ns()) / 1e9)

    def _on_time_jump(self, previous_ns: int, now_ns: int, clock_change: bool) -> None:
        with self._lock:
            if clock_change:
                self._next_call_ns = now_ns + (self._next_call_ns - previous_ns)
                self._last_call_ns = now_ns
            elif now_ns < self._last_call_ns:
                self._next_call_ns = now_ns + self._period_ns
                self._last_call_ns = now_ns
        if self._context is not None:
            self._context._graph.wake()

    def __repr__(self) -> str:
        return f"Timer(period={Duration(nanoseconds=self._period_ns)}, clock={self._clock!r})"


mark_unimplemented(Timer, ["handle", "destroy_when_not_in_use"], owner="rclpy.timer.Timer")

__getattr__ = module_getattr("rclpy.timer", ["Rate", "TimerInfo"])
