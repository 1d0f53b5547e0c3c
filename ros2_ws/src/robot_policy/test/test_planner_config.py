"""PlannerConfig validation, including the reach check of every goal."""

from __future__ import annotations

import math

import numpy as np
import pytest
from robot_policy import PlannerConfig, PolicyError


def test_default_goals_are_within_reach():
    config = PlannerConfig()
    names = [name for name, _, _ in config.nominal_waypoints()]
    assert names == ["above_pick", "pick", "lift", "carry", "place"]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"pick_position": (1.2, 0.0, 0.1)}, r"pick goal .* out of reach"),
        ({"place_position": (0.0, -1.0, 0.3)}, r"carry goal .* out of reach"),
        ({"place_position": (0.3, 0.0, 1.0)}, r"place goal .* out of reach"),
        ({"lift_height": 0.9}, r"lift goal .* out of reach"),
        ({"pick_position": (0.5, 0.0, 0.0)}, "min_goal_height"),
    ],
)
def test_goal_outside_the_arms_reach_is_refused_naming_it(kwargs, match):
    with pytest.raises(PolicyError, match=match):
        PlannerConfig(**kwargs)


def test_reach_check_allows_for_the_worst_case_noise():
    # Wrist (0.78, 0, 0.333 + 0.3378) is 0.850 m from the shoulder: 5 mm inside the reach.
    at_edge = (0.78, 0.0, 0.333 + 0.3378 - 0.2104)
    PlannerConfig(place_position=at_edge, goal_noise=0.0)
    with pytest.raises(PolicyError, match=r"place goal .*noise"):
        PlannerConfig(place_position=at_edge, goal_noise=0.02)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("pick_position", (0.5, 0.0), "pick_position"),
        ("place_position", (0.5, math.nan, 0.3), r"place_position\[1\]"),
        ("pick_orientation", (0.0, 0.0, 0.0, 0.0), "unit quaternion"),
        ("seed", -3, "seed"),
        ("k_position", 0.0, "k_position"),
        ("max_linear_speed", -1.0, "max_linear_speed"),
        ("max_approach_speed", 1.0, "max_approach_speed"),
        ("goal_noise", -0.01, "goal_noise"),
        ("open_threshold", 0.09, "open_threshold"),
        ("stall_time", math.inf, "stall_time"),
    ],
)
def test_bad_settings_are_refused_naming_them(field, value, match):
    with pytest.raises(PolicyError, match=match):
        PlannerConfig(**{field: value})


def test_orientations_are_stored_normalised():
    config = PlannerConfig(pick_orientation=(2.0, 0.0, 0.0, 0.0))
    np.testing.assert_allclose(config.pick_orientation, (1.0, 0.0, 0.0, 0.0))
