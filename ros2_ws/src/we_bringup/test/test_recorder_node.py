"""we_record on real rclpy: as a process recording a publisher, in-process for the type checks,
and its refusals of bad input.

The recorder process is started with ``python -m we_bringup.recorder_node`` (what the console
script ``we_record`` runs) and stopped by the test with a signal; every process a test starts is
killed at the end if it still runs. Waits are bounded; nothing is asserted about time.
"""

from __future__ import annotations

import signal
import subprocess
import sys

import pytest
from geometry_msgs.msg import TwistStamped
from rclpy.qos import qos_profile_sensor_data
from rosbags.highlevel import AnyReader
from std_msgs.msg import Float64, String
from we_bags.bag_io import BagWriter, bag_topics, read_bag
from we_bringup import recorder_node
from we_bringup.recorder_node import RecorderNode

TWIST = "geometry_msgs/msg/TwistStamped"
FLOAT64 = "std_msgs/msg/Float64"
MESSAGES = 20
STOP_TIMEOUT_S = 10.0


@pytest.fixture
def start_recorder(tmp_path):
    """Starts ``we_record ARGS`` (stdout and stderr to files); kills it at the end if it runs."""
    started: list[subprocess.Popen] = []

    def start(*args: str) -> subprocess.Popen:
        n = len(started)
        process = subprocess.Popen(
            [sys.executable, "-m", "we_bringup.recorder_node", *args],
            stdout=open(tmp_path / f"recorder{n}.out", "w"),  # noqa: SIM115
            stderr=open(tmp_path / f"recorder{n}.err", "w"),  # noqa: SIM115
        )
        process.out_path = tmp_path / f"recorder{n}.out"
        process.err_path = tmp_path / f"recorder{n}.err"
        started.append(process)
        return process

    yield start
    for process in started:
        if process.poll() is None:
            process.kill()
            process.wait(timeout=STOP_TIMEOUT_S)


def stop(process: subprocess.Popen, sig: int = signal.SIGINT) -> tuple[int, str, str]:
    process.send_signal(sig)
    code = process.wait(timeout=STOP_TIMEOUT_S)
    return code, process.out_path.read_text(), process.err_path.read_text()


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "we_bringup.recorder_node", *args],
        capture_output=True,
        text=True,
        timeout=60,
    )


def twist(k: int) -> TwistStamped:
    msg = TwistStamped()
    msg.header.frame_id = "panda_link0"
    msg.header.stamp.sec = 1000 + k
    msg.twist.linear.x = 0.01 * k
    msg.twist.angular.z = -0.5 * k
    return msg


def test_recorder_process_records_a_publishers_messages_and_they_read_back_equal(
    start_recorder, make_node, spin_until, spin_some, tmp_path
):
    bag = tmp_path / "bag"
    recorder = start_recorder(str(bag), "--poll-interval", "0.1", "--ros-args", "-r", "__ns:=/rec")
    node = make_node("recorder_test_publisher", namespace="/rec")
    twists = node.create_publisher(TwistStamped, "cmd", 10)
    levels = node.create_publisher(Float64, "level", qos_profile_sensor_data)
    matched = spin_until(
        lambda: twists.get_subscription_count() > 0 and levels.get_subscription_count() > 0,
        timeout_sec=20.0,
    )
    assert matched, f"the recorder never subscribed; its log:\n{recorder.err_path.read_text()}"
    for k in range(MESSAGES):
        twists.publish(twist(k))
        levels.publish(Float64(data=0.25 * k))
        spin_some(5)
    assert twists.wait_for_all_acked()
    spin_until(lambda: False, timeout_sec=0.5)  # the best-effort messages are in flight too

    code, out, err = stop(recorder)

    assert code == 0, err
    assert out.strip() == f"recorded {2 * MESSAGES} messages on 2 topics to {bag}"
    assert "recording /rec/level [std_msgs/msg/Float64] (best effort, volatile)" in err
    assert "recording /rec/cmd [geometry_msgs/msg/TwistStamped] (reliable, volatile)" in err
    assert bag_topics(bag) == {"/rec/cmd": TWIST, "/rec/level": FLOAT64}
    records = list(read_bag(bag, {"/rec/cmd": TWIST, "/rec/level": FLOAT64}))
    got_twists = [r.msg for r in records if r.topic == "/rec/cmd"]
    assert [(m.header.stamp.sec, m.twist.linear.x, m.twist.angular.z) for m in got_twists] == [
        (1000 + k, 0.01 * k, -0.5 * k) for k in range(MESSAGES)
    ]
    assert {m.header.frame_id for m in got_twists} == {"panda_link0"}
    assert [r.msg.data for r in records if r.topic == "/rec/level"] == [
        0.25 * k for k in range(MESSAGES)
    ]
    assert all(r.log_time_ns > 0 for r in records)
    with AnyReader([bag]) as reader:  # rosbags itself, with its own type resolution
        counts = {c.topic: c.msgcount for c in reader.connections}
        first = next(
            reader.messages(connections=[c for c in reader.connections if c.topic == "/rec/cmd"])
        )
        decoded = reader.deserialize(first[2], first[0].msgtype)
    assert counts == {"/rec/cmd": MESSAGES, "/rec/level": MESSAGES}
    assert (decoded.header.stamp.sec, decoded.header.frame_id) == (1000, "panda_link0")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_closes_the_bag_and_exits_0(start_recorder, make_node, spin_until, tmp_path, sig):
    bag = tmp_path / "bag"
    recorder = start_recorder(str(bag), "--ros-args", "-r", "__ns:=/rec_signal")
    probe = make_node("recorder_signal_probe")
    up = spin_until(lambda: "we_record" in probe.get_node_names(), timeout_sec=20.0)
    assert up, recorder.err_path.read_text()

    code, out, err = stop(recorder, sig)

    assert code == 0, err
    assert out.strip() == f"recorded 0 messages on 0 topics to {bag}"
    assert bag_topics(bag) == {}
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".bag")] == []


def test_a_topic_of_a_type_it_cannot_bag_is_skipped_with_one_warning(
    make_node, spin_until, spin_some, tmp_path, monkeypatch, capfd
):
    monkeypatch.setattr(
        recorder_node,
        "type_problem",
        lambda msgtype: "not in this test's typestore"
        if msgtype == "std_msgs/msg/String"
        else None,
    )
    publisher = make_node("recorder_unknown_type_publisher", namespace="/rec_unknown")
    strings = publisher.create_publisher(String, "text", 10)
    levels = publisher.create_publisher(Float64, "level", 10)
    with BagWriter(tmp_path / "bag", {}) as bag:
        recorder = make_node(RecorderNode, bag, poll_interval_s=0.05, namespace="/rec_unknown")
        assert spin_until(lambda: levels.get_subscription_count() > 0, timeout_sec=20.0)
        spin_until(lambda: False, timeout_sec=0.5)  # several more polls of the graph
        strings.publish(String(data="not recorded"))
        levels.publish(Float64(data=1.5))
        assert spin_until(lambda: bag.counts.get("/rec_unknown/level") == 1, timeout_sec=5.0)
        assert recorder.recorded_topics == {"/rec_unknown/level": FLOAT64}
    err = capfd.readouterr().err
    assert err.count("not recording /rec_unknown/text [std_msgs/msg/String]") == 1
    assert [r.msg.data for r in read_bag(tmp_path / "bag", {"/rec_unknown/level": FLOAT64})] == [
        1.5
    ]


def test_an_existing_output_is_refused_with_one_error_line(tmp_path):
    (tmp_path / "bag").mkdir()
    result = run(str(tmp_path / "bag"))
    assert result.returncode == 1
    assert result.stderr.strip().splitlines() == [
        f"we_record: error: output bag {str(tmp_path / 'bag')!r} exists already; not overwriting"
    ]


def test_an_output_in_a_missing_directory_is_refused_with_one_error_line(tmp_path):
    result = run(str(tmp_path / "missing" / "bag"))
    assert result.returncode == 1
    assert result.stderr.strip().endswith("of the output bag does not exist")
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "missing").exists()


def test_an_invalid_topic_name_is_refused_before_anything_is_written(tmp_path):
    result = run(str(tmp_path / "bag"), "--topic", "9lives")
    assert result.returncode == 1
    assert result.stderr.strip() == (
        "we_record: error: topic name '9lives' is not a valid absolute or relative ROS name"
    )
    assert list(tmp_path.iterdir()) == []


def test_a_missing_output_argument_is_a_usage_error():
    result = run()
    assert result.returncode == 2
    assert "usage: we_record" in result.stderr
    assert "Traceback" not in result.stderr
