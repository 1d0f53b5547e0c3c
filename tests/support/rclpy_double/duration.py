"""rclpy.duration.Duration (Jazzy): a signed span of nanoseconds."""

from __future__ import annotations

from .unimplemented import mark_unimplemented, module_getattr

__all__ = ["Duration", "Infinite"]

_S_TO_NS = 1000 * 1000 * 1000


class Duration:
    """``Duration(*, seconds=0, nanoseconds=0)``; negative spans are allowed."""

    def __init__(self, *, seconds: float = 0, nanoseconds: int = 0) -> None:
        total = int(seconds * _S_TO_NS) + int(nanoseconds)
        if total <= -(2**63) or total >= 2**63:
            raise OverflowError("Total nanoseconds value is too large to store in C duration")
        self._nanoseconds = total

    @property
    def nanoseconds(self) -> int:
        return self._nanoseconds

    def __repr__(self) -> str:
        return f"Duration(nanoseconds={self._nanoseconds})"

    def __str__(self) -> str:
        if self == Infinite:
            return "Infinite"
        return f"{self._nanoseconds / 1e9} seconds"

    def _other_ns(self, other: object, op: str) -> int:
        if isinstance(other, Duration):
            return other.nanoseconds
        raise TypeError(f"Can't compare duration with object of type: {type(other)} ({op})")

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Duration):
            return self._nanoseconds == other.nanoseconds
        raise TypeError(f"Can't compare duration with object of type: {type(other)}")

    def __ne__(self, other: object) -> bool:
        return not self.__eq__(other)

    def __lt__(self, other: Duration) -> bool:
        return self._nanoseconds < self._other_ns(other, "<")

    def __le__(self, other: Duration) -> bool:
        return self._nanoseconds <= self._other_ns(other, "<=")

    def __gt__(self, other: Duration) -> bool:
        return self._nanoseconds > self._other_ns(other, ">")

    def __ge__(self, other: Duration) -> bool:
        return self._nanoseconds >= self._other_ns(other, ">=")

    def __hash__(self) -> int:
        return hash(self._nanoseconds)

    def to_msg(self):
        from .messages import msg

        sec, nanosec = divmod(self._nanoseconds, _S_TO_NS)
        return msg("builtin_interfaces/msg/Duration")(sec=sec, nanosec=nanosec)

    @classmethod
    def from_msg(cls, msg) -> Duration:
        return cls(seconds=msg.sec, nanoseconds=msg.nanosec)


Infinite = Duration(nanoseconds=2**63 - 1)

mark_unimplemented(Duration, ["get_c_duration"], owner="rclpy.duration.Duration")

__getattr__ = module_getattr("rclpy.duration", [])
