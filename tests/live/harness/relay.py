"""A lossy, slow link between a publisher and a subscriber, without ROS: what the relay node does.

:class:`LinkModel` decides, per message offered to it, whether the link loses it (a seeded
``random.Random``: each message is dropped with probability ``drop_fraction``, independently of
the others, so a run with the same seed loses the same messages) and when it comes out
(``delay_s`` after it went in, the same for every message, so the order is kept). Times are
integer nanoseconds on the caller's clock; the relay node uses ``time.monotonic_ns()``, not the
ROS clock, so that a delay is real time even when the nodes run on a simulated ``/clock``.

The messages are opaque to it (the relay passes serialised bytes): the link never looks inside,
so a delayed message keeps the stamp its publisher gave it, as a slow network would.
"""

from __future__ import annotations

import math
import random
from collections import deque
from dataclasses import dataclass
from typing import Generic, TypeVar

from we_bringup.errors import BringupError

__all__ = ["LinkCounts", "LinkModel", "LinkSettings"]

NS_PER_S = 1_000_000_000
MAX_DELAY_S = 10.0

Message = TypeVar("Message")


@dataclass(frozen=True, slots=True)
class LinkSettings:
    """What the link does: ``drop_fraction`` in [0, 1], ``delay_s`` in [0, 10], ``seed``."""

    drop_fraction: float = 0.0
    delay_s: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not (isinstance(self.drop_fraction, int | float) and 0.0 <= self.drop_fraction <= 1.0):
            raise BringupError(f"drop_fraction {self.drop_fraction!r} is not in [0, 1]")
        if not (
            isinstance(self.delay_s, int | float)
            and math.isfinite(self.delay_s)
            and 0.0 <= self.delay_s <= MAX_DELAY_S
        ):
            raise BringupError(f"delay_s {self.delay_s!r} is not in [0, {MAX_DELAY_S}]")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool):
            raise BringupError(f"seed {self.seed!r} is not an integer")

    @property
    def delay_ns(self) -> int:
        return round(self.delay_s * NS_PER_S)


@dataclass(frozen=True, slots=True)
class LinkCounts:
    """Messages offered to the link, dropped by it, and released from it so far."""

    received: int
    dropped: int
    released: int

    @property
    def in_flight(self) -> int:
        return self.received - self.dropped - self.released


class LinkModel(Generic[Message]):
    """The link of :class:`LinkSettings`: :meth:`offer` messages in, :meth:`due` takes them out."""

    def __init__(self, settings: LinkSettings) -> None:
        self.settings = settings
        self._rng = random.Random(settings.seed)
        self._queue: deque[tuple[int, Message]] = deque()
        self._received = 0
        self._dropped = 0
        self._released = 0

    def offer(self, message: Message, now_ns: int) -> bool:
        """Put ``message`` on the link at ``now_ns``; False when the link loses it.

        One random draw per message whatever the drop fraction, so that the messages a seed
        loses do not depend on the delay.
        """
        self._received += 1
        if self._rng.random() < self.settings.drop_fraction:
            self._dropped += 1
            return False
        self._queue.append((now_ns + self.settings.delay_ns, message))
        return True

    def due(self, now_ns: int) -> list[Message]:
        """The messages whose time to come out is at or before ``now_ns``, in the order they
        went in; they leave the link."""
        out = []
        while self._queue and self._queue[0][0] <= now_ns:
            out.append(self._queue.popleft()[1])
        self._released += len(out)
        return out

    def next_release_ns(self) -> int | None:
        """When the next message comes out (None: the link is empty)."""
        return self._queue[0][0] if self._queue else None

    @property
    def counts(self) -> LinkCounts:
        return LinkCounts(self._received, self._dropped, self._released)
