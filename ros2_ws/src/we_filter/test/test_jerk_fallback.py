"""The jerk limiter's fallback: an acceleration that points across or against the change.

``jerk_limited_change`` points the acceleration at the target when the jerk bound allows it;
otherwise (an acceleration across the change) it turns the acceleration towards the target by
``jerk_limit * dt`` per step. These properties drive the limiter step by step towards a fixed
target from a state whose acceleration points away from the change (the limiter must reverse
it), over the configurations the node accepts (``max_linear`` up to 3 m/s, ``max_linear_accel``
up to 26 m/s², ``max_linear_jerk`` up to 13000 m/s³, a stop from full speed within
``MAX_STOP_RAMP_S``), at the steps the session takes (1 ms inputs, 10 ms ticks, 30-60 Hz inputs).

Found: an acceleration *across* the change (90-135 degrees from it) can overshoot by more than
that tolerance at low jerk limits (0.041 m/s at 23.3 m/s², 385 m/s³, 1 ms steps; a stop reversed
by 0.024 m/s): the last test states it, marked as an expected failure until the fallback is
reworked.

Tolerance: the velocity change of one acceleration-limited step, ``a_max * dt``. An overshoot
(the velocity passing the target along the change) within it is the discretisation of one step;
the zero a stop ramp is forced to at its deadline (``stop_time_part_s + WATCHDOG_PERIOD_S``, the
session's) is then within the acceleration limit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from we_filter.limiter import MAX_STOP_RAMP_S, jerk_limited_change, stop_time_part_s
from we_filter.stops import WATCHDOG_PERIOD_S

X, Y = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
MAX_STEPS = 5000


def drive(v0, a0, target, accel_limit, jerk_limit, dt):
    """Step the limiter from ``(v0, a0)`` until it lands on ``target``: the velocities."""
    v, a, path = v0, a0, []
    for _ in range(MAX_STEPS):
        nxt = jerk_limited_change(v, a, target, accel_limit, jerk_limit, dt)
        v, a = nxt, (nxt - v) / dt
        path.append(v)
        if (v == target).all():
            break
    return path


def overshoot(path, v0, target) -> float:
    """How far the velocity went past the target along the change ``target - v0`` (m/s)."""
    u = (target - v0) / np.linalg.norm(target - v0)
    return max(0.0, max(float((v - target) @ u) for v in path))


configs = st.tuples(
    st.floats(0.05, 3.0),  # max_linear (m/s)
    st.floats(1.0, 26.0),  # max_linear_accel (m/s^2)
    st.floats(math.log(10.0), math.log(13000.0)),  # log max_linear_jerk (m/s^3)
)


def accepted(max_linear, accel_limit, jerk_limit) -> bool:
    """The node's refusal rule: a stop from full speed within MAX_STOP_RAMP_S."""
    return stop_time_part_s(max_linear, accel_limit, jerk_limit) <= MAX_STOP_RAMP_S


def reachable_accel(max_linear, accel_limit, jerk_limit) -> float:
    """The largest acceleration a command within ``max_linear`` can have: building up ``a``
    under the jerk limit changes the speed by ``a² / (2 j)``."""
    return min(accel_limit, math.sqrt(2.0 * jerk_limit * max_linear))


def assert_reaches_the_target_without_overshoot(config, speed, change, accel, angle, dt):
    """From ``v0`` (``speed`` along y) to ``target = v0 + change`` (along x), the acceleration
    ``angle`` from the change: it lands on the target, past it by at most one a*dt step."""
    max_linear, accel_limit, jerk_limit = config[0], config[1], math.exp(config[2])
    assume(accepted(max_linear, accel_limit, jerk_limit))
    v0 = speed * max_linear * Y
    target = v0 + change * max_linear * X
    a0 = (
        accel
        * reachable_accel(max_linear, accel_limit, jerk_limit)
        * (math.cos(angle) * X + math.sin(angle) * Y)
    )
    path = drive(v0, a0, target, accel_limit, jerk_limit, dt)
    assert (path[-1] == target).all(), "never reached the target"
    assert overshoot(path, v0, target) <= accel_limit * dt


@settings(max_examples=150, deadline=None, derandomize=True)
@given(
    config=configs,
    speed=st.floats(0.0, 1.0),  # share of max_linear
    change=st.floats(0.01, 1.0),  # |target - v0|, share of max_linear
    accel=st.floats(0.0, 1.0),  # |a0|, share of the reachable acceleration
    angle=st.floats(0.75 * math.pi, math.pi),  # from the change: pointing against it
    dt=st.sampled_from([0.001, 0.01, 1 / 60, 1 / 30]),
)
def test_an_acceleration_against_the_change_is_reversed_without_overshoot(
    config, speed, change, accel, angle, dt
):
    assert_reaches_the_target_without_overshoot(config, speed, change, accel, angle, dt)


@settings(max_examples=150, deadline=None, derandomize=True)
@given(
    config=configs,
    speed=st.floats(0.01, 1.0),
    accel=st.floats(0.0, 1.0),
    angle=st.floats(0.75 * math.pi, math.pi),  # from -v0: against the stop
    dt=st.sampled_from([0.001, 0.01]),  # the stop ramp's steps: 1 kHz inputs, 10 ms ticks
)
def test_a_stop_reversing_the_acceleration_is_at_zero_by_its_deadline_within_one_step(
    config, speed, accel, angle, dt
):
    max_linear, accel_limit, jerk_limit = config[0], config[1], math.exp(config[2])
    assume(accepted(max_linear, accel_limit, jerk_limit))
    v0 = speed * max_linear * X
    a0 = (
        accel
        * reachable_accel(max_linear, accel_limit, jerk_limit)
        * (-math.cos(angle) * X + math.sin(angle) * Y)
    )  # angle from -v0
    path = drive(v0, a0, np.zeros(3), accel_limit, jerk_limit, dt)
    assert not path[-1].any(), "never stopped"
    alpha = float(np.linalg.norm(a0))
    deadline_s = stop_time_part_s(speed * max_linear, accel_limit, jerk_limit, alpha)
    at_deadline = path[min(len(path), math.floor((deadline_s + WATCHDOG_PERIOD_S) / dt)) - 1]
    assert np.linalg.norm(at_deadline) <= accel_limit * dt  # the forced zero: one step at most
    assert overshoot(path, v0, np.zeros(3)) <= accel_limit * dt  # it never reverses the motion


@pytest.mark.xfail(
    strict=True,
    reason="known (issue 18 notes): an acceleration across the change overshoots the target by "
    "more than one a*dt step at low jerk limits (here 0.041 m/s, 1.8 steps of 0.023)",
)
@settings(max_examples=300, deadline=None)
@given(
    config=configs,
    speed=st.floats(0.0, 1.0),
    change=st.floats(0.01, 1.0),
    accel=st.floats(0.0, 1.0),
    angle=st.floats(0.5 * math.pi, 0.75 * math.pi),  # across the change
    dt=st.sampled_from([0.001, 0.01, 1 / 60, 1 / 30]),
)
@example(config=(0.83, 23.3, math.log(385.0)), speed=0.2, change=1.0, accel=0.5,
         angle=0.5 * math.pi, dt=0.001)  # fmt: skip
def test_an_acceleration_across_the_change_is_turned_without_overshoot(
    config, speed, change, accel, angle, dt
):
    assert_reaches_the_target_without_overshoot(config, speed, change, accel, angle, dt)
