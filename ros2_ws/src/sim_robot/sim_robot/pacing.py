"""Control ticks paced by the wall clock, so that simulated time keeps up with real time.

The node's tick timer fires once per control period, but a tick can take longer than a period
(a camera render, 25-50 ms with TinyRenderer, against 16.7 ms at 60 Hz): rcl then skips the
periods it missed, and each skipped period is simulated time lost for good (the pipeline's
simulation ran at 0.83-0.91x real time with the camera on). :class:`TickPacer` instead counts the
ticks due since the start and has the next callback run the missed ones, a few at a time, so the
real-time factor stays at the configured value on average. Only a backlog longer than
``max_backlog`` ticks (the process was stopped, a reset took long) is dropped: the simulation
then goes on from now instead of racing through it.
"""

from __future__ import annotations

import math

from sim_robot.errors import SimRobotError

__all__ = ["TickPacer"]


class TickPacer:
    """How many ticks of ``period_s`` (wall seconds) are due at each call of :meth:`due`.

    The first call runs tick 0; tick ``k`` is due from ``start + (k - 1/2) period`` on, ``start``
    being the first call's time, so a timer of the same period calls in the middle of each tick's
    window and a jitter under half a period never makes it alternate between zero and two ticks.
    """

    def __init__(self, period_s: float, *, max_per_call: int = 4, max_backlog: int = 15) -> None:
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise SimRobotError(f"tick period must be positive (s), got {period_s!r}")
        if max_per_call < 1 or max_backlog < max_per_call:
            raise SimRobotError(
                f"need 1 <= max_per_call <= max_backlog, got {max_per_call}, {max_backlog}"
            )
        self.period_s = period_s
        self.max_per_call = max_per_call
        self.max_backlog = max_backlog
        self._start: float | None = None
        self._done = 0
        self.dropped = 0  # ticks skipped because the backlog grew beyond max_backlog

    def due(self, now_s: float) -> int:
        """The number of ticks to run now (0 when the next one is not due yet)."""
        if self._start is None:
            self._start = now_s
        backlog = math.floor((now_s - self._start) / self.period_s + 0.5) + 1 - self._done
        if backlog <= 0:
            return 0
        if backlog > self.max_backlog:
            self.dropped += backlog - 1
            self._done += backlog - 1
            backlog = 1
        run = min(backlog, self.max_per_call)
        self._done += run
        return run
