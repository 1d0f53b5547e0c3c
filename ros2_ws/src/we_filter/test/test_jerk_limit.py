"""The jerk limit in the filter: its refusals, and a session's stop under it ending by the
deadline within the acceleration and jerk limits (the limiter's own mathematics:
test_limiter.py)."""

from __future__ import annotations

import numpy as np
import pytest
from we_common.geometry import vector_norm
from we_filter.errors import WEFilterError
from we_filter.limiter import MAX_STEP_S
from we_filter.parameters import FilterSessionConfig
from we_filter.session import WATCHDOG_PERIOD_S, FilterSession
from we_filter.stamped import StampedTwist

S = 1_000_000_000
MS = 1_000_000
T0 = 100 * S
WATCHDOG_NS = round(WATCHDOG_PERIOD_S * S)
GENERIC = {  # we_bringup's generic.yaml
    "max_linear": 0.25, "max_angular": 0.5, "max_linear_accel": 2.5, "max_angular_accel": 5.0,
    "max_linear_jerk": 100.0, "max_angular_jerk": 200.0,
}  # fmt: skip


def test_a_jerk_limit_whose_stop_from_full_speed_is_too_long_is_refused_with_the_s_curve_time():
    with pytest.raises(WEFilterError, match=r"max_linear_jerk = 20.0 .* would take 0.224 s"):
        FilterSessionConfig(**{**GENERIC, "max_linear_jerk": 20.0})  # 2 sqrt(0.25 / 20) > 0.15 s


def test_a_jerk_limit_without_an_acceleration_limit_is_refused():
    with pytest.raises(WEFilterError, match="max_angular_jerk = 200.0 .* needs an acceleration"):
        FilterSessionConfig(**{**GENERIC, "max_angular_accel": 0.0})


def test_stop_ramp_bound_is_the_s_curve_time_from_full_speed():
    assert FilterSessionConfig(**GENERIC).stop_ramp_bound_s == pytest.approx(0.125)  # 0.1 + 0.025


def test_a_deadman_stop_under_a_jerk_limit_ends_by_the_deadline_within_accel_and_jerk():
    s = FilterSession(
        FilterSessionConfig(
            mode="passthrough", robot_timeout_s=5.0, max_output_gap_s=1.0, **GENERIC
        )  # fmt: skip
    )
    fast = np.array([0.25, 0.0, 0.0, 0.0, 0.0, 0.5])
    s.on_robot_twist(StampedTwist(T0, "base", fast), T0)
    outputs = []
    t = T0
    for k in range(15):  # the operator at 50 Hz for 0.3 s
        t = T0 + k * 20 * MS
        outputs.append((t, s.on_human_twist(StampedTwist(t, "base", fast), t).twist.twist))
    t_h = t
    deadline = t_h + 200 * MS  # human_time + human_timeout_s
    while (when := s.deadline_ns()) is not None and len(outputs) < 1000:
        t = max(t + WATCHDOG_NS, when) if when > t else t + WATCHDOG_NS
        res = s.tick(t)
        if res.twist is not None:
            outputs.append((t, res.twist.twist))
    assert outputs[14][1][0] > 0.2  # it was moving when the operator stopped
    moving = [t for t, v in outputs if v.any()]
    assert moving[-1] < deadline
    assert not outputs[-1][1].any()
    # acceleration and jerk as the limiter measures them (dt capped at MAX_STEP_S), from rest
    prev_t, prev_v, prev_a = None, np.zeros(6), np.zeros(6)
    for t, v in outputs:
        dt = MAX_STEP_S if prev_t is None else min((t - prev_t) / S, MAX_STEP_S)
        acc = (v - prev_v) / dt
        assert vector_norm(acc[:3]) <= 2.5 * (1 + 1e-9)
        assert vector_norm(acc[3:]) <= 5.0 * (1 + 1e-9)
        assert vector_norm(acc[:3] - prev_a[:3]) <= 100.0 * dt * (1 + 1e-9) + 1e-12, t
        assert vector_norm(acc[3:] - prev_a[3:]) <= 200.0 * dt * (1 + 1e-9) + 1e-12, t
        prev_t, prev_v, prev_a = t, v, acc
    assert s.counters["anticipated_stops"] == 1
