"""The double fails loudly on rclpy features it lacks, and only the double is checked here."""

import pytest
import rclpy_double

pytestmark = pytest.mark.skipif(
    not rclpy_double.installed(), reason="checks the in-memory double; real rclpy is in use"
)


def test_missing_node_method_raises_not_implemented_naming_it(make_node):
    node = make_node("n")
    with pytest.raises(NotImplementedError, match=r"rclpy\.node\.Node\.create_rate"):
        node.create_rate(10.0)


def test_missing_rclpy_module_imports_as_loud_stub():
    import rclpy.action

    with pytest.raises(NotImplementedError, match=r"rclpy\.action\.ActionServer"):
        _ = rclpy.action.ActionServer


def test_missing_module_attribute_raises_not_implemented():
    import rclpy.qos

    with pytest.raises(NotImplementedError, match="qos_check_compatible"):
        _ = rclpy.qos.qos_check_compatible


def test_name_rclpy_lacks_too_stays_attribute_error(make_node):
    node = make_node("n")
    assert not hasattr(node, "no_such_method_in_rclpy")


def test_unknown_rclpy_module_is_a_plain_import_error():
    with pytest.raises(ModuleNotFoundError):
        import rclpy.no_such_module  # noqa: F401
