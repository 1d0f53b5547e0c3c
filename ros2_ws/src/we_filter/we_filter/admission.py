"""Which inputs the session takes: finite values of the right shape, the expected frame, stamps in
order and not from the future, a clock that runs forward (the rules are in
:mod:`we_filter.session`'s docstring: *Bad input*, *Frames*, *Clock*).

:class:`Admission` is the one owner of the expected frame (the ``frame_id`` parameter, or the
first frame seen) and of the clock's last value; a refusal counts and logs through the stage
:class:`~we_filter.stage.Context` it shares with the channels.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from we_filter.channel import Channel
from we_filter.output import LogEvent, SessionOutput
from we_filter.stage import Context

__all__ = ["Admission"]

FloatArray = npt.NDArray[np.float64]

_REASONS = {
    "dropped_nonfinite": "non-finite value",
    "dropped_out_of_order": "stamp older than the previous one",
    "dropped_future_stamp": "stamp ahead of the clock by more than the timeout",
}


class Admission:
    """The input checks of a session sharing ``ctx``."""

    def __init__(self, ctx: Context) -> None:
        self._ctx = ctx
        self._latched_frame = ""
        self._last_now: int | None = None

    @property
    def frame_id(self) -> str:
        """The expected twist frame: the parameter, else the first frame seen ('' if none yet)."""
        return self._ctx.config.frame_id or self._latched_frame

    @property
    def last_now(self) -> int | None:
        """The clock's value at the last input or tick (None before the first)."""
        return self._last_now

    def forget_frame(self) -> None:
        """Forget the first frame seen (a reset, a new ``frame_id`` parameter)."""
        self._latched_frame = ""

    def latch(self, frame: str) -> None:
        """An input in ``frame`` was taken: with no frame expected yet, it is from now on."""
        if frame and not self.frame_id:
            self._latched_frame = frame

    def clock_jumped(self, now_ns: int) -> int | None:
        """None while the clock runs forward; the previous value when it went back."""
        last, self._last_now = self._last_now, now_ns
        return None if last is None or now_ns >= last else last

    def check(
        self, channel: Channel, role: str, vec: FloatArray, frame_id: str | None, stamp_ns: int,
        now_ns: int,
    ) -> tuple[str, SessionOutput | None]:  # fmt: skip
        """An input of ``role`` (``"human"``, ``"robot"``) to ``channel``: its frame and None when
        it is taken (the frame latched), else ``""`` and the refusal's output. ``frame_id`` None:
        a gripper value, which has no frame."""
        what = f"{role} {channel.name}"
        if frame_id is None:
            if not np.isfinite(vec).all():
                return "", self.dropped("dropped_nonfinite", now_ns, what, float(vec[0]))
            frame = ""
        else:
            checked, events = self.check_framed(channel, vec, frame_id, now_ns, role)
            if checked is None:
                return "", SessionOutput(events=events)
            frame = checked
        timeouts = self._ctx.timeouts
        if role == "human":
            last, timeout = channel.last_human_stamp, timeouts.human_ns
        else:
            last, timeout = channel.last_robot_stamp, timeouts.robot_ns
        refused = self.admit(last, stamp_ns, now_ns, timeout, what)
        if refused is not None:
            return "", refused
        self.latch(frame)
        return frame, None

    def check_framed(
        self, channel: Channel, vec: FloatArray, frame_id: str, now_ns: int, role: str
    ) -> tuple[str | None, tuple[LogEvent, ...]]:
        """The input's frame if it is finite, of the channel's shape and in the expected frame,
        else None + events."""
        what = f"{role} {channel.name}"
        if vec.shape != (channel.dof,) or not np.isfinite(vec).all():
            return None, self.dropped("dropped_nonfinite", now_ns, what, vec.tolist()).events
        frame = frame_id or self.frame_id
        if not frame:
            problem = "empty frame_id, and no frame_id parameter or frame seen yet"
        elif self.frame_id and frame != self.frame_id:
            problem = f"frame_id {frame!r} differs from the expected {self.frame_id!r}"
        else:
            return frame, ()
        self._ctx.counters["frame_refused"] += 1
        return None, self._ctx.event(now_ns, "error", f"frame_{role}", f"refused {what}: {problem}")

    def admit(
        self, last_stamp: int | None, stamp_ns: int, now_ns: int, timeout_ns: int, who: str
    ) -> SessionOutput | None:
        """None if the stamp is in order and not from the future, else the drop's output."""
        if last_stamp is not None and stamp_ns < last_stamp:
            return self.dropped("dropped_out_of_order", now_ns, who, stamp_ns)
        if stamp_ns - now_ns > timeout_ns:
            return self.dropped("dropped_future_stamp", now_ns, who, stamp_ns)
        return None

    def dropped(self, counter: str, now_ns: int, who: str, value: object) -> SessionOutput:
        """An input dropped for ``counter``'s reason, counted and logged (throttled)."""
        self._ctx.counters[counter] += 1
        message = f"dropped {who} input: {_REASONS[counter]} ({value})"
        return SessionOutput(events=self._ctx.event(now_ns, "warn", f"{counter}_{who}", message))
