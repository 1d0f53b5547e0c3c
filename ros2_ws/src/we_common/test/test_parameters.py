"""we_common.parameters: the checks apply rclpy Jazzy's rules, declared on a real node."""

from __future__ import annotations

import array
import math

import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter
from we_common.parameters import (
    ParameterSpec,
    RenamedParameterError,
    check_parameter,
    check_parameters,
    declare_parameters,
    descriptor,
    markdown_table,
)

SPEED = ParameterSpec("speed", "double", 0.5, "Speed limit (m/s).", (1e-3, 10.0))
WINDOW = ParameterSpec("window", "integer", 100, "Steps in the window.", (1, 10_000_000))
MODE = ParameterSpec("mode", "string", "fast", "How | to run.", choices=("fast", "slow"))
ENABLED = ParameterSpec("enabled", "bool", True, "Run at all.", read_only=True)
FRAME = ParameterSpec("frame", "string", "", "Frame of the output.")
GAINS = ParameterSpec("gains", "double_array", (1.0, 2.0, 3.0), "Gains.", (0.0, 5.0), length=3)
SPECS = (SPEED, WINDOW, MODE, ENABLED, FRAME, GAINS)


class MyError(Exception):
    """A package's own exception type."""


# ---------------------------------------------------------------- check_parameter: types


@pytest.mark.parametrize(
    ("spec", "value", "match"),
    [
        (SPEED, 1, r"'speed' = 1 has type int, expected double \(write it with a decimal point"),
        (WINDOW, True, "'window' = True has type bool, expected integer"),
        (WINDOW, 100.0, "'window' = 100.0 has type float, expected integer"),
        (ENABLED, "true", "'enabled' = 'true' has type str, expected bool"),
        (ENABLED, 1, "'enabled' = 1 has type int, expected bool"),
        (FRAME, 0, "'frame' = 0 has type int, expected string"),
    ],
)
def test_types_are_exact_as_in_rclpy(spec, value, match):
    with pytest.raises(ValueError, match=match):
        check_parameter(spec, value)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_double_that_is_not_finite_is_refused(bad):
    unbounded = ParameterSpec("gain", "double", 1.0, "A gain.")
    with pytest.raises(ValueError, match="'gain' = .* is not finite"):
        check_parameter(unbounded, bad)


def test_the_callers_error_type_is_raised():
    with pytest.raises(MyError, match="'speed'"):
        check_parameter(SPEED, 11.0, MyError)


def test_a_valid_value_comes_back_unchanged():
    assert check_parameter(SPEED, 2.5) == 2.5
    assert check_parameter(WINDOW, 7) == 7
    assert check_parameter(MODE, "slow") == "slow"
    assert check_parameter(ENABLED, False) is False


# ---------------------------------------------------------------- check_parameter: ranges


@pytest.mark.parametrize(
    ("value", "ok"),
    [
        (10.0, True),
        (10.0 * (1 + 1e-7), True),  # within rclpy's relative tolerance 1e-6 of the endpoint
        (10.0 * (1 + 1e-5), False),
        (1e-3 * (1 - 1e-7), True),
        (1e-3 * (1 - 1e-5), False),
        (-1.0, False),
    ],
)
def test_double_range_endpoints_pass_with_relative_tolerance_1e_6(value, ok):
    if ok:
        assert check_parameter(SPEED, value) == value
    else:
        with pytest.raises(ValueError, match=r"is not in \[0.001, 10.0\]"):
            check_parameter(SPEED, value)


def test_integer_range_is_exact_even_where_a_relative_tolerance_would_pass():
    assert check_parameter(WINDOW, 10_000_000) == 10_000_000
    with pytest.raises(ValueError, match=r"'window' = 10000001 is not in \[1, 10000000\]"):
        check_parameter(WINDOW, 10_000_001)
    with pytest.raises(ValueError, match="is not in"):
        check_parameter(WINDOW, 0)


def test_a_string_outside_its_choices_is_refused_naming_them():
    with pytest.raises(ValueError, match="'mode' = 'FAST' is not one of fast, slow"):
        check_parameter(MODE, "FAST")


# ---------------------------------------------------------------- check_parameter: double_array


def test_a_double_array_comes_back_as_a_tuple_from_a_list_tuple_or_array():
    assert check_parameter(GAINS, [0.0, 5.0, 2.5]) == (0.0, 5.0, 2.5)
    assert check_parameter(GAINS, (0.0, 5.0, 2.5)) == (0.0, 5.0, 2.5)
    # rclpy hands a parameter callback an array.array('d') for a value set over its service
    assert check_parameter(GAINS, array.array("d", [1.0, 1.0, 1.0])) == (1.0, 1.0, 1.0)


@pytest.mark.parametrize(
    ("value", "match"),
    [
        ([1.0, 2.0], "has 2 values, expected 3"),
        ([1.0, 2.0, 5.1], r"has 5.1, not 3 values, in \[0.0, 5.0\]"),
        ([1.0, 2.0, math.nan], "has a value that is not finite"),
        ([1.0, 2.0, 3], "is not a list of doubles"),
        (array.array("i", [1, 2, 3]), "is not a list of doubles"),
        (1.0, "is not a list of doubles"),
    ],
)
def test_a_double_array_is_checked_for_length_bounds_and_element_types(value, match):
    with pytest.raises(ValueError, match=match):
        check_parameter(GAINS, value)


# ---------------------------------------------------------------- check_parameters


def test_check_parameters_fills_in_the_defaults_and_checks_every_value():
    values = check_parameters(SPECS, {"speed": 1.0, "gains": [0.5, 0.5, 0.5]})
    assert values == {
        "speed": 1.0,
        "window": 100,
        "mode": "fast",
        "enabled": True,
        "frame": "",
        "gains": (0.5, 0.5, 0.5),
    }
    with pytest.raises(MyError, match="'window' = -1"):
        check_parameters(SPECS, {"window": -1}, MyError)


def test_check_parameters_refuses_unknown_names_naming_them_and_the_known_ones():
    with pytest.raises(MyError, match=r"unknown parameter\(s\) 'sped', 'x' \(known: speed, "):
        check_parameters(SPECS, {"x": 1, "sped": 1.0}, MyError)


# ---------------------------------------------------------------- ParameterSpec


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"kind": "float", "default": 1.0}, "kind 'float' is not one of"),
        ({"kind": "string", "default": "", "bounds": (0, 1)}, "a string has no range"),
        ({"kind": "double", "default": 1.0, "bounds": (2.0, 0.0)}, r"range \(2.0, 0.0\) is not"),
        ({"kind": "integer", "default": 1, "choices": ("1",)}, "choices need kind 'string'"),
        ({"kind": "double", "default": 1.0, "length": 3}, "a length needs kind 'double_array'"),
        ({"kind": "double", "default": 1}, "'p' = 1 has type int, expected double"),
        ({"kind": "string", "default": "c", "choices": ("a", "b")}, "'p' = 'c' is not one of"),
    ],
)
def test_a_specification_that_rclpy_could_not_declare_fails_on_construction(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ParameterSpec("p", description="A parameter.", **kwargs)


def test_constraints_read_as_the_descriptor_text():
    assert SPEED.constraints == "in [0.001, 10.0]"
    assert MODE.constraints == "one of fast, slow"
    assert GAINS.constraints == "3 values, in [0.0, 5.0]"
    assert FRAME.constraints == ""


# ---------------------------------------------------------------- descriptor


def test_descriptor_of_a_double_has_its_floating_point_range_with_any_step():
    desc = descriptor(SPEED)
    assert desc.name == "speed"
    assert desc.type == ParameterType.PARAMETER_DOUBLE
    assert desc.description == "Speed limit (m/s)."
    assert desc.additional_constraints == "in [0.001, 10.0]"
    (fp_range,) = desc.floating_point_range
    assert (fp_range.from_value, fp_range.to_value, fp_range.step) == (1e-3, 10.0, 0.0)
    assert list(desc.integer_range) == []


def test_descriptor_of_an_integer_has_its_integer_range_with_step_one():
    desc = descriptor(WINDOW)
    assert desc.type == ParameterType.PARAMETER_INTEGER
    (int_range,) = desc.integer_range
    assert (int_range.from_value, int_range.to_value, int_range.step) == (1, 10_000_000, 1)
    assert list(desc.floating_point_range) == []


def test_descriptor_of_other_kinds_has_no_range_and_keeps_read_only():
    assert descriptor(ENABLED).read_only is True
    assert descriptor(ENABLED).type == ParameterType.PARAMETER_BOOL
    assert descriptor(MODE).type == ParameterType.PARAMETER_STRING
    gains = descriptor(GAINS)
    assert gains.type == ParameterType.PARAMETER_DOUBLE_ARRAY
    assert list(gains.floating_point_range) == []  # rclpy checks no range on arrays
    assert gains.additional_constraints == "3 values, in [0.0, 5.0]"


# ---------------------------------------------------------------- markdown_table


def test_markdown_table_has_a_header_and_one_row_per_parameter():
    lines = markdown_table(SPECS).splitlines()
    assert lines[:2] == [
        "| parameter | type | default | constraints | meaning |",
        "|---|---|---|---|---|",
    ]
    assert lines[2:] == [
        "| `speed` | double | `0.5` | in [0.001, 10.0] | Speed limit (m/s). |",
        "| `window` | integer | `100` | in [1, 10000000] | Steps in the window. |",
        '| `mode` | string | `"fast"` | one of fast, slow | How \\| to run. |',
        "| `enabled` | bool | `true` |  | Run at all. Read-only. |",
        '| `frame` | string | `""` |  | Frame of the output. |',
        "| `gains` | double_array | `[1.0, 2.0, 3.0]` | 3 values, in [0.0, 5.0] | Gains. |",
    ]
    assert markdown_table(SPECS).endswith("|\n")


# ---------------------------------------------------------------- declare_parameters (rclpy)


def test_declare_parameters_returns_the_defaults_and_the_overrides(make_node):
    node = make_node(
        "declared",
        parameter_overrides=[
            Parameter("speed", value=2.0),
            Parameter("gains", value=[0.5, 1.5, 2.5]),
        ],
    )
    values = declare_parameters(node, SPECS)
    assert values == {
        "speed": 2.0,
        "window": 100,
        "mode": "fast",
        "enabled": True,
        "frame": "",
        "gains": (0.5, 1.5, 2.5),
    }
    assert check_parameters(SPECS, values) == values


def test_declared_descriptors_read_back_from_the_node(make_node):
    node = make_node("described")
    declare_parameters(node, SPECS)
    speed, window, enabled = node.describe_parameters(["speed", "window", "enabled"])
    assert speed.floating_point_range[0].to_value == 10.0
    assert window.integer_range[0].from_value == 1
    assert enabled.read_only
    (result,) = node.set_parameters([Parameter("enabled", value=False)])
    assert not result.successful
    assert node.get_parameter("enabled").value is True


@pytest.mark.parametrize(
    ("spec", "value"),
    [
        (SPEED, 10.0 * (1 + 1e-7)),
        (SPEED, 10.0 * (1 + 1e-5)),
        (SPEED, 1e-3 * (1 - 1e-7)),
        (SPEED, 1e-3 * (1 - 1e-5)),
        (WINDOW, 10_000_000),
        (WINDOW, 10_000_001),
        (WINDOW, 0),
    ],
)
def test_check_parameter_accepts_what_rclpy_accepts_at_the_range_ends(make_node, spec, value):
    try:
        check_parameter(spec, value)
        checked = True
    except ValueError:
        checked = False
    try:
        node = make_node("ends", parameter_overrides=[Parameter(spec.name, value=value)])
        declare_parameters(node, [spec])
        declared = True
    except InvalidParameterValueException:
        declared = False
    assert checked == declared


def test_rclpy_refuses_a_start_up_value_of_the_wrong_type(make_node):
    node = make_node("typed", parameter_overrides=[Parameter("speed", value=1)])
    with pytest.raises(InvalidParameterTypeException):
        declare_parameters(node, [SPEED])


# ---------------------------------------------------------------- renamed parameters

RATE = ParameterSpec("rate_hz", "double", 30.0, "Rate (Hz).", (1.0, 100.0), former_names=("fps",))


def test_a_spec_cannot_list_its_own_name_as_a_former_name():
    with pytest.raises(ValueError, match="its own name is among its former names"):
        ParameterSpec("rate_hz", "double", 30.0, "Rate.", former_names=("rate_hz",))


def test_check_parameters_refuses_a_former_name_naming_the_new_one():
    with pytest.raises(
        MyError, match=r"^parameter 'fps' was renamed 'rate_hz': set rate_hz instead$"
    ):
        check_parameters([RATE], {"fps": 30.0}, MyError)


def test_a_former_name_given_with_ros_args_is_refused_naming_the_new_one(make_node):
    node = make_node("renamed_cli", cli_args=["--ros-args", "-p", "fps:=25.0"])
    with pytest.raises(RenamedParameterError, match="'fps' was renamed 'rate_hz'"):
        declare_parameters(node, [RATE])


def test_a_former_name_in_a_params_file_is_refused_naming_the_new_one(make_node, tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text("/**:\n  ros__parameters:\n    fps: 25.0\n")
    node = make_node("renamed_file", cli_args=["--ros-args", "--params-file", str(params)])
    with pytest.raises(RenamedParameterError, match="'fps' was renamed 'rate_hz'"):
        declare_parameters(node, [RATE])


def test_the_new_name_is_declared_as_usual(make_node):
    node = make_node("renamed_new", cli_args=["--ros-args", "-p", "rate_hz:=25.0"])
    assert declare_parameters(node, [RATE]) == {"rate_hz": 25.0}
