"""The robot_policy node's parameter table (no ROS)."""

from __future__ import annotations

import array

import pytest
from robot_policy import PlannerConfig, PolicyError
from robot_policy.parameters import PARAMETERS, settings_from_parameters


def test_defaults_are_the_library_defaults():
    settings = settings_from_parameters({})
    assert settings.planner == PlannerConfig()
    assert settings.rate_hz == 60.0


@pytest.mark.parametrize("spec", PARAMETERS, ids=lambda s: s.name)
def test_every_default_lies_in_its_range(spec):
    if spec.bounds is not None:
        assert spec.bounds[0] <= spec.default <= spec.bounds[1]
    else:
        assert isinstance(spec.default, list)
        assert all(isinstance(v, float) for v in spec.default)
    assert spec.description


def test_double_arrays_arrive_as_lists_or_arrays():
    settings = settings_from_parameters(
        {"pick_position": array.array("d", [0.5, -0.1, 0.15]), "place_position": [0.4, 0.3, 0.3]}
    )
    assert settings.planner.pick_position == (0.5, -0.1, 0.15)
    assert settings.planner.place_position == (0.4, 0.3, 0.3)


def test_goal_out_of_reach_is_refused_at_start():
    with pytest.raises(PolicyError, match="out of reach"):
        settings_from_parameters({"place_position": [1.5, 0.0, 0.3]})


def test_unknown_parameter_is_refused():
    with pytest.raises(PolicyError, match="gain"):
        settings_from_parameters({"gain": 1.0})
