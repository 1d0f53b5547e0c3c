"""Parameter semantics of Node as in rclpy Jazzy."""

import pytest
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterAlreadyDeclaredException,
    ParameterNotDeclaredException,
    ParameterUninitializedException,
)
from rclpy.parameter import Parameter


def _ranged(low: float, high: float, step: float = 0.0) -> ParameterDescriptor:
    return ParameterDescriptor(
        floating_point_range=[FloatingPointRange(from_value=low, to_value=high, step=step)]
    )


def test_declared_default_is_returned(make_node):
    node = make_node("n")
    assert node.declare_parameter("gain", 0.5).value == 0.5
    assert node.get_parameter("gain").value == 0.5


def test_override_wins_over_default(make_node):
    node = make_node("n", parameter_overrides=[Parameter("gain", value=2.0)])
    assert node.declare_parameter("gain", 0.5).value == 2.0


def test_ignore_override_keeps_default(make_node):
    node = make_node("n", parameter_overrides=[Parameter("gain", value=2.0)])
    assert node.declare_parameter("gain", 0.5, ignore_override=True).value == 0.5


def test_cli_parameter_override_is_applied(make_node):
    node = make_node("n", cli_args=["--ros-args", "-p", "gain:=3.5"])
    assert node.declare_parameter("gain", 0.5).value == 3.5


def test_automatically_declared_overrides_exist(make_node):
    node = make_node(
        "n",
        parameter_overrides=[Parameter("mode", value="we")],
        automatically_declare_parameters_from_overrides=True,
    )
    assert node.has_parameter("mode")
    assert node.get_parameter("mode").value == "we"


def test_use_sim_time_is_declared_on_every_node(make_node):
    assert make_node("n").get_parameter("use_sim_time").value is False


def test_double_parameter_rejects_int_default_override(make_node):
    node = make_node("n", parameter_overrides=[Parameter("gain", value=1)])
    with pytest.raises(InvalidParameterTypeException):
        node.declare_parameter("gain", 0.5)


def test_set_double_parameter_with_int_is_refused_and_value_kept(make_node):
    node = make_node("n")
    node.declare_parameter("gain", 0.5)
    (result,) = node.set_parameters([Parameter("gain", value=1)])
    assert not result.successful
    assert "Wrong parameter type" in result.reason
    assert node.get_parameter("gain").value == 0.5


def test_declaring_twice_raises(make_node):
    node = make_node("n")
    node.declare_parameter("gain", 0.5)
    with pytest.raises(ParameterAlreadyDeclaredException):
        node.declare_parameter("gain", 0.5)


def test_undeclared_get_raises(make_node):
    with pytest.raises(ParameterNotDeclaredException):
        make_node("n").get_parameter("nope")


def test_undeclared_set_raises(make_node):
    with pytest.raises(ParameterNotDeclaredException):
        make_node("n").set_parameters([Parameter("nope", value=1.0)])


def test_typed_declaration_without_value_is_uninitialized(make_node):
    node = make_node("n")
    node.declare_parameter("rate", Parameter.Type.DOUBLE)
    with pytest.raises(ParameterUninitializedException):
        node.get_parameter("rate")


@pytest.mark.parametrize("value", [0.0, 1.0, 1.0 + 1e-7, 0.5])
def test_float_range_accepts_endpoints_and_interior(make_node, value):
    node = make_node("n")
    node.declare_parameter("x", 0.5, _ranged(0.0, 1.0))
    assert node.set_parameters([Parameter("x", value=value)])[0].successful
    assert node.get_parameter("x").value == value


@pytest.mark.parametrize("value", [-0.001, 1.001])
def test_float_range_refuses_outside_and_keeps_value(make_node, value):
    node = make_node("n")
    node.declare_parameter("x", 0.5, _ranged(0.0, 1.0))
    result = node.set_parameters([Parameter("x", value=value)])[0]
    assert not result.successful
    assert "out of range" in result.reason
    assert node.get_parameter("x").value == 0.5


def test_float_range_refuses_out_of_range_default(make_node):
    with pytest.raises(InvalidParameterValueException):
        make_node("n").declare_parameter("x", 2.0, _ranged(0.0, 1.0))


def test_float_range_step_refuses_off_grid_value(make_node):
    node = make_node("n")
    node.declare_parameter("x", 0.5, _ranged(0.0, 1.0, 0.25))
    assert node.set_parameters([Parameter("x", value=0.75)])[0].successful
    assert not node.set_parameters([Parameter("x", value=0.6)])[0].successful


def test_integer_range_endpoints_and_step(make_node):
    node = make_node("n")
    descriptor = ParameterDescriptor(
        integer_range=[IntegerRange(from_value=0, to_value=10, step=2)]
    )
    node.declare_parameter("k", 4, descriptor)
    assert node.set_parameters([Parameter("k", value=10)])[0].successful
    assert not node.set_parameters([Parameter("k", value=5)])[0].successful
    assert not node.set_parameters([Parameter("k", value=12)])[0].successful
    assert node.get_parameter("k").value == 10


def test_read_only_parameter_refuses_set(make_node):
    node = make_node("n")
    node.declare_parameter("frame", "base", ParameterDescriptor(read_only=True))
    result = node.set_parameters([Parameter("frame", value="other")])[0]
    assert not result.successful
    assert node.get_parameter("frame").value == "base"


def test_refusing_callback_leaves_every_value_unchanged(make_node):
    node = make_node("n")
    node.declare_parameter("a", 1.0)
    node.declare_parameter("b", 2.0)

    def refuse_b(params):
        ok = all(p.name != "b" for p in params)
        return SetParametersResult(successful=ok, reason="" if ok else "b is frozen")

    node.add_on_set_parameters_callback(refuse_b)
    result = node.set_parameters_atomically(
        [Parameter("a", value=10.0), Parameter("b", value=20.0)]
    )
    assert not result.successful
    assert result.reason == "b is frozen"
    assert (node.get_parameter("a").value, node.get_parameter("b").value) == (1.0, 2.0)


def test_removed_callback_no_longer_refuses(make_node):
    node = make_node("n")
    node.declare_parameter("a", 1.0)

    def refuse(params):
        return SetParametersResult(successful=False, reason="no")

    node.add_on_set_parameters_callback(refuse)
    assert not node.set_parameters([Parameter("a", value=2.0)])[0].successful
    node.remove_on_set_parameters_callback(refuse)
    assert node.set_parameters([Parameter("a", value=2.0)])[0].successful
    assert node.get_parameter("a").value == 2.0


def test_declare_parameters_with_namespace_and_tuple_forms(make_node):
    node = make_node("n")
    params = node.declare_parameters(
        "limits",
        [("linear", 0.5, ParameterDescriptor()), ("angular", Parameter.Type.DOUBLE)],
    )
    assert [p.name for p in params] == ["limits.linear", "limits.angular"]
    assert node.get_parameter("limits.linear").value == 0.5
    assert [p.value for p in node.get_parameters(["limits.linear"])] == [0.5]


def test_parameter_type_checks_value_in_constructor():
    with pytest.raises(ValueError, match="do not agree"):
        Parameter("x", Parameter.Type.DOUBLE, 1)
    assert Parameter("x", value=[1.0, 2.0]).type_ is Parameter.Type.DOUBLE_ARRAY
