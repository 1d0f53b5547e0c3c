"""Message classes: ROS defaults, rclpy's field checks, equality, constants, serialization."""

import array
import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseWithCovariance, TwistStamped, Vector3
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Float64, Float64MultiArray, Header, String
from std_srvs.srv import SetBool, Trigger


def test_nested_defaults_are_zero_and_empty():
    msg = TwistStamped()
    assert msg.header.frame_id == ""
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (0, 0)
    assert (msg.twist.linear.x, msg.twist.angular.z) == (0.0, 0.0)


def test_keyword_constructor_sets_fields():
    msg = Vector3(x=1.0, z=-2.5)
    assert (msg.x, msg.y, msg.z) == (1.0, 0.0, -2.5)


def test_unknown_constructor_argument_is_refused():
    with pytest.raises(AssertionError, match="Invalid arguments"):
        Vector3(w=1.0)


@pytest.mark.parametrize("bad", [1, "1.0", None])
def test_float64_field_rejects_non_float(bad):
    with pytest.raises(AssertionError, match="'data'"):
        Float64(data=bad)


def test_float64_field_accepts_inf_nan_and_numpy_float():
    assert Float64(data=float("inf")).data == float("inf")
    assert math.isnan(Float64(data=float("nan")).data)
    assert Float64(data=np.float64(0.5)).data == 0.5


def test_string_field_rejects_bytes():
    with pytest.raises(AssertionError):
        String(data=b"abc")


def test_nested_field_rejects_other_message_type():
    msg = TwistStamped()
    with pytest.raises(AssertionError):
        msg.header = Vector3()


def test_uint32_field_rejects_negative_value():
    with pytest.raises(AssertionError):
        Image(height=-1)


def test_float64_sequence_accepts_floats_and_becomes_array():
    msg = Float64MultiArray(data=[1.0, 2.0])
    assert isinstance(msg.data, array.array)
    assert list(msg.data) == [1.0, 2.0]


def test_float64_sequence_rejects_ints():
    with pytest.raises(AssertionError):
        Float64MultiArray(data=[1, 2])


def test_float64_sequence_rejects_numpy_array_like_rclpy():
    with pytest.raises(AssertionError):
        Float64MultiArray(data=np.zeros(3))


def test_fixed_array_defaults_to_numpy_zeros_and_checks_length():
    msg = PoseWithCovariance()
    assert isinstance(msg.covariance, np.ndarray)
    assert msg.covariance.shape == (36,)
    with pytest.raises(AssertionError):
        msg.covariance = [0.0] * 35
    msg.covariance = [1.0] * 36
    assert msg.covariance.sum() == 36.0


def test_bounded_sequence_rejects_too_many_elements():
    with pytest.raises(AssertionError):
        ParameterDescriptor(floating_point_range=[FloatingPointRange(), FloatingPointRange()])


def test_message_sequence_checks_element_type():
    with pytest.raises(AssertionError):
        DiagnosticArray(status=[KeyValue()])


def test_byte_constants_are_bytes_and_byte_field_rejects_int():
    assert DiagnosticStatus.OK == b"\x00"
    assert DiagnosticStatus.ERROR == b"\x02"
    assert DiagnosticStatus(level=DiagnosticStatus.WARN).level == b"\x01"
    with pytest.raises(AssertionError):
        DiagnosticStatus(level=1)


def test_equality_compares_values_and_type():
    assert Vector3(x=1.0) == Vector3(x=1.0)
    assert Vector3(x=1.0) != Vector3(x=2.0)
    assert PoseWithCovariance() == PoseWithCovariance()
    assert Float64(data=0.0) != String()


def test_repr_names_type_and_fields():
    assert repr(Vector3(x=1.0)) == "geometry_msgs.msg.Vector3(x=1.0, y=0.0, z=0.0)"


def test_fields_and_field_types_use_idl_names():
    assert Header.get_fields_and_field_types() == {
        "stamp": "builtin_interfaces/Time",
        "frame_id": "string",
    }
    assert JointState.get_fields_and_field_types()["position"] == "sequence<double>"
    assert DiagnosticStatus.get_fields_and_field_types()["level"] == "octet"


def test_service_request_and_response_classes():
    assert SetBool.Request(data=True).data is True
    response = Trigger.Response(success=True, message="done")
    assert (response.success, response.message) == (True, "done")
    with pytest.raises(AssertionError):
        SetBool.Request(data=1)


@pytest.mark.parametrize(
    "msg",
    [
        TwistStamped(header=Header(frame_id="panda_link0")),
        JointState(name=["a", "b"], position=[0.5, -0.25]),
        Image(height=1, width=3, encoding="rgb8", data=bytes([1, 2, 3])),
        DiagnosticArray(
            status=[
                DiagnosticStatus(
                    level=DiagnosticStatus.WARN, name="f", values=[KeyValue(key="k", value="v")]
                )
            ]
        ),
    ],
    ids=["twist", "joint_state", "image", "diagnostics"],
)
def test_serialization_round_trip_preserves_message(msg):
    data = serialize_message(msg)
    assert isinstance(data, bytes)
    assert deserialize_message(data, type(msg)) == msg
