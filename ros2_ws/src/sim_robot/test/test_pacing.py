"""Ticks paced by the wall clock: a late tick is made up, a long stall is dropped."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st
from sim_robot.errors import SimRobotError
from sim_robot.pacing import TickPacer

PERIOD = 1.0 / 60.0


def test_the_first_call_runs_one_tick():
    assert TickPacer(PERIOD).due(100.0) == 1


def test_calls_one_period_apart_run_one_tick_each_despite_jitter():
    pacer = TickPacer(PERIOD)
    jitter = [0.0, 0.4, -0.4, 0.3, -0.2, 0.45, -0.45]
    assert [pacer.due(100.0 + k * PERIOD + j * PERIOD) for k, j in enumerate(jitter)] == [1] * 7


def test_a_call_before_the_next_tick_is_due_runs_none():
    pacer = TickPacer(PERIOD)
    pacer.due(100.0)
    assert pacer.due(100.0 + 0.4 * PERIOD) == 0


def test_ticks_missed_behind_a_slow_tick_are_made_up():
    pacer = TickPacer(PERIOD)
    pacer.due(100.0)
    # a 50 ms camera render: the next call comes 3 periods late
    assert pacer.due(100.0 + 4 * PERIOD) == 4
    assert pacer.due(100.0 + 5 * PERIOD) == 1


def test_a_backlog_larger_than_one_call_is_made_up_over_the_next_calls():
    pacer = TickPacer(PERIOD, max_per_call=4, max_backlog=15)
    pacer.due(100.0)
    assert [pacer.due(100.0 + (10 + k) * PERIOD) for k in range(4)] == [4, 4, 4, 1]
    assert pacer.dropped == 0


def test_a_stall_beyond_the_backlog_limit_is_dropped_and_counted():
    pacer = TickPacer(PERIOD, max_per_call=4, max_backlog=15)
    pacer.due(100.0)
    assert pacer.due(100.0 + 60 * PERIOD) == 1  # one second stopped: go on from now
    assert pacer.dropped == 59
    assert pacer.due(100.0 + 61 * PERIOD) == 1


@given(st.lists(st.floats(0.0, 3.0), min_size=1, max_size=200))
def test_over_any_call_pattern_the_ticks_run_match_the_elapsed_periods(gaps):
    # Calls at arbitrary gaps (in periods) no longer than the backlog limit: every due tick
    # runs eventually, none twice; the ticks run never exceed those due.
    pacer = TickPacer(PERIOD, max_per_call=4, max_backlog=1000)
    now, run = 0.0, pacer.due(0.0)
    for gap in gaps:
        now += gap * PERIOD
        run += pacer.due(now)
        due = int((now / PERIOD) + 0.5) + 1
        assert run <= due
    for _ in range(1000):  # calls at the same instant drain the backlog, four at a time
        step = pacer.due(now)
        run += step
        if step == 0:
            break
    assert run == int((now / PERIOD) + 0.5) + 1


@pytest.mark.parametrize(
    ("period", "kwargs"),
    [
        (0.0, {}),
        (-1.0, {}),
        (PERIOD, {"max_per_call": 0}),
        (PERIOD, {"max_per_call": 5, "max_backlog": 4}),
    ],
)
def test_bad_settings_are_refused(period, kwargs):
    with pytest.raises(SimRobotError):
        TickPacer(period, **kwargs)
