"""we_filter.messages: one conversion for rclpy's and the rosbags typestore's message classes."""

from __future__ import annotations

import array

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist, TwistStamped
from std_msgs.msg import Float64, Float64MultiArray
from we_common import interfaces
from we_filter.errors import WEFilterError
from we_filter.messages import (
    FLOAT64,
    OUTPUT_TYPES,
    TWIST,
    TWIST_STAMPED,
    MessageBuilder,
    input_types,
    reader,
)
from we_filter.parameters import FilterSessionConfig
from we_filter.session import INPUTS, FilterSession
from we_filter.stamped import StampedScalar, StampedTwist

S = 1_000_000_000
VEC = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])
BUILDERS = {
    "rclpy": MessageBuilder.for_rclpy(),
}


def _one_step():
    session = FilterSession(FilterSessionConfig(mode="mda"))
    session.on_robot_twist(StampedTwist(S, "panda_link0", VEC), S)
    out = session.on_human_twist(StampedTwist(S + 1, "panda_link0", VEC * 0.5), S + 1)
    return session, out


def test_the_inputs_are_the_sessions_inputs_under_the_interface_names():
    assert list(input_types()) == list(INPUTS)
    assert list(input_types()) == [
        interfaces.HUMAN_TWIST,
        interfaces.ROBOT_TWIST,
        interfaces.HUMAN_GRIPPER,
        interfaces.ROBOT_GRIPPER,
    ]
    assert input_types(human_input_stamped=False)[interfaces.HUMAN_TWIST] == TWIST
    assert set(OUTPUT_TYPES) == {
        interfaces.FILTERED_TWIST,
        interfaces.FILTERED_GRIPPER,
        interfaces.FILTER_DEBUG,
        interfaces.DIAGNOSTICS,
    }


def test_a_twist_stamped_filled_in_place_equals_one_built_anew():
    build = BUILDERS["rclpy"]
    kept = build.twist_stamped(StampedTwist(S, "panda_link0", VEC))
    for stamp, frame, vec in ((3 * S + 7, "tool0", VEC * 2.0), (5 * S, "panda_link0", -VEC)):
        twist = StampedTwist(stamp, frame, vec)
        assert build.twist_stamped(twist, out=kept) is kept
        assert kept == build.twist_stamped(twist)
    assert (kept.header.stamp.sec, kept.header.stamp.nanosec) == (5, 0)
    assert kept.twist.angular.z == pytest.approx(0.6)


def test_rclpy_builder_makes_rclpy_messages():
    build = BUILDERS["rclpy"]
    session, out = _one_step()
    assert isinstance(build.twist_stamped(out.twist), TwistStamped)
    assert isinstance(build.float64(0.5), Float64)
    debug = build.debug(out.debug)
    assert isinstance(debug, Float64MultiArray)
    assert isinstance(debug.data, array.array)
    diagnostics = build.diagnostics(session.diagnostics(2 * S), "we_filter: filter")
    assert isinstance(diagnostics, DiagnosticArray)
    assert diagnostics.status[0].level == bytes([session.diagnostics(2 * S).level])
    assert build.message_class(TWIST) is Twist


@pytest.mark.parametrize("provider", sorted(BUILDERS))
def test_a_stamped_twist_reads_back_unchanged_from_either_provider(provider):
    plain = StampedTwist(5 * S + 11, "panda_link0", VEC)
    back = reader(TWIST_STAMPED)(BUILDERS[provider].twist_stamped(plain), 0)
    assert (back.stamp_ns, back.frame_id) == (plain.stamp_ns, "panda_link0")
    np.testing.assert_array_equal(back.twist, VEC)


@pytest.mark.parametrize("provider", sorted(BUILDERS))
def test_a_message_without_header_takes_the_receive_time(provider):
    build = BUILDERS[provider]
    twist = reader(TWIST)(build.twist(VEC), 7)
    assert (twist.stamp_ns, twist.frame_id) == (7, "")
    np.testing.assert_array_equal(twist.twist, VEC)
    assert reader(FLOAT64)(build.float64(StampedScalar(3, 0.25)), 9) == StampedScalar(9, 0.25)


@pytest.mark.parametrize("provider", sorted(BUILDERS))
def test_debug_and_diagnostics_carry_the_same_fields_from_either_provider(provider):
    session, out = _one_step()
    debug = BUILDERS[provider].debug(out.debug)
    assert [(d.label, d.size, d.stride) for d in debug.layout.dim] == list(out.debug.layout())
    np.testing.assert_array_equal(np.asarray(debug.data), out.debug.data())
    report = session.diagnostics(2 * S)
    (status,) = BUILDERS[provider].diagnostics(report, "we_filter: filter").status
    assert [(kv.key, kv.value) for kv in status.values] == report.key_values()
    assert status.message == report.message


def test_there_is_no_reader_for_another_type():
    with pytest.raises(WEFilterError, match="no reader for std_msgs/msg/String"):
        reader("std_msgs/msg/String")
