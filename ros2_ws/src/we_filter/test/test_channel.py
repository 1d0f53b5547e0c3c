"""Channel objects: the twist, gripper and whole-action streams; clamps, limiter, output."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from we_common.geometry import vector_norm
from we_filter.channel import (
    ACTION_LABELS,
    GRIPPER,
    GRIPPER_LABELS,
    TWIST,
    TWIST_LABELS,
    Channel,
)
from we_filter.factory import make_filter
from we_filter.limiter import MAX_STEP_S
from we_filter.parameters import FilterSessionConfig
from we_filter.stamped import StampedScalar

T0 = 100_000_000_000
CONFIG = FilterSessionConfig(max_linear=0.5, max_angular=1.0, max_gripper=0.05)


def channel(name: str, config: FilterSessionConfig = CONFIG) -> Channel:
    parts = {"twist": (TWIST,), "gripper": (GRIPPER,), "action": (TWIST, GRIPPER)}[name]
    dof = sum(p.dof for p in parts)
    return Channel(name, parts, make_filter("passthrough", dof=dof), config)


@pytest.mark.parametrize(
    ("name", "dof", "labels", "has_limiter"),
    [
        ("twist", 6, TWIST_LABELS, True),
        ("gripper", 1, GRIPPER_LABELS, False),
        ("action", 7, ACTION_LABELS, True),
    ],
)
def test_each_channel_has_its_dof_labels_and_limiter(name, dof, labels, has_limiter):
    ch = channel(name)
    assert (ch.dof, ch.labels) == (dof, labels)
    assert (ch.limiter is not None) == has_limiter
    assert ch.zeros().shape == (dof,)
    assert ch.window.maxlen == CONFIG.diagnostics_window


def test_twist_clamp_scales_the_linear_and_angular_norms_separately():
    vec, clamped = channel("twist").clamp(np.array([0.3, 0.4, 0.0, 0.0, 0.0, 2.0]), CONFIG)
    np.testing.assert_allclose(vec, [0.3, 0.4, 0.0, 0.0, 0.0, 1.0])
    assert clamped


def test_gripper_clamp_bounds_the_magnitude_and_says_when_it_acted():
    ch = channel("gripper")
    vec, clamped = ch.clamp(np.array([-0.2]), CONFIG)
    assert vec[0] == pytest.approx(-0.05)
    assert clamped
    small = np.array([0.01])
    vec, clamped = ch.clamp(small, CONFIG)
    np.testing.assert_array_equal(vec, small)
    assert not clamped


_component = st.floats(-3.0, 3.0)


@settings(max_examples=100, deadline=None)
@given(st.lists(_component, min_size=7, max_size=7))
def test_action_clamp_is_the_twist_clamp_then_the_gripper_clamp(values):
    u = np.array(values)
    action, clamped = channel("action").clamp(u, CONFIG)
    twist, twist_clamped = channel("twist").clamp(u[:6], CONFIG)
    gripper, gripper_clamped = channel("gripper").clamp(u[6:], CONFIG)
    np.testing.assert_array_equal(action, np.concatenate((twist, gripper)))
    assert clamped == (twist_clamped or gripper_clamped)
    assert vector_norm(action[:3]) <= 0.5
    assert vector_norm(action[3:6]) <= 1.0
    assert abs(action[6]) <= 0.05


def test_the_action_is_published_as_a_twist_and_a_gripper_command():
    out = channel("action").output(T0, "base", np.arange(7.0))
    assert (out.twist.stamp_ns, out.twist.frame_id) == (T0, "base")
    np.testing.assert_array_equal(out.twist.twist, np.arange(6.0))
    assert out.gripper == StampedScalar(T0, 6.0)


def test_the_gripper_channel_publishes_only_a_gripper_command():
    out = channel("gripper").output(T0, "", np.array([0.02]))
    assert out.twist is None
    assert out.gripper == StampedScalar(T0, 0.02)


def test_the_action_limiter_bounds_the_twist_part_and_passes_the_gripper():
    ch = channel("action")
    target = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 1.0, 0.05])
    limited = ch.limit(target, T0, CONFIG)
    assert limited.limited
    np.testing.assert_allclose(limited.command[:6], target[:6] * MAX_STEP_S / 0.1)  # from rest
    assert limited.command[6] == 0.05
    np.testing.assert_array_equal(ch.limiter.command, np.zeros(6))  # nothing recorded yet


def test_the_gripper_channel_has_no_rate_limit():
    ch = channel("gripper")
    limited = ch.limit(np.array([0.05]), T0, CONFIG)
    assert not limited.limited
    assert limited.command[0] == 0.05
    assert ch.stop_time_ns() is None


def test_an_action_stop_ramps_the_twist_and_zeroes_the_gripper_at_once():
    ch = channel("action")
    ch.record(np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.05]), T0)
    deadline = T0 + 200_000_000
    step = ch.ramp_step(T0 + 10_000_000, deadline)
    assert step[0] == pytest.approx(0.5 - 5.0 * 0.01)  # 5 m/s² for 10 ms
    assert step[6] == 0.0
    past = ch.ramp_step(T0 + 300_000_000, deadline)
    np.testing.assert_array_equal(past, np.zeros(7))


def test_acceptance_of_the_action_window_splits_twist_and_gripper_columns():
    ch = channel("action")
    ch.window.append(np.array([True] * 6 + [False]))
    ch.window.append(np.array([False] * 6 + [True]))
    np.testing.assert_array_equal(ch.acceptance(TWIST), [[1.0] * 6, [0.0] * 6])
    np.testing.assert_array_equal(ch.acceptance(GRIPPER), [[0.0], [1.0]])
    assert ch.acceptance(TWIST).shape == (2, 6)
    assert channel("twist").acceptance(TWIST).shape == (0, 6)  # no step yet


def test_configure_resizes_the_window_and_keeps_the_latest_steps():
    ch = channel("gripper")
    for flag in (True, False, False):
        ch.window.append(np.array([flag]))
    ch.configure(CONFIG.with_changes({"diagnostics_window": 2}))
    np.testing.assert_array_equal(ch.acceptance(GRIPPER), [[0.0], [0.0]])
