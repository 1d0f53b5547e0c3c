"""The node's parameter specification: rclpy's type and range rules, defaults, read-only."""

from __future__ import annotations

import math
from dataclasses import fields

import pytest
from we_filter.errors import WEFilterError
from we_filter.factory import MODES
from we_filter.parameters import NODE_MODES, PARAMETERS, FilterSessionConfig, check_parameter


def test_session_config_has_one_field_per_parameter_in_order():
    assert [f.name for f in fields(FilterSessionConfig)] == [s.name for s in PARAMETERS]


def test_session_config_defaults_are_the_specification_defaults():
    assert FilterSessionConfig().as_parameters() == {s.name: s.default for s in PARAMETERS}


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
        ("max_linear", 10.5, r"not in \[0.0, 3.0\]: no arm we drive moves its tool faster"),
        ("diagnostics_window", 0, r"not in \[1, 100000\]"),
        ("mode", "MDA", "not one of we, mda, mda_per_dof, mda_scaled, ocip_robot, passthrough"),
    ],
)
def test_check_parameter_refuses_with_the_value_named(name, value, match):
    with pytest.raises(WEFilterError, match=match):
        check_parameter(name, value)


def test_range_endpoints_pass_with_rclpys_relative_tolerance():
    assert check_parameter("max_linear", 3.0 * (1 + 1e-7)) > 3.0
    with pytest.raises(WEFilterError):
        check_parameter("max_linear", 3.0 * (1 + 1e-5))


def test_with_changes_refuses_a_read_only_parameter_and_keeps_the_original():
    config = FilterSessionConfig()
    with pytest.raises(WEFilterError, match="read-only"):
        config.with_changes({"human_input_stamped": False})
    assert config.human_input_stamped is True
    assert config.with_changes({"human_input_stamped": True}) == config


def test_check_parameter_refuses_an_unknown_name_listing_the_known_ones():
    with pytest.raises(WEFilterError, match=r"unknown parameter 'm_x' \(known: mode, m_r, "):
        check_parameter("m_x", 0.5)


def test_from_parameters_refuses_an_unknown_name_and_a_bad_value_as_we_filter_errors():
    with pytest.raises(WEFilterError, match="unknown parameter.*'m_x'"):
        FilterSessionConfig.from_parameters({"m_x": 0.5})
    with pytest.raises(WEFilterError, match="'m_r' = 0 has type int"):
        FilterSessionConfig.from_parameters({"m_r": 0})


def test_node_modes_are_the_mode_choices_and_filters_of_the_factory():
    (mode,) = (spec for spec in PARAMETERS if spec.name == "mode")
    assert mode.choices == NODE_MODES
    assert set(NODE_MODES) <= set(MODES)


@pytest.mark.parametrize(
    ("name", "value", "reason"),
    [
        ("max_linear", 7.5, "libfranka: FR3 3.0 m/s"),
        ("max_angular", 7.0, "one turn per second"),
        ("max_linear_accel", 50.0, "13 m/s\\^2"),
        ("max_angular_accel", 60.0, "25 rad/s\\^2"),
        ("max_linear_jerk", 20000.0, "6500 m/s\\^3"),
        ("max_angular_jerk", 30000.0, "12500 rad/s\\^3"),
        ("human_timeout_s", 5.0, "a longer dead-man"),
    ],
)
def test_ranges_refuse_what_no_arm_does_with_the_reason(name, value, reason):
    # Issue 18: the ranges end above the Panda's and the FR3's libfranka limits by a factor 2.
    with pytest.raises(WEFilterError, match=reason):
        check_parameter(name, value)


def test_the_fastest_allowed_speeds_have_a_fast_enough_stop_within_the_accel_ranges():
    config = FilterSessionConfig(
        max_linear=3.0, max_linear_accel=26.0, max_angular=2 * math.pi, max_angular_accel=50.0
    )
    assert config.stop_ramp_bound_s <= 0.15
