"""The stop rules of a channel: its input deadline, and the early stop ahead of it.

**Stops end at the input deadline.** While the watchdog ticks every :data:`WATCHDOG_PERIOD_S`, no
non-zero command is sent at or after the channel's *input deadline*
``D = min(human_time + human_timeout, robot_time + robot_timeout)`` (:func:`input_deadline`).
With the limiter on, a moving twist must begin its stop ramp by
``D - stop_time(c) - WATCHDOG_PERIOD_S`` (``c`` the command last sent, ``stop_time`` from
:meth:`~we_filter.limiter.RateLimits.stop_time_ns`; :func:`early_stop_ns`): the session begins an
*early stop* there (``anticipated_stops``), and a human step whose new command would already be
past that latest start begins one instead of sending it. An early stop ramps at every tick and
human step until the command is exactly zero, before ``D``. It is not committed: an input that
moves ``D`` past the deadline it was begun for (a fresh human input for the dead-man's, a fresh
robot input for the robot's) resumes filtering from the ramp's command; when ``D`` passes, the
rule due then commits (the dead-man holds, without a second zero). The rules found at a step
cannot be anticipated and start their ramp at that step: a filter error (its output is known only
then), a clock jump (it forgets the inputs, so there is no ``D``), and, after a stalled watchdog,
a human input already stale on arrival or a stale robot input (with the watchdog running, the
ramp has already ended by the deadline they reveal).

Every ramp (:func:`we_filter.stage.stop`, :func:`we_filter.stage.ramp`; its state in
:mod:`we_filter.output_state`) is a straight line in each part of the twist and has
a deadline, its start plus ``max(‖v‖ / max_linear_accel, ‖ω‖ / max_angular_accel) +
WATCHDOG_PERIOD_S`` (under a jerk limit, each part's S-curve time instead:
:func:`we_filter.limiter.stop_time_part_s`; for an early stop, within a period of ``D``): a call
at or after it returns zero whatever the limiter says (a stalled watchdog). A part without a rate
limit (the gripper), or a channel with the limiter off, stops with one zero.

Times are integer nanoseconds on the session's clock.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from we_filter.channel import Channel
from we_filter.parameters import FilterSessionConfig
from we_filter.stamped import NS_PER_S

__all__ = [
    "WATCHDOG_PERIOD_NS",
    "WATCHDOG_PERIOD_S",
    "Timeouts",
    "early_stop_due",
    "early_stop_ns",
    "input_deadline",
    "timed_out",
]

FloatArray = npt.NDArray[np.float64]

WATCHDOG_PERIOD_S = 0.01
"""Period (s) at which the node calls :meth:`~we_filter.session.FilterSession.tick`: the
dead-man's resolution and the step of a stop ramp (:meth:`FilterSession.deadline_ns
<we_filter.session.FilterSession.deadline_ns>` asks for the next ramp step this soon)."""
WATCHDOG_PERIOD_NS = round(WATCHDOG_PERIOD_S * NS_PER_S)


@dataclass(frozen=True, slots=True)
class Timeouts:
    """How long (ns) an input stays fresh: ``human_ns`` (the dead-man's ``human_timeout_s``) and
    ``robot_ns`` (``robot_timeout_s``)."""

    human_ns: int
    robot_ns: int

    @classmethod
    def of(cls, config: FilterSessionConfig) -> Timeouts:
        """The timeouts of ``config``, rounded to nanoseconds."""
        return cls(
            round(config.human_timeout_s * NS_PER_S), round(config.robot_timeout_s * NS_PER_S)
        )


def input_deadline(channel: Channel, timeouts: Timeouts) -> int | None:
    """When the channel's inputs stop being fresh: the earlier of ``human_time + human_timeout``
    and ``robot_time + robot_timeout`` (None before any input)."""
    times = []
    if channel.human_time is not None:
        times.append(channel.human_time + timeouts.human_ns)
    if channel.robot_time is not None:
        times.append(channel.robot_time + timeouts.robot_ns)
    return min(times) if times else None


def early_stop_ns(
    channel: Channel,
    timeouts: Timeouts,
    command: FloatArray | None = None,
    accel: FloatArray | None = None,
) -> int | None:
    """The latest time at which a stop ramp from ``command`` reached with ``accel`` (default: the
    last command sent, and its acceleration) must begin for the command to be exactly zero by
    the input deadline ``D``: ``D - stop_time_ns(command) - WATCHDOG_PERIOD_NS`` (one watchdog
    tick of margin; under a jerk limit the stop time is the S-curve's). None when
    there is nothing to anticipate: no rate limit (a stop is then one zero), a zero twist, or no
    input yet."""
    if not channel.rate_limited:
        return None
    deadline = input_deadline(channel, timeouts)
    if deadline is None or not channel.limited_part(command).any():
        return None
    stop_ns = channel.stop_time_ns(command, accel)
    assert stop_ns is not None
    return deadline - stop_ns - WATCHDOG_PERIOD_NS


def early_stop_due(
    channel: Channel,
    timeouts: Timeouts,
    now_ns: int,
    command: FloatArray | None = None,
    accel: FloatArray | None = None,
) -> bool:
    """Whether a stop from ``command`` reached with ``accel`` (default: the last one sent) must
    have begun by now."""
    begin = early_stop_ns(channel, timeouts, command, accel)
    return begin is not None and now_ns >= begin


def timed_out(channel: Channel, timeouts: Timeouts, now_ns: int) -> bool:
    """The dead-man's condition: the human input of a channel the dead-man watches
    (FOLLOWING, STOPPING, RESTING) is ``human_timeout_s`` old."""
    return (
        channel.state.active
        and channel.human_time is not None
        and now_ns - channel.human_time >= timeouts.human_ns
    )
