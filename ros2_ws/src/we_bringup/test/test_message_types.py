"""Type names to message classes, and which types a bag can hold."""

from __future__ import annotations

import pytest
from geometry_msgs.msg import TwistStamped
from we_bringup.errors import BringupError
from we_bringup.message_types import message_class, type_problem


def test_a_type_name_gives_its_generated_message_class():
    assert message_class("geometry_msgs/msg/TwistStamped") is TwistStamped


@pytest.mark.parametrize(
    ("msgtype", "match"),
    [
        ("TwistStamped", "not of the form package/msg/Name"),
        ("no_such_pkg/msg/Thing", "no Python module no_such_pkg.msg"),
        ("std_msgs/msg/NoSuchThing", "no message class NoSuchThing"),
    ],
)
def test_a_type_without_a_class_is_refused_by_name(msgtype, match):
    with pytest.raises(BringupError, match=match):
        message_class(msgtype)


def test_an_installed_jazzy_type_can_be_bagged():
    assert type_problem("sensor_msgs/msg/Image") is None


def test_a_type_outside_the_typestore_cannot_be_bagged():
    assert "Jazzy typestore" in type_problem("my_pkg/msg/Custom")


def test_a_typestore_type_without_its_python_package_cannot_be_bagged():
    # tf2_msgs is in the Jazzy typestore but its Python package is not among the ROS wheels here.
    try:
        import tf2_msgs.msg  # noqa: F401
    except ImportError:
        assert "no Python module tf2_msgs.msg" in type_problem("tf2_msgs/msg/TFMessage")
    else:
        pytest.skip("tf2_msgs is installed here")
