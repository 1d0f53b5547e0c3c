"""rclpy.clock (Jazzy): Clock, ROSClock and ClockType.

A ``ROSClock`` reads the system time until ROS time is activated (``use_sim_time``), then the
time last received on ``/clock`` (zero before the first message). Timers of the double listen
for the jumps (activation, deactivation, a new override) the way rcl's jump callbacks do.
"""

from __future__ import annotations

import threading
import time as _walltime
import weakref

from .clock_type import ClockType
from .time import Time
from .unimplemented import mark_unimplemented, module_getattr

__all__ = ["Clock", "ClockType", "ROSClock"]


class Clock:
    """``Clock(*, clock_type=ClockType.SYSTEM_TIME)``; ``ROS_TIME`` gives a ``ROSClock``."""

    def __new__(cls, *, clock_type: ClockType = ClockType.SYSTEM_TIME):
        if not isinstance(clock_type, ClockType):
            raise TypeError("Clock type must be a ClockType enum")
        if clock_type is ClockType.ROS_TIME:
            self = super().__new__(ROSClock)
        else:
            self = super().__new__(cls)
        self._clock_type = clock_type
        self._lock = threading.Lock()
        self._listeners: weakref.WeakSet = weakref.WeakSet()
        self._ros_time_active = False
        self._ros_time_override_ns = 0
        return self

    @property
    def clock_type(self) -> ClockType:
        return self._clock_type

    def __repr__(self) -> str:
        return f"Clock(clock_type={self.clock_type.name})"

    def _now_ns(self) -> int:
        if self._clock_type is ClockType.STEADY_TIME:
            return _walltime.monotonic_ns()
        if self._clock_type is ClockType.ROS_TIME and self._ros_time_active:
            return self._ros_time_override_ns
        return _walltime.time_ns()

    def now(self) -> Time:
        return Time(nanoseconds=self._now_ns(), clock_type=self._clock_type)

    def _follows_wall_time(self) -> bool:
        """True when time advances by itself (so an executor may sleep until a timer is due)."""
        return not (self._clock_type is ClockType.ROS_TIME and self._ros_time_active)

    def _add_listener(self, listener) -> None:
        self._listeners.add(listener)

    def _notify(self, previous_ns: int, now_ns: int, clock_change: bool) -> None:
        for listener in list(self._listeners):
            listener._on_time_jump(previous_ns, now_ns, clock_change)


class ROSClock(Clock):
    """``ROSClock()``: system time, or the simulated time once ROS time is active."""

    def __new__(cls):
        return super().__new__(Clock, clock_type=ClockType.ROS_TIME)

    @property
    def ros_time_is_active(self) -> bool:
        return self._ros_time_active

    def _set_ros_time_is_active(self, enabled: bool) -> None:
        with self._lock:
            if bool(enabled) == self._ros_time_active:
                return
            previous = self._now_ns()
            self._ros_time_active = bool(enabled)
            now = self._now_ns()
        self._notify(previous, now, clock_change=True)

    def set_ros_time_override(self, time: Time) -> None:
        if not isinstance(time, Time):
            raise TypeError("Time must be specified as rclpy.time.Time")
        with self._lock:
            previous = self._now_ns()
            self._ros_time_override_ns = time.nanoseconds
            now = self._now_ns()
        if self._ros_time_active:
            self._notify(previous, now, clock_change=False)


_CLOCK_UNIMPLEMENTED = ["create_jump_callback", "sleep_until", "sleep_for", "handle"]
mark_unimplemented(Clock, _CLOCK_UNIMPLEMENTED, owner="rclpy.clock.Clock")

__getattr__ = module_getattr(
    "rclpy.clock", ["JumpHandle", "JumpThreshold", "TimeJump", "ClockChange"]
)
