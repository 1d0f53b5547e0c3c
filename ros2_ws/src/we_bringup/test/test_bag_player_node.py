"""we_bag_play on real rclpy: a bag written with we_bags.bag_io, played by the player process
into subscribers of this test, and the player's refusals of bad input.

Timing tolerance: each message must arrive within ``TIMING_TOLERANCE_S`` (0.15 s) of its
recorded offset from the first message divided by the rate. The bound is loose on purpose (a
shared 2-core machine); it still fails a player that ignores the timing (everything within a few
ms) or the rate (a 0.5 s bag played at rate 0.5 takes 1 s).
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from geometry_msgs.msg import TwistStamped
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64
from we_bags.bag_io import (
    FLOAT64,
    TWIST_STAMPED,
    TYPESTORE,
    BagWriter,
    float64_msg,
    read_bag,
    twist_stamped_msg,
)
from we_filter.stamped import StampedTwist

T0_NS = 1_700_000_000_000_000_000
STEP_NS = 25_000_000  # 40 Hz
MESSAGES = 20
TIMING_TOLERANCE_S = 0.15
PROCESS_TIMEOUT_S = 60.0


def write_bag(path, *, extra_topics=None, messages=MESSAGES):
    """``/teleop/cmd`` (TwistStamped) and ``/teleop/level`` (Float64) alternating, 25 ms apart
    per topic; ``extra_topics`` (name to type) get no messages."""
    topics = {"/teleop/cmd": TWIST_STAMPED, "/teleop/level": FLOAT64, **(extra_topics or {})}
    with BagWriter(path, topics) as bag:
        for k in range(messages):
            t = T0_NS + k * STEP_NS
            vec = np.array([0.01 * k, 0.0, 0.0, 0.0, 0.0, -0.1 * k])
            bag.write("/teleop/cmd", t, twist_stamped_msg(StampedTwist(t, "panda_link0", vec)))
            bag.write("/teleop/level", t + STEP_NS // 2, float64_msg(0.5 * k))
    return path


@pytest.fixture
def start_player(tmp_path):
    """Starts ``we_bag_play ARGS``; kills it at the end if it still runs."""
    started: list[subprocess.Popen] = []

    def start(*args: str) -> subprocess.Popen:
        process = subprocess.Popen(
            [sys.executable, "-m", "we_bringup.bag_player_node", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        started.append(process)
        return process

    yield start
    for process in started:
        if process.poll() is None:
            process.kill()
        process.communicate(timeout=PROCESS_TIMEOUT_S)


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "we_bringup.bag_player_node", *args],
        capture_output=True,
        text=True,
        timeout=PROCESS_TIMEOUT_S,
    )


def receive(node, msg_type, topic, qos=10, *, raw=False):
    """A list that fills with ``(time.monotonic(), message)`` as messages arrive."""
    got: list = []
    node.create_subscription(
        msg_type, topic, lambda msg: got.append((time.monotonic(), msg)), qos, raw=raw
    )
    return got


def finish(process, spin_until) -> tuple[int, str, str]:
    """Spin until the player exits (bounded), then its status and output."""
    spin_until(lambda: process.poll() is not None, timeout_sec=PROCESS_TIMEOUT_S)
    out, err = process.communicate(timeout=PROCESS_TIMEOUT_S)
    return process.returncode, out, err


def test_every_message_is_republished_byte_for_byte_in_recorded_order(
    start_player, make_node, spin_until, tmp_path
):
    bag = write_bag(tmp_path / "bag")
    node = make_node("player_bytes_probe", namespace="/play")
    cmds = receive(node, TwistStamped, "cmd", raw=True)
    levels = receive(node, Float64, "level", qos_profile_sensor_data, raw=True)
    player = start_player(
        str(bag), "--wait-for-subscribers", "20", "--ros-args", "-r", "__ns:=/play"
    )

    code, out, err = finish(player, spin_until)
    spin_until(lambda: len(cmds) == len(levels) == MESSAGES, timeout_sec=5.0)

    assert code == 0, err
    assert out.strip() == f"played {2 * MESSAGES} messages on 2 topics from {bag}"
    stored = list(
        read_bag(bag, {"/teleop/cmd": TWIST_STAMPED, "/teleop/level": FLOAT64}, deserialize=False)
    )
    assert [data for _, data in cmds] == [r.msg for r in stored if r.topic == "/teleop/cmd"]
    assert [data for _, data in levels] == [r.msg for r in stored if r.topic == "/teleop/level"]
    first = TYPESTORE.deserialize_cdr(cmds[0][1], TWIST_STAMPED)
    assert first.header.frame_id == "panda_link0"


def test_messages_arrive_at_their_recorded_offsets_divided_by_the_rate(
    start_player, make_node, spin_until, tmp_path
):
    bag = write_bag(tmp_path / "bag")
    node = make_node("player_timing_probe", namespace="/teleop")
    cmds = receive(node, TwistStamped, "cmd")
    levels = receive(node, Float64, "level")
    player = start_player(str(bag), "--rate", "0.5", "--wait-for-subscribers", "20")

    code, _, err = finish(player, spin_until)
    spin_until(lambda: len(cmds) == len(levels) == MESSAGES, timeout_sec=5.0)

    assert code == 0, err
    arrivals = sorted(
        [(t, k * STEP_NS) for k, (t, _) in enumerate(cmds)]
        + [(t, k * STEP_NS + STEP_NS // 2) for k, (t, _) in enumerate(levels)]
    )
    start = arrivals[0][0]
    offsets = np.array([t - start for t, _ in arrivals])
    expected = np.array([log_ns / 1e9 / 0.5 for _, log_ns in arrivals])
    assert np.max(np.abs(offsets - expected)) < TIMING_TOLERANCE_S, (offsets, expected)
    assert [m.data for _, m in levels] == [0.5 * k for k in range(MESSAGES)]


def test_clock_carries_the_bag_time_up_to_each_message_and_through_the_hold(
    start_player, make_node, spin_until, tmp_path
):
    bag = write_bag(tmp_path / "bag", messages=8)
    node = make_node("player_clock_probe", namespace="/teleop")
    ticks = receive(node, Clock, "/clock")
    receive(node, Float64, "level")
    receive(node, TwistStamped, "cmd")
    player = start_player(
        str(bag), "--clock", "50", "--hold", "0.3", "--wait-for-subscribers", "20"
    )

    code, _, err = finish(player, spin_until)
    spin_until(lambda: False, timeout_sec=0.3)

    assert code == 0, err
    values = [m.clock.sec * 1_000_000_000 + m.clock.nanosec for _, m in ticks]
    assert values == sorted(values), "the clock went back"
    logged = {T0_NS + k * STEP_NS for k in range(8)} | {
        T0_NS + k * STEP_NS + STEP_NS // 2 for k in range(8)
    }
    assert logged <= set(values), "a message was published without its log time on /clock"
    last_log = T0_NS + 7 * STEP_NS + STEP_NS // 2
    assert values[-1] >= last_log + 250_000_000  # the hold of 0.3 s, less one 20 ms tick
    assert values[0] >= T0_NS


def test_sigint_stops_the_playback_between_messages_and_exits_0(
    start_player, make_node, spin_until, tmp_path
):
    bag = write_bag(tmp_path / "bag")
    node = make_node("player_sigint_probe", namespace="/teleop")
    cmds = receive(node, TwistStamped, "cmd")
    receive(node, Float64, "level")
    player = start_player(str(bag), "--rate", "0.1", "--wait-for-subscribers", "20")
    assert spin_until(lambda: len(cmds) >= 2, timeout_sec=30.0)

    player.send_signal(signal.SIGINT)
    code, out, err = finish(player, spin_until)

    assert code == 0, err
    played = int(out.split()[1])
    assert 2 <= played < 2 * MESSAGES, out
    assert "Traceback" not in err


def test_a_missing_bag_is_refused_with_one_error_line(tmp_path):
    result = run(str(tmp_path / "nope"))
    assert result.returncode == 1
    assert (
        result.stderr.strip()
        == f"we_bag_play: error: input bag {str(tmp_path / 'nope')!r} does not exist"
    )


def test_a_topic_the_bag_lacks_is_refused_with_the_topics_it_has(tmp_path):
    bag = write_bag(tmp_path / "bag", messages=1)
    result = run(str(bag), "--topics", "/teleop/other")
    assert result.returncode == 1
    assert result.stderr.startswith(
        "we_bag_play: error: the bag has no topic /teleop/other; it has:"
    )
    assert "/teleop/cmd [geometry_msgs/msg/TwistStamped]" in result.stderr


# tf2_msgs is in the Jazzy typestore (so a bag can hold it) but not among the ROS wheels here.
UNPLAYABLE = {"/tf": "tf2_msgs/msg/TFMessage"}


def _skip_if_tf2_msgs_is_installed():
    try:
        import tf2_msgs.msg  # noqa: F401
    except ImportError:
        return
    pytest.skip("tf2_msgs is installed here: no unplayable type at hand")


def test_a_selected_topic_of_a_type_without_a_class_is_refused(tmp_path):
    _skip_if_tf2_msgs_is_installed()
    bag = write_bag(tmp_path / "bag", extra_topics=UNPLAYABLE, messages=1)
    result = run(str(bag), "--topics", "/tf")
    assert result.returncode == 1
    assert result.stderr.startswith(
        "we_bag_play: error: cannot play /tf: no Python module tf2_msgs.msg"
    )
    assert "Traceback" not in result.stderr


def test_a_bag_with_nothing_playable_is_refused(tmp_path):
    _skip_if_tf2_msgs_is_installed()
    with BagWriter(tmp_path / "bag", UNPLAYABLE):
        pass
    result = run(str(tmp_path / "bag"))
    assert result.returncode == 1
    assert "has no topic this player can publish" in result.stderr


def test_an_unplayable_topic_beside_playable_ones_is_skipped_with_a_warning(tmp_path):
    _skip_if_tf2_msgs_is_installed()
    bag = write_bag(tmp_path / "bag", extra_topics=UNPLAYABLE, messages=2)
    result = run(str(bag), "--wait-for-subscribers", "0")
    assert result.returncode == 0, result.stderr
    assert "not playing /tf: no Python module tf2_msgs.msg" in result.stderr
    assert result.stdout.strip() == f"played 4 messages on 2 topics from {bag}"


@pytest.mark.parametrize("args", [["--rate", "0"], ["--rate", "-1"], ["--hold", "-1"], []])
def test_bad_options_are_usage_errors(tmp_path, args):
    result = run(*([str(tmp_path)] if args else []), *args)
    assert result.returncode == 2
    assert "usage: we_bag_play" in result.stderr
    assert "Traceback" not in result.stderr
