"""What ``we_bag_play`` publishes and when, without ROS: topic names, selection, the schedule.

Names. A bag holds absolute topic names. A name of one segment (``/clock``, ``/diagnostics``,
``/joint_states``) is published as it is. Every other name loses its first segment, the namespace
it was recorded in, and is published relative to the player's namespace:
``/teleop/human_twist`` becomes ``human_twist``, i.e. ``/teleop/human_twist`` under the default
namespace ``/teleop``, ``/replay/human_twist`` with ``--ros-args -r __ns:=/replay``, and
``/teleop/camera/image_raw`` becomes ``<ns>/camera/image_raw``. Remapping rules
(``-r human_twist:=other``) then apply to those relative names as for any node.

Timing. Message ``k`` with log time ``t_k`` is due at wall time ``w0 + (t_k - t_0) / rate``
(``t_0`` the first selected message's log time, ``w0`` the start after the subscriber wait and the
start delay): :class:`Schedule`. A player that falls behind publishes what is due at once, in
recorded order, and never skips. With ``--clock`` the bag time ``t_0 + (w - w0) * rate`` is
published on ``/clock`` at a fixed rate and right before each message with that message's log
time; :meth:`Schedule.clock_ns` keeps it non-decreasing and never past the next message, so a
node on ``use_sim_time`` sees each message at its recorded time.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from we_bringup.errors import BringupError

__all__ = ["Schedule", "playback_name", "select_topics"]


def playback_name(recorded: str) -> str:
    """The name a recorded topic is published under (see the module docstring)."""
    parts = recorded.strip("/").split("/")
    if not recorded.startswith("/") or not all(parts):
        raise BringupError(f"recorded topic name {recorded!r} is not a valid absolute name")
    if len(parts) == 1:
        return recorded
    return "/".join(parts[1:])


def select_topics(bag_topics: Mapping[str, str], wanted: Sequence[str] | None) -> dict[str, str]:
    """Recorded name to type of the topics to play: all, or ``wanted`` (recorded names).

    A wanted name the bag lacks raises :class:`BringupError` listing what the bag has.
    """
    if not wanted:
        return dict(bag_topics)
    missing = [t for t in wanted if t not in bag_topics]
    if missing:
        have = ", ".join(f"{t} [{m}]" for t, m in sorted(bag_topics.items())) or "no topics"
        raise BringupError(f"the bag has no topic {', '.join(missing)}; it has: {have}")
    return {t: bag_topics[t] for t in bag_topics if t in wanted}


@dataclass(frozen=True, slots=True)
class Schedule:
    """Recorded log times (ns) to wall times (s, any monotonic clock) at ``rate``."""

    first_log_ns: int
    start_s: float
    rate: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate) and self.rate > 0.0):
            raise BringupError(f"rate must be a positive number, got {self.rate}")

    def due_s(self, log_ns: int) -> float:
        """When the message logged at ``log_ns`` is to be published."""
        return self.start_s + (log_ns - self.first_log_ns) / 1e9 / self.rate

    def bag_ns(self, wall_s: float) -> int:
        """The bag time at wall time ``wall_s``."""
        return self.first_log_ns + round((wall_s - self.start_s) * self.rate * 1e9)

    def clock_ns(self, wall_s: float, last_ns: int, next_log_ns: int | None) -> int:
        """The ``/clock`` value to publish at ``wall_s``: the bag time, but not before the value
        published last (``last_ns``) and not past the next message's log time."""
        now = self.bag_ns(wall_s)
        if next_log_ns is not None:
            now = min(now, next_log_ns)
        return max(now, last_ns)
