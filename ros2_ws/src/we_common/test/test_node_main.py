"""spin_node: the one main() of every node executable."""

from __future__ import annotations

import os
import signal

import pytest
import rclpy
from rclpy.node import Node
from we_common.node_main import EXIT_BAD_ARGUMENTS, EXIT_REFUSED, spin_node


class ConfigError(ValueError):
    """A package's own start-up error."""


def _refusing_node() -> Node:
    raise ConfigError("mode 'bogus' is not one of we, mda")


def _self_stopping_node() -> Node:
    node = Node("self_stopping")
    node.create_timer(0.01, rclpy.shutdown)
    return node


def test_a_refused_start_exits_1_with_one_fatal_line(capfd):
    status = spin_node(_refusing_node, name="demo", refused=(ConfigError,), args=["demo"])
    err = capfd.readouterr().err
    assert status == EXIT_REFUSED
    assert "[FATAL]" in err
    assert "refusing to start: mode 'bogus'" in err
    assert "Traceback" not in err


def test_a_parameter_of_the_wrong_type_is_a_refused_start(capfd):
    def node_with_a_double() -> Node:
        node = Node("typed", automatically_declare_parameters_from_overrides=False)
        node.declare_parameter("rate_hz", 60.0)
        return node

    status = spin_node(
        node_with_a_double, name="typed", args=["x", "--ros-args", "-p", "rate_hz:=60"]
    )
    assert status == EXIT_REFUSED
    assert "rate_hz" in capfd.readouterr().err


def test_a_renamed_parameter_given_by_its_old_name_is_a_refused_start_naming_the_new(capfd):
    from we_common.parameters import ParameterSpec, declare_parameters

    spec = ParameterSpec("rate_hz", "double", 60.0, "Rate (Hz).", former_names=("fps",))

    def node_with_a_renamed_parameter() -> Node:
        node = Node("renamed")
        declare_parameters(node, [spec])
        return node

    status = spin_node(
        node_with_a_renamed_parameter, name="renamed", args=["x", "--ros-args", "-p", "fps:=30.0"]
    )
    err = capfd.readouterr().err
    assert status == EXIT_REFUSED
    assert "refusing to start: parameter 'fps' was renamed 'rate_hz'" in err
    assert "Traceback" not in err


def test_an_unlisted_error_is_not_disguised_as_a_refusal():
    with pytest.raises(RuntimeError, match="bug"):
        spin_node(lambda: (_ for _ in ()).throw(RuntimeError("bug")), name="demo", args=["demo"])
    assert not rclpy.ok()  # the context was shut down on the way out


def test_malformed_ros_arguments_exit_2_with_one_line(capfd):
    status = spin_node(_refusing_node, name="demo", args=["demo", "--ros-args", "-p", "nosep"])
    err = capfd.readouterr().err
    assert status == EXIT_BAD_ARGUMENTS
    assert "demo: cannot start: failed to initialize rcl" in err  # rcl logs its own line too
    assert "Traceback" not in err


def test_an_external_shutdown_ends_the_spin_with_status_0():
    assert spin_node(_self_stopping_node, name="self_stopping", args=["x"]) == 0


def test_a_sigint_ends_the_spin_with_status_0_and_the_handlers_come_back(capfd):
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)

    def node_signalling_itself() -> Node:
        node = Node("signalled")
        node.create_timer(0.05, lambda: os.kill(os.getpid(), signal.SIGINT))
        return node

    assert spin_node(node_signalling_itself, name="signalled", args=["x"]) == 0
    assert "SIGINT: shutting down" in capfd.readouterr().err
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    assert not rclpy.ok()


def test_an_error_escaping_the_spin_after_shutdown_is_part_of_the_shutdown():
    def node_failing_at_shutdown() -> Node:
        node = Node("failing_at_shutdown")

        def stop_then_fail() -> None:
            rclpy.shutdown()
            raise RuntimeError("Unable to convert call argument '0'")

        node.create_timer(0.01, stop_then_fail)
        return node

    assert spin_node(node_failing_at_shutdown, name="x", args=["x"]) == 0


def test_an_error_escaping_the_spin_while_running_propagates():
    def node_failing() -> Node:
        node = Node("failing")

        def fail() -> None:
            raise RuntimeError("a bug in a callback")

        node.create_timer(0.01, fail)
        return node

    with pytest.raises(RuntimeError, match="a bug in a callback"):
        spin_node(node_failing, name="x", args=["x"])


def test_a_cleanup_that_hangs_after_the_spin_is_cut_short_with_the_stacks():
    import subprocess
    import sys
    import textwrap

    script = textwrap.dedent(
        """
        import time
        import rclpy
        from rclpy.node import Node
        from we_common.node_main import spin_node

        class HangsOnDestroy(Node):
            def destroy_node(self):
                time.sleep(60)

        def make():
            node = HangsOnDestroy("hangs_on_destroy")
            node.create_timer(0.01, rclpy.shutdown)
            return node

        raise SystemExit(spin_node(make, name="hangs", args=["x"]))
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=30
    )
    assert done.returncode == 0
    assert "hangs: [ERROR] shutdown cleanup did not finish within 5.0 s" in done.stderr
    assert "destroy_node" in done.stderr  # the stack of the hanging call
