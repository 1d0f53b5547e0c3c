"""PolicySession: what the planner node publishes, and when (no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from robot_policy import Phase, Planner, PlannerConfig, PolicyError
from robot_policy.session import PolicySession, PolicySessionConfig

DOWN = (1.0, 0.0, 0.0, 0.0)
HOME = (0.31, 0.0, 0.49)
S = 1_000_000_000  # ns per s


@pytest.fixture
def session():
    return PolicySession(Planner(PlannerConfig(goal_noise=0.0)), PolicySessionConfig(0.5))


def test_nothing_is_published_before_the_first_pose_and_opening(session):
    assert session.tick(0) is None
    session.on_opening(0.08, 0)
    assert session.tick(1) is None
    session.on_pose("panda_link0", HOME, DOWN, 2)
    assert session.tick(3) is not None


def test_fresh_state_gives_the_planners_action(session):
    session.on_pose("panda_link0", HOME, DOWN, 0)
    session.on_opening(0.08, 0)
    tick = session.tick(S // 100)
    assert not tick.stale
    assert tick.phase is Phase.ABOVE_PICK
    assert np.linalg.norm(tick.action[:3]) > 0.1  # heading for the pick pose
    np.testing.assert_array_equal(tick.action, tick.output.action)


@pytest.mark.parametrize("stale", ["pose", "opening"])
def test_stale_state_gives_a_zero_action(session, stale):
    session.on_pose("panda_link0", HOME, DOWN, 0)
    session.on_opening(0.08, 0)
    if stale == "pose":
        session.on_opening(0.08, S)
    else:
        session.on_pose("panda_link0", HOME, DOWN, S)
    tick = session.tick(S)
    assert tick.stale
    np.testing.assert_array_equal(tick.action, np.zeros(7))


@pytest.mark.parametrize(
    ("frame", "position", "orientation", "match"),
    [
        ("world", HOME, DOWN, "'world'"),
        ("", HOME, DOWN, "frame_id"),
        ("panda_link0", (math.nan, 0.0, 0.4), DOWN, "non-finite"),
        ("panda_link0", (0.3, 0.0), DOWN, "position"),
        ("panda_link0", HOME, (0.0, 0.0, 0.0, 2.0), "unit quaternion"),
    ],
)
def test_bad_pose_is_refused_and_the_last_good_one_ages(
    session, frame, position, orientation, match
):
    session.on_pose("panda_link0", HOME, DOWN, 0)
    session.on_opening(0.08, S)
    verdict = session.on_pose(frame, position, orientation, S)
    assert not verdict.accepted
    assert match in verdict.reason
    assert session.tick(S).stale


@pytest.mark.parametrize("opening", [math.nan, math.inf, -0.5, "wide"])
def test_bad_opening_is_refused(session, opening):
    assert not session.on_opening(opening, 0).accepted


def test_reset_restarts_the_task(session):
    session.on_pose("panda_link0", HOME, DOWN, 0)
    session.on_opening(0.08, 0)
    session.tick(1)
    session.reset(4)
    assert session.planner.phase is Phase.ABOVE_PICK


def test_session_config_refuses_a_non_positive_timeout():
    with pytest.raises(PolicyError, match="state_timeout"):
        PolicySessionConfig(0.0)
