"""we_relay on real rclpy: in-process for what it forwards, as a process for its exit status.

Waits are bounded (``spin_until``); the one time compared is a lower bound (a delayed message is
never early), not a latency.
"""

from __future__ import annotations

import os
import signal
import subprocess
import threading
import time

import pytest
from geometry_msgs.msg import TwistStamped
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from std_msgs.msg import String

from . import module_argv, process_env
from .relay import LinkModel, LinkSettings
from .relay_node import RelayNode

MESSAGES = 60
STOP_TIMEOUT_S = 15.0
STARTUP_TIMEOUT_S = 60.0  # interpreter, rclpy and message imports on a loaded 2-core machine


def twist(k: int) -> TwistStamped:
    msg = TwistStamped()
    msg.header.frame_id = "panda_link0"
    msg.header.stamp.sec = 100 + k
    msg.twist.linear.x = 0.01 * k
    return msg


def relay(make_node, **parameters):
    overrides = [Parameter(name, value=value) for name, value in parameters.items()]
    return make_node(
        RelayNode,
        namespace="/relay_test",
        parameter_overrides=overrides,
        cli_args=["--ros-args", "-r", "in:=raw", "-r", "out:=relayed"],
    )


def wire(make_node, spin_until, msg_class):
    """A publisher on ``raw`` and a subscriber on ``relayed``; the received messages."""
    node = make_node("relay_test_peer", namespace="/relay_test")
    received: list[tuple[float, object]] = []
    pub = node.create_publisher(msg_class, "raw", QoSProfile(depth=100))
    node.create_subscription(
        msg_class, "relayed", lambda m: received.append((time.monotonic(), m)), 100
    )
    assert spin_until(
        lambda: pub.get_subscription_count() > 0
        and node.count_publishers("/relay_test/relayed") > 0,
        timeout_sec=10.0,
    )
    return pub, received


def test_the_relay_forwards_exactly_the_messages_its_seed_keeps_unchanged(make_node, spin_until):
    node = relay(make_node, drop_fraction=0.4, seed=3)
    pub, received = wire(make_node, spin_until, TwistStamped)
    spin_until(lambda: False, timeout_sec=0.3)  # the relay's publisher matched the peer too
    for k in range(MESSAGES):
        pub.publish(twist(k))
        spin_until(lambda: False, max_iterations=5, timeout_sec=0.01)
    model = LinkModel(LinkSettings(drop_fraction=0.4, seed=3))
    kept = [k for k in range(MESSAGES) if model.offer(k, 0)]
    assert spin_until(lambda: len(received) >= len(kept), timeout_sec=10.0)
    assert [m.header.stamp.sec - 100 for _, m in received] == kept
    assert [m.twist.linear.x for _, m in received] == [0.01 * k for k in kept]
    assert node.link.counts.dropped == MESSAGES - len(kept)


def test_the_relay_delays_every_message_of_any_type_and_keeps_the_order(make_node, spin_until):
    relay(make_node, message_type="std_msgs/msg/String", delay_s=0.2)
    pub, received = wire(make_node, spin_until, String)
    spin_until(lambda: False, timeout_sec=0.3)
    sent = []
    for k in range(5):
        sent.append(time.monotonic())
        pub.publish(String(data=f"m{k}"))
        spin_until(lambda: False, max_iterations=5, timeout_sec=0.01)
    assert spin_until(lambda: len(received) >= 5, timeout_sec=10.0)
    assert [m.data for _, m in received] == [f"m{k}" for k in range(5)]
    early = [t - s for (t, _), s in zip(received, sent, strict=True) if t - s < 0.2]
    assert not early, f"messages came out {early} s after they went in"


def run_relay(*ros_args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [*module_argv("relay_node"), "--ros-args", *ros_args],
        env=process_env(os.environ),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def test_the_relay_process_ends_with_status_0_on_sigint_and_reports_its_counts():
    process = run_relay("-r", "__ns:=/relay_exit", "-p", "delay_s:=0.1")
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(process.stdout), daemon=True)
    reader.start()
    try:
        # Signalled once it runs: a SIGINT during its imports (seconds on a loaded machine) is
        # Python's KeyboardInterrupt, before the node exists.
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        while not any("relaying" in line for line in lines) and time.monotonic() < deadline:
            time.sleep(0.05)
        process.send_signal(signal.SIGINT)
        process.wait(timeout=STOP_TIMEOUT_S)
    finally:
        if process.poll() is None:
            process.kill()
        reader.join(timeout=5.0)
    out = "".join(lines)
    assert process.returncode == 0, out
    assert "Traceback" not in out
    assert "relayed 0 of 0 messages" in out


@pytest.mark.parametrize(
    ("argument", "match"),
    [("drop_fraction:=2.0", "drop_fraction"), ("message_type:=nope/msg/Nothing", "nope")],
)
def test_the_relay_process_refuses_a_bad_parameter_with_status_1(argument, match):
    process = run_relay("-p", argument)
    out, _ = process.communicate(timeout=60)
    assert process.returncode == 1, out
    assert "refusing to start" in out
    assert match in out
    assert "Traceback" not in out
