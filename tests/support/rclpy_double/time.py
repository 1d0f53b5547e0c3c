"""rclpy.time.Time (Jazzy): a non-negative point in time on one clock type."""

from __future__ import annotations

from .clock_type import ClockType
from .duration import Duration
from .unimplemented import module_getattr

__all__ = ["Time"]

_S_TO_NS = 1000 * 1000 * 1000


class Time:
    """``Time(*, seconds=0, nanoseconds=0, clock_type=ClockType.SYSTEM_TIME)``."""

    def __init__(
        self,
        *,
        seconds: float = 0,
        nanoseconds: int = 0,
        clock_type: ClockType = ClockType.SYSTEM_TIME,
    ) -> None:
        if not isinstance(clock_type, ClockType):
            raise TypeError("Clock type must be a ClockType enum")
        if seconds < 0:
            raise ValueError("Seconds value must not be negative")
        if nanoseconds < 0:
            raise ValueError("Nanoseconds value must not be negative")
        total = int(seconds * _S_TO_NS) + int(nanoseconds)
        if total >= 2**63:
            raise OverflowError("Total nanoseconds value is too large to store in C time point.")
        self._nanoseconds = total
        self._clock_type = clock_type

    @property
    def clock_type(self) -> ClockType:
        return self._clock_type

    @property
    def nanoseconds(self) -> int:
        return self._nanoseconds

    def seconds_nanoseconds(self) -> tuple[int, int]:
        return divmod(self._nanoseconds, _S_TO_NS)

    def __repr__(self) -> str:
        return f"Time(nanoseconds={self._nanoseconds}, clock_type={self._clock_type.name})"

    def __add__(self, other: Duration) -> Time:
        if isinstance(other, Duration):
            return Time(
                nanoseconds=self._nanoseconds + other.nanoseconds, clock_type=self._clock_type
            )
        return NotImplemented

    __radd__ = __add__

    def __sub__(self, other):
        if isinstance(other, Time):
            if other.clock_type != self._clock_type:
                raise TypeError("Can't subtract times with different clock types")
            return Duration(nanoseconds=self._nanoseconds - other.nanoseconds)
        if isinstance(other, Duration):
            return Time(
                nanoseconds=self._nanoseconds - other.nanoseconds, clock_type=self._clock_type
            )
        return NotImplemented

    def _check(self, other: object) -> Time:
        if not isinstance(other, Time):
            raise TypeError("Can't compare time with object of type: ", type(other))
        if other.clock_type != self._clock_type:
            raise TypeError("Can't compare times with different clock types")
        return other

    def __eq__(self, other: object) -> bool:
        return self._nanoseconds == self._check(other).nanoseconds

    def __ne__(self, other: object) -> bool:
        return not self.__eq__(other)

    def __lt__(self, other: Time) -> bool:
        return self._nanoseconds < self._check(other).nanoseconds

    def __le__(self, other: Time) -> bool:
        return self._nanoseconds <= self._check(other).nanoseconds

    def __gt__(self, other: Time) -> bool:
        return self._nanoseconds > self._check(other).nanoseconds

    def __ge__(self, other: Time) -> bool:
        return self._nanoseconds >= self._check(other).nanoseconds

    def __hash__(self) -> int:
        return hash((self._nanoseconds, self._clock_type))

    def to_msg(self):
        from .messages import msg

        sec, nanosec = self.seconds_nanoseconds()
        return msg("builtin_interfaces/msg/Time")(sec=sec, nanosec=nanosec)

    @classmethod
    def from_msg(cls, msg, clock_type: ClockType = ClockType.ROS_TIME) -> Time:
        return cls(seconds=msg.sec, nanoseconds=msg.nanosec, clock_type=clock_type)


__getattr__ = module_getattr("rclpy.time", [])
