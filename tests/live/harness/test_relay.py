"""The relay's link model without ROS: seeded independent drops, a fixed delay, order kept."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st
from we_bringup.errors import BringupError

from .relay import LinkModel, LinkSettings

MS = 1_000_000


def test_a_link_without_loss_or_delay_passes_every_message_at_once_in_order():
    link = LinkModel(LinkSettings())
    assert all(link.offer(k, 0) for k in range(10))
    assert link.due(0) == list(range(10))
    assert link.counts.released == 10


def test_a_delayed_message_comes_out_no_earlier_than_its_delay():
    link = LinkModel(LinkSettings(delay_s=0.05))
    link.offer("a", 10 * MS)
    link.offer("b", 20 * MS)
    assert link.due(59 * MS) == []
    assert link.next_release_ns() == 60 * MS
    assert link.due(60 * MS) == ["a"]
    assert link.counts.in_flight == 1
    assert link.due(100 * MS) == ["b"]
    assert link.next_release_ns() is None


def test_the_same_seed_loses_the_same_messages_whatever_the_delay():
    def lost(settings: LinkSettings) -> list[int]:
        link = LinkModel(settings)
        return [k for k in range(500) if not link.offer(k, 0)]

    first = lost(LinkSettings(drop_fraction=0.3, seed=5))
    assert first == lost(LinkSettings(drop_fraction=0.3, seed=5, delay_s=0.2))
    assert first != lost(LinkSettings(drop_fraction=0.3, seed=6))
    assert 100 <= len(first) <= 200  # 30 % of 500, give or take four standard deviations


@given(drop=st.floats(0.0, 1.0), seed=st.integers(0, 2**31 - 1), n=st.integers(0, 300))
def test_every_message_is_either_dropped_or_released_once_in_order(drop, seed, n):
    link = LinkModel(LinkSettings(drop_fraction=drop, seed=seed, delay_s=0.01))
    kept = [k for k in range(n) if link.offer(k, k * MS)]
    released = link.due(n * MS + 10 * MS)
    assert released == kept
    counts = link.counts
    assert (counts.received, counts.dropped, counts.released) == (n, n - len(kept), len(kept))
    if drop == 0.0:
        assert kept == list(range(n))
    if drop == 1.0:
        assert kept == []


@pytest.mark.parametrize(
    ("settings", "match"),
    [
        ({"drop_fraction": 1.5}, "drop_fraction 1.5"),
        ({"drop_fraction": -0.1}, "drop_fraction -0.1"),
        ({"delay_s": -1.0}, "delay_s -1.0"),
        ({"delay_s": float("nan")}, "delay_s nan"),
        ({"delay_s": 11.0}, "delay_s 11.0"),
        ({"seed": 1.5}, "seed 1.5"),
    ],
)
def test_settings_outside_their_ranges_are_refused_by_name(settings, match):
    with pytest.raises(BringupError, match=match):
        LinkSettings(**settings)
