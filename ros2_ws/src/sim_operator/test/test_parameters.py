"""The node's parameters: four specs, defaults from the session's config, checked as rclpy does."""

from __future__ import annotations

import pytest
from sim_operator.errors import SimOperatorError
from sim_operator.parameters import PARAMETERS, settings_from_parameters
from sim_operator.profiles import PROFILES
from sim_operator.session import OperatorSessionConfig


def test_the_node_has_the_four_parameters_of_the_contract_all_read_only():
    assert [spec.name for spec in PARAMETERS] == ["profile", "seed", "adaptive", "rate_hz"]
    assert all(spec.read_only for spec in PARAMETERS)


def test_the_defaults_are_the_session_configs_and_the_profile_choices_every_profile():
    assert settings_from_parameters({}) == OperatorSessionConfig()
    (profile,) = (spec for spec in PARAMETERS if spec.name == "profile")
    assert profile.choices == tuple(PROFILES)
    assert OperatorSessionConfig().rate_hz == 30.0  # the hand tracker's camera rate


def test_given_values_reach_the_config():
    config = settings_from_parameters(
        {"profile": "aggressive", "seed": 7, "adaptive": True, "rate_hz": 60.0}
    )
    assert config == OperatorSessionConfig(
        profile="aggressive", seed=7, adaptive=True, rate_hz=60.0
    )


@pytest.mark.parametrize(
    ("values", "match"),
    [
        ({"profile": "sloppy"}, "'profile' = 'sloppy' is not one of careful"),
        ({"rate_hz": 30}, "'rate_hz' = 30 has type int, expected double"),
        ({"rate_hz": 0.5}, r"'rate_hz' = 0.5 is not in \[1.0, 240.0\]"),
        ({"seed": -1}, "'seed' = -1 is not in"),
        ({"adaptive": "yes"}, "'adaptive' = 'yes' has type str, expected bool"),
        ({"profiles": "careful"}, "unknown parameter"),
    ],
)
def test_a_bad_value_is_refused_with_a_message_naming_it(values, match):
    with pytest.raises(SimOperatorError, match=match):
        settings_from_parameters(values)
