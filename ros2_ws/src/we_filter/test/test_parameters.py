"""The node's parameter specification: rclpy's type and range rules, defaults, the config file."""

from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

import pytest
import yaml
from we_filter.errors import WEFilterError
from we_filter.parameters import PARAMETERS, SessionConfig, check_parameter

CONFIG = Path(__file__).resolve().parents[1] / "config" / "we_filter.yaml"


def test_session_config_has_one_field_per_parameter_in_order():
    assert [f.name for f in fields(SessionConfig)] == [s.name for s in PARAMETERS]


def test_session_config_defaults_are_the_specification_defaults():
    assert SessionConfig().as_parameters() == {s.name: s.default for s in PARAMETERS}


def test_every_default_passes_its_own_check():
    for spec in PARAMETERS:
        assert check_parameter(spec.name, spec.default) == spec.default


@pytest.mark.parametrize(
    ("name", "value", "match"),
    [
        ("m_r", 1, "type int, expected double"),
        ("diagnostics_window", True, "type bool, expected integer"),
        ("diagnostics_window", 1.0, "type float, expected integer"),
        ("human_input_stamped", "true", "type str, expected bool"),
        ("m_r", math.nan, "not finite"),
        ("max_linear", 10.5, r"not in \[0.0, 10.0\]"),
        ("diagnostics_window", 0, r"not in \[1, 100000\]"),
        ("mode", "MDA", "not one of we, mda, ocip_robot, passthrough"),
    ],
)
def test_check_parameter_refuses_with_the_value_named(name, value, match):
    with pytest.raises(WEFilterError, match=match):
        check_parameter(name, value)


def test_range_endpoints_pass_with_rclpys_relative_tolerance():
    assert check_parameter("max_linear", 10.0 * (1 + 1e-7)) > 10.0
    with pytest.raises(WEFilterError):
        check_parameter("max_linear", 10.0 * (1 + 1e-5))


def test_with_changes_refuses_a_read_only_parameter_and_keeps_the_original():
    config = SessionConfig()
    with pytest.raises(WEFilterError, match="read-only"):
        config.with_changes({"human_input_stamped": False})
    assert config.human_input_stamped is True
    assert config.with_changes({"human_input_stamped": True}) == config


def test_config_file_sets_every_parameter_to_its_default():
    doc = yaml.safe_load(CONFIG.read_text())
    assert list(doc) == ["/**/we_filter"]
    assert doc["/**/we_filter"]["ros__parameters"] == SessionConfig().as_parameters()
