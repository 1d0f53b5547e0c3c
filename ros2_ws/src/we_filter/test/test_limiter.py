"""The output limiter's mathematics: the rate limit, exact at every finite magnitude.

The norm and the norm clamp it builds on are we_common.geometry's (tested in we_common).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from we_common.geometry import vector_norm
from we_filter.errors import WEFilterError
from we_filter.limiter import (
    MAX_STEP_S,
    MAX_STOP_RAMP_S,
    RateLimits,
    TwistRateLimiter,
    limit_change,
)

MS = 1_000_000
T0 = 100_000 * MS
FLOAT_MAX = float(np.finfo(np.float64).max)

# Every finite double: subnormals, values next to the largest float, zeros of both signs.
finite = st.floats(allow_nan=False, allow_infinity=False)
extreme = st.one_of(
    finite,
    st.sampled_from([5e-324, -5e-324, 2.2e-308, 1e-300, 3.37e307, -1.7e308, FLOAT_MAX, -0.0]),
)
vec3 = st.lists(extreme, min_size=3, max_size=3).map(np.array)
limit = st.one_of(st.floats(0.0, FLOAT_MAX), st.sampled_from([0.0, 5e-324, 1e-320, 1e-16]))


# ---------------------------------------------------------------- limit_change


def test_limit_change_reaches_a_target_within_reach_exactly():
    target = np.array([0.1, -0.2, 0.3])
    np.testing.assert_array_equal(limit_change(np.zeros(3), target, 1.0), target)


def test_limit_change_moves_max_change_along_the_segment():
    out = limit_change(np.array([1.0, 0.0, 0.0]), np.array([1.0, 3.0, 4.0]), 0.5)
    np.testing.assert_allclose(out, [1.0, 0.3, 0.4], rtol=1e-15)


def test_limit_change_of_a_difference_that_overflows_keeps_its_direction():
    out = limit_change(np.array([-1.5e308, 0.0, 0.0]), np.array([1.5e308, 0.0, 0.0]), 2.0)
    assert out[0] == -1.5e308  # 2.0 is far below one unit in the last place of 1.5e308
    out = limit_change(np.array([-1e308, 1e308, 0.0]), np.array([1e308, -1e308, 0.0]), 1e308)
    np.testing.assert_allclose(out, [-1e308 + 1e308 / math.sqrt(2), 1e308 - 1e308 / math.sqrt(2),
                                     0.0], rtol=1e-12)  # fmt: skip


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("which", ["previous", "target"])
def test_limit_change_refuses_a_non_finite_vector_as_a_we_filter_error(bad, which):
    vec = np.array([bad, 0.0, 0.0])
    previous, target = (vec, np.zeros(3)) if which == "previous" else (np.zeros(3), vec)
    with pytest.raises(WEFilterError, match="limit_change needs finite vectors"):
        limit_change(previous, target, 1.0)


@settings(max_examples=400, deadline=None)
@given(p=vec3, t=vec3, step=limit)
def test_limit_change_bound_holds_for_every_finite_input_without_warnings(p, t, step):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = limit_change(p, t, step)
        assert np.isfinite(out).all()
        with np.errstate(over="ignore"):
            moved = out - p
            reach = t - p
        assert np.isfinite(moved).all()
        assert vector_norm(moved) <= step
        if np.isfinite(reach).all() and vector_norm(reach) <= step:
            np.testing.assert_array_equal(out, t)


@settings(max_examples=300, deadline=None)
@given(
    p=st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3).map(np.array),
    t=st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3).map(np.array),
    step=st.floats(1e-9, 1e3),
)
def test_limit_change_always_makes_progress_at_ordinary_magnitudes(p, t, step):
    assume(vector_norm(t - p) > step)
    out = limit_change(p, t, step)
    assert vector_norm(out - p) == pytest.approx(step, rel=1e-9)
    assert vector_norm(t - out) == pytest.approx(vector_norm(t - p) - step, rel=1e-9, abs=1e-9)


# ---------------------------------------------------------------- RateLimits


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf])
def test_rate_limits_refuse_a_negative_or_non_finite_limit(bad):
    with pytest.raises(WEFilterError, match="must be a finite number >= 0"):
        RateLimits(linear=bad)


def test_stop_time_is_the_slower_part_and_zero_for_an_unlimited_part():
    limits = RateLimits(linear=5.0, angular=10.0)
    assert limits.stop_time_s([0.3, 0.4, 0.0, 0.0, 0.0, 2.0]) == pytest.approx(0.2)
    assert RateLimits(linear=5.0).stop_time_s([0.0, 0.0, 0.0, 0.0, 0.0, 9.0]) == 0.0
    assert not RateLimits().enabled


# ---------------------------------------------------------------- TwistRateLimiter


def test_first_command_starts_from_rest_with_the_longest_step():
    lim = TwistRateLimiter(RateLimits(linear=2.0, angular=4.0))
    out = lim.step([1.0, 0.0, 0.0, 0.0, 0.0, -1.0], T0)
    np.testing.assert_allclose(out.command, [2.0 * MAX_STEP_S, 0, 0, 0, 0, -4.0 * MAX_STEP_S])
    assert out.limited


def test_change_per_step_is_the_limit_times_the_interval_capped():
    lim = TwistRateLimiter(RateLimits(linear=2.0, angular=4.0))
    lim.record(np.zeros(6), T0)
    assert lim.step([1.0, 0, 0, 0, 0, 0], T0 + 10 * MS).command[0] == pytest.approx(0.02)
    # a 1 s silence allows no more than MAX_STEP_S worth of change
    later = lim.step([1.0, 0, 0, 0, 0, 0], T0 + 1010 * MS).command[0]
    assert later == pytest.approx(0.02 + 2.0 * MAX_STEP_S)


def test_a_clock_that_went_back_allows_no_change_and_restarts_from_the_new_time():
    lim = TwistRateLimiter(RateLimits(linear=2.0, angular=4.0))
    lim.record(np.full(6, 0.5), T0)
    back = lim.step(np.zeros(6), T0 - 5 * MS)
    np.testing.assert_array_equal(back.command, np.full(6, 0.5))
    nxt = lim.step(np.zeros(6), T0 + 5 * MS)  # 10 ms after the new reference
    assert nxt.command[0] == pytest.approx(0.5 - 0.02 / math.sqrt(3))


def test_direction_of_the_change_is_kept_per_part():
    lim = TwistRateLimiter(RateLimits(linear=1.0, angular=1.0))
    lim.record(np.zeros(6), T0)
    out = lim.step([3.0, 4.0, 0.0, 0.0, 0.0, 0.0], T0 + 10 * MS).command
    np.testing.assert_allclose(out[:3], [0.006, 0.008, 0.0])


def test_a_non_finite_target_of_a_rate_limited_part_is_a_we_filter_error():
    lim = TwistRateLimiter(RateLimits(linear=1.0, angular=1.0))
    with pytest.raises(WEFilterError, match="finite"):
        lim.step([math.nan, 0.0, 0.0, 0.0, 0.0, 0.0], T0)
    assert lim.time_ns is None  # nothing recorded


def test_a_limit_of_zero_passes_that_part_unchanged():
    lim = TwistRateLimiter(RateLimits(linear=0.0, angular=1.0))
    target = [5.0, 0.0, 0.0, 0.0, 0.0, 5.0]
    out = lim.step(target, T0)
    assert out.command[0] == 5.0
    assert out.command[5] == pytest.approx(MAX_STEP_S)


def test_new_limits_start_from_the_last_command_sent():
    lim = TwistRateLimiter(RateLimits())
    lim.step([1.0, 0, 0, 0, 0, 0], T0)
    lim.limits = RateLimits(linear=1.0, angular=1.0)
    assert lim.step(np.zeros(6), T0 + 10 * MS).command[0] == pytest.approx(0.99)


@settings(max_examples=200, deadline=None)
@given(
    start=st.lists(extreme, min_size=6, max_size=6).map(np.array),
    targets=st.lists(st.lists(extreme, min_size=6, max_size=6).map(np.array), max_size=8),
    gaps=st.lists(st.integers(-50 * MS, 200 * MS), min_size=8, max_size=8),
    a_lin=st.floats(0.0, 1e6),
    a_ang=st.floats(0.0, 1e6),
)
def test_limiter_bound_holds_for_extreme_commands_without_warnings(
    start, targets, gaps, a_lin, a_ang
):
    lim = TwistRateLimiter(RateLimits(a_lin, a_ang))
    lim.record(start, T0)
    now = T0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for target, gap in zip(targets, gaps, strict=False):
            prev, dt = lim.command, lim.step_s(now + gap)
            now += gap
            out = lim.step(target, now).command
            assert np.isfinite(out).all()
            with np.errstate(over="ignore"):
                moved = out - prev
            for part, a in ((slice(0, 3), a_lin), (slice(3, 6), a_ang)):
                if a > 0.0:
                    assert vector_norm(moved[part]) <= a * dt
                else:
                    np.testing.assert_array_equal(out[part], target[part])


# ---------------------------------------------------------------- the jerk limit


def test_rate_limits_refuse_a_jerk_limit_without_an_acceleration_limit():
    with pytest.raises(WEFilterError, match="linear_jerk=100.0 needs an acceleration limit"):
        RateLimits(linear=0.0, angular=1.0, linear_jerk=100.0)


@pytest.mark.parametrize(
    ("speed", "expected"),
    [(0.25, 0.25 / 2.5 + 2.5 / 100.0), (0.0625, 0.05), (0.01, 2.0 * math.sqrt(0.01 / 100.0))],
)
def test_stop_time_under_a_jerk_limit_is_the_s_curves(speed, expected):
    # a = 2.5 m/s², j = 100 m/s³: a²/j = 0.0625 m/s, where both formulas give 0.05 s
    limits = RateLimits(linear=2.5, angular=5.0, linear_jerk=100.0)
    assert limits.stop_time_s([speed, 0, 0, 0, 0, 0]) == pytest.approx(expected, rel=1e-12)


def test_stop_time_under_a_jerk_limit_counts_the_acceleration_to_take_back_first():
    limits = RateLimits(linear=2.5, angular=5.0, linear_jerk=100.0)
    # 2.5 m/s² to take back: 25 ms, during which the speed grows by 2.5² / 200 = 0.03125 m/s
    got = limits.stop_time_s([0.25, 0, 0, 0, 0, 0], accel=[2.5, 0, 0, 0, 0, 0])
    assert got == pytest.approx(0.025 + (0.25 + 0.03125) / 2.5 + 0.025, rel=1e-12)


def test_jerk_limit_grows_the_acceleration_by_jerk_times_the_interval():
    lim = TwistRateLimiter(RateLimits(linear=2.0, angular=4.0, linear_jerk=50.0))
    lim.record(np.zeros(6), T0)
    first = lim.step([1.0, 0, 0, 0, 0, 0], T0 + 10 * MS)
    assert lim.accel[0] == pytest.approx(0.5)  # 50 m/s³ · 10 ms, below the 2 m/s² limit
    assert first.command[0] == pytest.approx(0.005)
    lim.step([1.0, 0, 0, 0, 0, 0], T0 + 20 * MS)
    assert lim.accel[0] == pytest.approx(1.0)


def test_jerk_limit_keeps_the_acceleration_within_its_own_limit():
    lim = TwistRateLimiter(RateLimits(linear=2.0, angular=4.0, linear_jerk=1e4))
    lim.record(np.zeros(6), T0)
    lim.step([1.0, 0, 0, 0, 0, 0], T0 + 10 * MS)
    assert lim.accel[0] == pytest.approx(2.0)


def test_jerk_limited_ramp_ends_exactly_on_its_target_without_overshoot():
    lim = TwistRateLimiter(RateLimits(linear=2.0, angular=4.0, linear_jerk=50.0))
    lim.record(np.zeros(6), T0)
    target = np.array([0.3, 0.4, 0.0, 0.0, 0.0, 0.0])
    speeds = []
    for k in range(1, 200):
        speeds.append(lim.step(target, T0 + k * 10 * MS).command)
    assert all(vector_norm(s[:3]) <= 0.5 for s in speeds)
    np.testing.assert_array_equal(speeds[-1], target)
    for s in speeds:  # the change stays on the segment from rest to the target
        np.testing.assert_allclose(s[:3] * 0.5 / max(vector_norm(s[:3]), 1e-300), target[:3],
                                   atol=1e-12)  # fmt: skip


def test_reset_forgets_the_acceleration():
    lim = TwistRateLimiter(RateLimits(linear=2.0, angular=4.0, linear_jerk=50.0))
    lim.record(np.zeros(6), T0)
    lim.step([1.0, 0, 0, 0, 0, 0], T0 + 10 * MS)
    lim.reset()
    np.testing.assert_array_equal(lim.accel, np.zeros(6))


def test_acceleration_is_zero_after_a_silence_longer_than_a_step():
    lim = TwistRateLimiter(RateLimits(linear=2.0, angular=4.0, linear_jerk=50.0))
    lim.record(np.zeros(6), T0)
    lim.step([1.0, 0, 0, 0, 0, 0], T0 + 10 * MS)
    lim.step([1.0, 0, 0, 0, 0, 0], T0 + 20 * MS)
    # 1 s later the command was held: the next step starts from zero acceleration again
    before = lim.command[0]
    lim.step([1.0, 0, 0, 0, 0, 0], T0 + 1020 * MS)
    assert lim.command[0] - before == pytest.approx(50.0 * MAX_STEP_S * MAX_STEP_S)


def _stop_config(speed_share, a, j, alpha_share):
    """Limits whose stop from full speed fits MAX_STOP_RAMP_S, as the filter's check demands."""
    limits = RateLimits(linear=a, angular=10.0, linear_jerk=j)
    v_max = a * MAX_STOP_RAMP_S
    # largest speed whose S-curve stop from rest fits MAX_STOP_RAMP_S
    while limits.stop_time_s([v_max, 0, 0, 0, 0, 0]) > MAX_STOP_RAMP_S:
        v_max *= 0.99
    # an acceleration the jerk limit builds in at most 10 ms (a larger one stops in seconds)
    return limits, speed_share * v_max, alpha_share * min(a, j * 0.01)


@settings(max_examples=150, deadline=None)
@given(
    speed_share=st.floats(1e-6, 1.0),
    a=st.floats(0.5, 26.0),
    j=st.floats(1.0, 13000.0),
    alpha_share=st.floats(-1.0, 1.0),
    period_ms=st.sampled_from([1.0, 2.5, 5.0, 10.0]),  # the watchdog ticks at least every 10 ms
    direction=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
)
def test_jerk_limited_stop_is_zero_before_its_deadline_within_accel_and_jerk(
    speed_share, a, j, alpha_share, period_ms, direction
):
    limits, v, alpha = _stop_config(speed_share, a, j, alpha_share)
    u = np.array(direction)
    assume(vector_norm(u) > 1e-3)
    u = u / vector_norm(u)
    period = round(period_ms * MS)
    lim = TwistRateLimiter(limits)
    lim.record(np.zeros(6), T0 - period)  # the reference time of the state set below
    lim._command = np.concatenate((v * u, np.zeros(3)))  # moving at v, accelerating at alpha
    lim._accel = np.concatenate((alpha * u, np.zeros(3)))
    # the ramp's deadline: its stop time plus one watchdog period (we_filter.stage.stop)
    deadline = T0 + lim.stop_time_ns() + 10 * MS
    prev_accel, t = lim.accel, T0
    dt = period / 1e9
    while t < deadline:
        out = lim.step(np.zeros(6), t).command
        accel = lim.accel
        assert vector_norm(accel[:3]) <= a * (1 + 1e-9)
        assert vector_norm(accel[:3] - prev_accel[:3]) <= j * dt * (1 + 1e-9) + 1e-12
        prev_accel = accel
        if not out.any():
            break
        t += period
    assert not out.any(), f"still {out[:3]} at the deadline"
    assert vector_norm(prev_accel[:3]) <= j * dt * (1 + 1e-9) + 1e-12  # at rest, it ends
