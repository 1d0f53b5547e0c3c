"""we_bringup.summary on small bags written in tmp_path (rosbags, through we_filter's BagWriter)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from rosbags.rosbag2 import StoragePlugin
from we_bags.bag_io import TWIST_STAMPED, TYPESTORE, BagWriter, twist_stamped_msg
from we_bags.mcap_storage import BagFileWriter
from we_bringup.errors import BringupError
from we_bringup.runner import main
from we_bringup.summary import (
    format_summary,
    pair_outputs_with_inputs,
    summarize_bag,
)
from we_filter.stamped import StampedTwist

MS = 1_000_000
T0 = 1_700_000_000 * 1_000_000_000  # log times and stamps near a real wall clock
STRING = "std_msgs/msg/String"
POSE = "geometry_msgs/msg/PoseStamped"
PERIOD = 33 * MS


def _twist(stamp_ns: int, vx: float = 0.1):
    return twist_stamped_msg(StampedTwist(stamp_ns, "panda_link0", np.array([vx, 0, 0, 0, 0, 0])))


def _status(**fields):
    return TYPESTORE.types[STRING](data=json.dumps(fields))


def _pose(stamp_ns: int, x: float, y: float, z: float):
    types = TYPESTORE.types
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](
            sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000
        ),
        frame_id="panda_link0",
    )
    pose = types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](x=x, y=y, z=z),
        orientation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
    )
    return types[POSE](header=header, pose=pose)


TOPICS = {
    "/teleop/human_twist": TWIST_STAMPED,
    "/teleop/filtered_twist": TWIST_STAMPED,
    "/teleop/task_status": STRING,
    "/teleop/ee_pose": POSE,
}


def _write(path, messages):
    """``messages``: (topic, log time ns, message), written in log-time order."""
    with BagWriter(path, TOPICS) as bag:
        for topic, t, msg in sorted(messages, key=lambda m: m[1]):
            bag.write(topic, t, msg)
    return path


def _pipeline_like(n: int = 10, latency=2 * MS, skip_output: int | None = None):
    """n human twists at 30 Hz (frame read 20 ms before publication), each answered by a
    filtered twist stamped 0.5 ms after the recorder received the human twist and received
    ``latency`` after it; the filtered twist is logged before its human twist for k = 3."""
    messages = []
    for k in range(n):
        frame = T0 + k * PERIOD
        received = frame + 20 * MS
        messages.append(("/teleop/human_twist", received, _twist(frame)))
        if k == skip_output:
            continue
        logged = received + latency if k != 3 else received - MS // 2
        messages.append(("/teleop/filtered_twist", logged, _twist(received + MS // 2)))
    return messages


def test_counts_and_rates_per_topic(tmp_path):
    summary = summarize_bag(_write(tmp_path / "bag", _pipeline_like(n=31)))
    human = summary.topic("human_twist")
    assert human.count == 31
    assert human.rate_hz == pytest.approx(1 / 0.033)
    assert summary.topic("/teleop/filtered_twist").count == 31
    assert summary.topic("task_status").count == 0  # declared in the bag, never published
    assert math.isnan(summary.topic("task_status").rate_hz)
    assert summary.topic("nothing") is None
    assert summary.messages == 62


def test_every_filtered_twist_pairs_with_its_human_twist_even_when_logged_first(tmp_path):
    summary = summarize_bag(_write(tmp_path / "bag", _pipeline_like(n=10, latency=2 * MS)))
    assert summary.receive_latency.pairs == 10
    assert (summary.unpaired_human, summary.unpaired_filtered) == (0, 0)
    # nine pairs at 2 ms, one (k = 3) logged 0.5 ms before its human twist
    assert summary.receive_latency.p50_ms == pytest.approx(2.0)
    assert summary.receive_latency.max_ms == pytest.approx(2.0)
    assert summary.stamp_latency.p50_ms == pytest.approx(20.5)


def test_a_human_twist_without_output_shifts_no_pairing(tmp_path):
    summary = summarize_bag(_write(tmp_path / "bag", _pipeline_like(n=10, skip_output=5)))
    assert summary.receive_latency.pairs == 9
    assert (summary.unpaired_human, summary.unpaired_filtered) == (1, 0)
    assert summary.stamp_latency.max_ms == pytest.approx(20.5)


def test_the_deadman_zero_is_a_filtered_twist_without_input(tmp_path):
    messages = _pipeline_like(n=5)
    last_frame = T0 + 4 * PERIOD
    zero_stamp = last_frame + 205 * MS
    messages.append(("/teleop/filtered_twist", zero_stamp + MS, _twist(zero_stamp, vx=0.0)))
    summary = summarize_bag(_write(tmp_path / "bag", messages))
    assert (summary.receive_latency.pairs, summary.unpaired_filtered) == (5, 1)


def test_human_twists_recorded_before_the_filtered_ones_do_not_count_as_unanswered(tmp_path):
    messages = [
        m
        for m in _pipeline_like(n=10)
        if not (m[0].endswith("filtered_twist") and m[1] < T0 + 100 * MS)
    ]
    summary = summarize_bag(_write(tmp_path / "bag", messages))
    assert summary.receive_latency.pairs == 7
    assert summary.unpaired_human == 0


def test_the_task_outcome_is_the_last_status_of_each_episode(tmp_path):
    messages = [
        ("/teleop/task_status", T0 + 1, _status(episode=0, elapsed=1.0, grasped=True)),
        (
            "/teleop/task_status",
            T0 + 2,
            _status(episode=0, elapsed=9.5, success=True, completion_time=9.4, in_bin=True),
        ),
        (
            "/teleop/task_status",
            T0 + 3,
            _status(episode=1, elapsed=2.0, failed=True, failure_reason="knocked over"),
        ),
        ("/teleop/task_status", T0 + 4, TYPESTORE.types[STRING](data="not json")),
    ]
    summary = summarize_bag(_write(tmp_path / "bag", messages))
    first, second = summary.episodes
    assert (first.episode, first.state, first.completion_time_s, first.in_bin) == (
        0,
        "succeeded",
        9.4,
        True,
    )
    assert (second.state, second.failure_reason) == ("failed", "knocked over")
    assert summary.unreadable_status == 1
    text = format_summary(summary)
    assert "task: episode 0 succeeded in 9.4 s" in text
    assert "task: episode 1 failed after 2.0 s: knocked over" in text
    assert "1 task_status messages are not JSON objects" in text


def test_the_end_effector_distance_and_path(tmp_path):
    points = [(0.3, 0.0, 0.5), (0.3, 0.04, 0.5), (0.3, 0.04, 0.47)]
    messages = [
        ("/teleop/ee_pose", T0 + k * 10 * MS, _pose(T0 + k * 10 * MS, *p))
        for k, p in enumerate(points)
    ]
    summary = summarize_bag(_write(tmp_path / "bag", messages))
    assert summary.ee_distance_m == pytest.approx(0.05)
    assert summary.ee_path_m == pytest.approx(0.07)


def test_a_bag_without_twists_has_no_latency(tmp_path):
    summary = summarize_bag(_write(tmp_path / "bag", [("/teleop/task_status", T0, _status())]))
    assert summary.receive_latency.pairs == 0
    assert math.isnan(summary.receive_latency.p50_ms)
    assert "latency, recorder receive times: no pairs" in format_summary(summary)


def test_a_missing_bag_is_an_error_naming_it(tmp_path):
    with pytest.raises(BringupError, match="nothing"):
        summarize_bag(tmp_path / "nothing")


def test_the_summary_dict_holds_the_rates(tmp_path):
    data = summarize_bag(_write(tmp_path / "bag", _pipeline_like(n=4))).to_dict()
    rates = {t["topic"]: t["rate_hz"] for t in data["topics"]}
    assert rates["/teleop/human_twist"] == pytest.approx(1 / 0.033)
    json.dumps(data)  # JSON-ready


def test_we_pipeline_summarize_prints_the_summary(tmp_path, capsys):
    bag = _write(tmp_path / "bag", _pipeline_like(n=4))
    assert main(["--summarize", str(bag)]) == 0
    out = capsys.readouterr().out
    assert f"bag {bag}: 8 messages on 4 topics" in out
    assert "4 human, 4 filtered, 4 paired" in out


def test_two_jittered_neighbours_pair_the_right_way_round():
    # The first output lies nearer the second input's receipt, but outputs answer in order.
    stamps = [0, 33 * MS, 66 * MS]
    receipts = [20 * MS, 53 * MS, 86 * MS]
    outputs = [38 * MS, 56 * MS, 87 * MS]
    pairs, lone_inputs, lone_outputs = pair_outputs_with_inputs(stamps, receipts, outputs)
    assert pairs == [(0, 0), (1, 1), (2, 2)]
    assert (lone_inputs, lone_outputs) == (0, 0)


def test_an_output_later_than_the_timeout_answers_nothing():
    pairs, lone_inputs, lone_outputs = pair_outputs_with_inputs([0], [20 * MS], [200 * MS])
    assert (pairs, lone_inputs, lone_outputs) == ([], 1, 1)


def test_stamps_and_receipts_must_match_in_number():
    with pytest.raises(BringupError, match="2 input stamps but 1 receive times"):
        pair_outputs_with_inputs([0, 1], [0], [])


@given(
    spacing=st.lists(st.integers(20 * MS, 45 * MS), min_size=2, max_size=60),
    draws=st.data(),
)
def test_pairing_recovers_the_pipelines_true_pairs(spacing, draws):
    # The hand tracker publishes human twist k (spaced 20-45 ms) 10-80 ms after reading its
    # frame (the stamp), and never reads a frame before it has published the previous one, so
    # a frame is often read before the filter has taken the previous twist. The filter steps
    # 0-2 ms after publication, in order; the recorder receives 0-4 ms after it. One human twist
    # in ten is lost before the filter; answers older than the timeout are dropped by it.
    stamps, receipts, outputs, truth = [], [], [], []
    published = step = 10**12
    for k, gap in enumerate(spacing):
        previous, published = published, published + gap
        mediapipe = draws.draw(st.integers(10 * MS, 80 * MS), label="MediaPipe")
        frame = max(previous + MS // 10, published - mediapipe)
        stamps.append(frame)
        receipts.append(published + draws.draw(st.integers(0, 4 * MS), label="recorder"))
        if draws.draw(st.integers(0, 9), label="lost") == 0:
            continue
        step = max(step + MS // 20, published + draws.draw(st.integers(0, 2 * MS), label="filter"))
        if step - frame < 200 * MS:
            outputs.append(step)
            truth.append((k, len(outputs) - 1))
    pairs, lone_inputs, lone_outputs = pair_outputs_with_inputs(stamps, receipts, outputs)
    assert pairs == truth
    assert (lone_inputs, lone_outputs) == (len(stamps) - len(truth), 0)


# Valid ROS 2 types the Jazzy typestore does not hold, as ``ros2 bag record -a`` meets them: a
# test_msgs type and a service's event type (their definitions, written as rosbag2 does).
ARRAYS = "test_msgs/msg/Arrays"
SERVICE_EVENT = "example_interfaces/srv/AddTwoInts_Event"
_UNKNOWN = {
    "/arrays": (ARRAYS, "bool[3] bool_values", b"\x00\x01\x00\x00\x01\x00\x01"),
    "/add_two_ints/_service_event": (SERVICE_EVENT, "int64 a", b"\x00\x01\x00\x00" + bytes(8)),
}


def _write_with_unknown_types(path, messages, unknown_count):
    """A valid mcap bag: ``messages`` on the pipeline's topics, and ``unknown_count`` messages
    (CDR bytes) on each topic of :data:`_UNKNOWN`, written with their own definitions."""
    writer = BagFileWriter(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conns = {t: writer.add_connection(t, m, typestore=TYPESTORE) for t, m in TOPICS.items()}
    for topic, (msgtype, msgdef, _) in _UNKNOWN.items():
        conns[topic] = writer.add_connection(
            topic, msgtype, msgdef=msgdef, rihs01="RIHS01_" + "0" * 64
        )
    timed = [(t, topic, TYPESTORE.serialize_cdr(msg, TOPICS[topic])) for topic, t, msg in messages]
    timed += [
        (T0 + k * MS, topic, raw)
        for topic, (*_, raw) in _UNKNOWN.items()
        for k in range(unknown_count)
    ]
    for t, topic, raw in sorted(timed, key=lambda m: m[0]):
        writer.write(conns[topic], t, raw)
    writer.close()
    return path


def test_a_valid_bag_with_types_unknown_here_is_summarised_and_they_are_reported_not_decoded(
    tmp_path,
):
    bag = _write_with_unknown_types(tmp_path / "bag", _pipeline_like(n=6), unknown_count=3)
    summary = summarize_bag(bag)
    assert summary.undecoded == {
        "/add_two_ints/_service_event": SERVICE_EVENT,
        "/arrays": ARRAYS,
    }
    assert summary.topic("/arrays").count == 3
    assert summary.topic("/add_two_ints/_service_event").count == 3
    assert summary.messages == 12 + 6
    assert (summary.human_twists, summary.receive_latency.pairs) == (6, 6)
    text = format_summary(summary)
    assert (
        "not decoded (types unknown here; counted): /add_two_ints/_service_event "
        f"[{SERVICE_EVENT}], /arrays [{ARRAYS}]" in text
    )
    assert "corrupt" not in text
    assert main(["--summarize", str(bag)]) == 0


def test_a_bag_of_known_types_reports_nothing_undecoded(tmp_path):
    summary = summarize_bag(_write(tmp_path / "bag", _pipeline_like(n=2)))
    assert summary.undecoded == {}
    assert "not decoded" not in format_summary(summary)


def test_a_flipped_byte_in_a_chunk_is_still_an_error_naming_the_bag(tmp_path):
    bag = _write_with_unknown_types(tmp_path / "bag", _pipeline_like(n=40), unknown_count=3)
    (mcap,) = bag.glob("*.mcap")
    data = bytearray(mcap.read_bytes())
    data[len(data) // 3] ^= 0xFF  # inside the chunk that holds the messages
    mcap.write_bytes(bytes(data))
    with pytest.raises(BringupError, match=rf"{mcap.name}' is corrupt: at byte \d+: chunk CRC"):
        summarize_bag(bag)
