"""The robot_policy node's parameter table (no ROS)."""

from __future__ import annotations

import array
from dataclasses import fields

import pytest
from robot_policy import PlannerConfig, PolicyError
from robot_policy.config import RANGES
from robot_policy.parameters import FIELD_OF, PARAMETERS, settings_from_parameters
from robot_policy.session import PolicySessionConfig
from we_common.parameters import check_parameter

SPECS = {spec.name: spec for spec in PARAMETERS}


def test_defaults_are_the_library_defaults():
    settings = settings_from_parameters({})
    assert settings.planner == PlannerConfig()
    assert settings.session == PolicySessionConfig()
    assert settings.rate_hz == 60.0


@pytest.mark.parametrize("spec", PARAMETERS, ids=lambda s: s.name)
def test_every_default_passes_its_own_check(spec):
    assert check_parameter(spec, spec.default) == spec.default
    assert spec.description
    assert spec.read_only


PLANNER_FIELDS = {f.name for f in fields(PlannerConfig)}


@pytest.mark.parametrize("name", sorted(n for n in SPECS if FIELD_OF.get(n) in PLANNER_FIELDS))
def test_a_planner_parameter_has_the_configs_default_and_range(name):
    assert SPECS[name].default == getattr(PlannerConfig(), FIELD_OF[name])
    assert SPECS[name].bounds == RANGES.get(FIELD_OF[name])


def test_every_range_of_the_config_is_a_parameters_range():
    parameter_of = {field: name for name, field in FIELD_OF.items()}
    assert {field: SPECS[parameter_of[field]].bounds for field in RANGES} == dict(RANGES)


def test_every_parameter_name_follows_the_naming_rule():
    assert not {n for n in SPECS if n.endswith(("_speed", "_timeout", "_height", "_tolerance"))}


@pytest.mark.parametrize(
    ("name", "length"),
    [
        ("pick_position_m", 3),
        ("place_position_m", 3),
        ("pick_orientation", 4),
        ("place_orientation", 4),
    ],
)
def test_positions_and_quaternions_are_double_arrays_of_their_length(name, length):
    assert (SPECS[name].kind, SPECS[name].length) == ("double_array", length)


def test_seed_is_an_integer_and_the_rest_doubles():
    scalars = {name: spec.kind for name, spec in SPECS.items() if spec.kind != "double_array"}
    assert scalars.pop("seed") == "integer"
    assert set(scalars.values()) == {"double"}


def test_double_arrays_arrive_as_lists_or_arrays():
    settings = settings_from_parameters(
        {
            "pick_position_m": array.array("d", [0.5, -0.1, 0.15]),
            "place_position_m": [0.4, 0.3, 0.3],
        }
    )
    assert settings.planner.pick_position == (0.5, -0.1, 0.15)
    assert settings.planner.place_position == (0.4, 0.3, 0.3)


def test_goal_out_of_reach_is_refused_at_start():
    with pytest.raises(PolicyError, match="out of reach"):
        settings_from_parameters({"place_position_m": [1.5, 0.0, 0.3]})


@pytest.mark.parametrize(
    ("old", "new"), sorted((field, name) for name, field in FIELD_OF.items() if field != name)
)
def test_a_former_name_is_refused_naming_the_new_one(old, new):
    with pytest.raises(PolicyError, match=f"'{old}' was renamed '{new}'"):
        settings_from_parameters({old: SPECS[new].default})


def test_unknown_parameter_is_refused():
    with pytest.raises(PolicyError, match="gain"):
        settings_from_parameters({"gain": 1.0})


@pytest.mark.parametrize(
    ("values", "match"),
    [
        ({"pick_position_m": [0.5, 0.0]}, "'pick_position_m' .* has 2 values, expected 3"),
        ({"place_orientation": [1.0, 0.0, 0.0]}, "'place_orientation' .* expected 4"),
        ({"k_position": 3}, "'k_position' = 3 has type int"),
        ({"rate_hz": 0.5}, r"'rate_hz' = 0.5 is not in \[1.0, 500.0\]"),
        ({"state_timeout_s": 20.0}, "'state_timeout_s'"),
        ({"seed": -1}, "'seed' = -1"),
    ],
)
def test_a_value_its_spec_refuses_is_a_policy_error_naming_it(values, match):
    with pytest.raises(PolicyError, match=match):
        settings_from_parameters(values)
