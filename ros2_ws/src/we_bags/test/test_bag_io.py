"""bag_io: rosbag2 reading and atomic writing with Jazzy types, and message conversion."""

from __future__ import annotations

import errno
import sqlite3

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from we_bags.bag_io import (
    DIAGNOSTIC_ARRAY,
    FLOAT64,
    FLOAT64_MULTI_ARRAY,
    LATEST_STAMP_NS,
    TWIST,
    TWIST_STAMPED,
    TYPESTORE,
    BagWriter,
    bag_topics,
    debug_msg,
    diagnostics_msg,
    float64_msg,
    read_bag,
    time_msg,
    twist_msg,
    twist_stamped_msg,
    verify_bag,
)
from we_bags.errors import WEBagsError
from we_bags.mcap_storage import McapStorageWriter
from we_filter.messages import scalar_from_float64, twist_from_msg, twist_from_twist_stamped
from we_filter.parameters import FilterSessionConfig
from we_filter.session import FilterSession
from we_filter.stamped import StampedTwist, stamp_to_ns

S = 1_000_000_000
TWIST_VEC = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])


def write_bag(path, records, topics=None, storage="mcap"):
    topics = topics or {"/a": TWIST_STAMPED, "/b": FLOAT64}
    with BagWriter(path, topics, storage=storage) as bag:
        for topic, t, msg in records:
            bag.write(topic, t, msg)
    return path


def test_time_msg_splits_nanoseconds_into_sec_and_nanosec():
    stamp = time_msg(3 * S + 7)
    assert (stamp.sec, stamp.nanosec) == (3, 7)
    assert stamp_to_ns(stamp) == 3 * S + 7


def test_twist_stamped_round_trips_through_cdr():
    plain = StampedTwist(5 * S + 11, "panda_link0", TWIST_VEC)
    raw = TYPESTORE.serialize_cdr(twist_stamped_msg(plain), TWIST_STAMPED)
    back = twist_from_twist_stamped(TYPESTORE.deserialize_cdr(raw, TWIST_STAMPED))
    assert back.stamp_ns == plain.stamp_ns
    assert back.frame_id == "panda_link0"
    np.testing.assert_array_equal(back.twist, TWIST_VEC)


def test_plain_twist_and_float64_convert_with_the_callers_stamp():
    assert twist_from_msg(twist_msg(TWIST_VEC), 9, "").stamp_ns == 9
    np.testing.assert_array_equal(twist_from_msg(twist_msg(TWIST_VEC), 9).twist, TWIST_VEC)
    assert scalar_from_float64(float64_msg(0.25), 4).value == 0.25


def _one_step_session():
    s = FilterSession(FilterSessionConfig(mode="mda"))
    s.on_robot_twist(StampedTwist(S, "panda_link0", TWIST_VEC), S)
    return s, s.on_human_twist(StampedTwist(S + 1, "panda_link0", TWIST_VEC * 0.5), S + 1)


def test_debug_message_carries_the_labelled_layout_and_data():
    _, out = _one_step_session()
    msg = debug_msg(out.debug)
    raw = TYPESTORE.serialize_cdr(msg, FLOAT64_MULTI_ARRAY)
    back = TYPESTORE.deserialize_cdr(raw, FLOAT64_MULTI_ARRAY)
    assert [d.label for d in back.layout.dim] == ["e_R,e_c,W_c,accepted", "vx,vy,vz,wx,wy,wz"]
    assert [(d.size, d.stride) for d in back.layout.dim] == [(4, 24), (6, 6)]
    np.testing.assert_array_equal(back.data, out.debug.data())


def test_diagnostics_message_has_one_status_with_the_counters():
    s, _ = _one_step_session()
    msg = diagnostics_msg(s.diagnostics(2 * S), "we_filter: filter")
    back = TYPESTORE.deserialize_cdr(
        TYPESTORE.serialize_cdr(msg, DIAGNOSTIC_ARRAY), DIAGNOSTIC_ARRAY
    )
    (status,) = back.status
    values = {kv.key: kv.value for kv in status.values}
    assert status.name == "we_filter: filter"
    assert values["mode"] == "mda"
    assert values["twist_steps"] == "1"
    assert stamp_to_ns(back.header.stamp) == 2 * S


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_written_bag_reads_back_in_recorded_order(tmp_path, storage):
    records = [
        ("/a", S, twist_stamped_msg(StampedTwist(S, "f", TWIST_VEC))),
        ("/b", 2 * S, float64_msg(0.5)),
        ("/a", 3 * S, twist_stamped_msg(StampedTwist(3 * S, "f", -TWIST_VEC))),
    ]
    path = write_bag(tmp_path / "bag", records, storage=storage)
    got = list(read_bag(path, {"/a": TWIST_STAMPED, "/b": FLOAT64}))
    assert [(r.topic, r.log_time_ns) for r in got] == [("/a", S), ("/b", 2 * S), ("/a", 3 * S)]
    assert got[1].msg.data == 0.5
    with Reader(path) as reader:
        assert reader.metadata["storage_identifier"] == storage
        assert reader.metadata["version"] == 9


def test_written_bag_declares_jazzy_types_and_hashes(tmp_path):
    path = write_bag(tmp_path / "bag", [])
    with Reader(path) as reader:
        conn = {c.topic: c for c in reader.connections}["/a"]
    assert conn.msgtype == TWIST_STAMPED
    assert conn.digest == TYPESTORE.hash_rihs01(TWIST_STAMPED)
    assert bag_topics(path) == {"/a": TWIST_STAMPED, "/b": FLOAT64}


def test_read_bag_refuses_a_topic_of_the_wrong_type(tmp_path):
    path = write_bag(tmp_path / "bag", [], topics={"/a": TWIST})
    with pytest.raises(WEBagsError, match="'/a'.*geometry_msgs/msg/Twist, expected"):
        list(read_bag(path, {"/a": TWIST_STAMPED}))


def test_read_bag_refuses_a_missing_required_topic(tmp_path):
    path = write_bag(tmp_path / "bag", [])
    with pytest.raises(WEBagsError, match="lacks topic.*/c"):
        list(read_bag(path, {"/c": TWIST_STAMPED}, required=["/c"]))


def test_read_bag_refuses_a_missing_bag(tmp_path):
    with pytest.raises(WEBagsError, match="does not exist"):
        list(read_bag(tmp_path / "nope", {}))


def test_read_bag_refuses_a_corrupt_bag(tmp_path):
    records = [("/b", k * S, float64_msg(k)) for k in range(1, 50)]
    path = write_bag(tmp_path / "bag", records)
    data_file = next(path.glob("*.mcap"))
    data_file.write_bytes(data_file.read_bytes()[:200])
    with pytest.raises(WEBagsError, match="bag"):
        list(read_bag(path, {"/b": FLOAT64}))


def test_read_bag_refuses_a_directory_without_metadata(tmp_path):
    (tmp_path / "bag").mkdir()
    with pytest.raises(WEBagsError, match="cannot open bag"):
        list(read_bag(tmp_path / "bag", {}))


def test_writer_leaves_nothing_behind_when_the_block_fails(tmp_path):
    target = tmp_path / "out"

    def fail_midway():
        with BagWriter(target, {"/b": FLOAT64}) as bag:
            bag.write("/b", S, float64_msg(1.0))
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        fail_midway()
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []


def test_writer_refuses_an_existing_output(tmp_path):
    (tmp_path / "out").mkdir()
    with pytest.raises(WEBagsError, match="exists already"), BagWriter(tmp_path / "out", {}):
        pass


def test_writer_refuses_an_undeclared_topic_and_leaves_nothing(tmp_path):
    with (
        pytest.raises(WEBagsError, match="not declared"),
        BagWriter(tmp_path / "out", {"/b": FLOAT64}) as bag,
    ):
        bag.write("/c", S, float64_msg(1.0))
    assert list(tmp_path.iterdir()) == []


def test_writer_refuses_a_negative_log_time(tmp_path):
    with (
        pytest.raises(WEBagsError, match="log time must not be negative"),
        BagWriter(tmp_path / "out", {"/b": FLOAT64}) as bag,
    ):
        bag.write("/b", -1, float64_msg(1.0))
    assert list(tmp_path.iterdir()) == []


def test_a_bag_from_log_time_zero_is_written_and_read_whole(tmp_path):
    bag = write_bag(tmp_path / "bag", _floats(390, first=0))
    assert [r.log_time_ns for r in read_bag(bag, {"/b": FLOAT64})] == [k * S for k in range(390)]


def test_writer_refuses_a_non_jazzy_type(tmp_path):
    with pytest.raises(WEBagsError, match="not Jazzy"):
        BagWriter(tmp_path / "out", {"/b": "my_msgs/msg/Thing"})


def test_writer_is_deterministic(tmp_path):
    records = [("/b", k * S, float64_msg(k / 3)) for k in range(1, 20)]
    (tmp_path / "1").mkdir()
    (tmp_path / "2").mkdir()
    a = write_bag(tmp_path / "1" / "bag", records)
    b = write_bag(tmp_path / "2" / "bag", records)
    assert (a / "bag.mcap").read_bytes() == (b / "bag.mcap").read_bytes()
    assert (a / "metadata.yaml").read_text() == (b / "metadata.yaml").read_text()


# ---------------------------------------------------------------- verification


def _floats(n, first=1):
    return [("/b", k * S, float64_msg(k)) for k in range(first, first + n)]


def test_a_written_mcap_bag_verifies_with_its_crcs_and_counts(tmp_path):
    check = verify_bag(write_bag(tmp_path / "bag", _floats(5)))
    assert check.storage == "mcap"
    assert check.message_counts == {"/a": 0, "/b": 5}
    assert check.verified[0] == "message counts of 2 topic(s) against metadata.yaml"
    assert check.verified[1:] == (
        "1 chunk CRC(s)",
        "data section CRC",
        "summary CRC",
        "counts of the statistics record",
    )
    assert check.unverified == ()
    assert check.undecoded == {}


def test_a_written_sqlite3_bag_verifies_its_counts_and_says_contents_are_not(tmp_path):
    check = verify_bag(write_bag(tmp_path / "bag", _floats(5), storage="sqlite3"))
    assert check.verified == (
        "message counts of 2 topic(s) against metadata.yaml",
        "SQLite quick_check",
    )
    assert check.unverified == ("message contents (sqlite3 bags carry no checksums)",)


def _set_metadata_count(bag, topic, count):
    meta = bag / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    for entry in doc["rosbag2_bagfile_information"]["topics_with_message_count"]:
        if entry["topic_metadata"]["name"] == topic:
            entry["message_count"] = count
    meta.write_text(yaml.safe_dump(doc))


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_a_count_that_differs_from_metadata_yaml_is_refused_naming_both(tmp_path, storage):
    bag = write_bag(tmp_path / "bag", _floats(3), storage=storage)
    _set_metadata_count(bag, "/b", 4)
    match = f"metadata.yaml counts 4 message.s. on '/b', the {storage} storage holds 3"
    with pytest.raises(WEBagsError, match=match):
        verify_bag(bag)
    with pytest.raises(WEBagsError, match=match):
        list(read_bag(bag, {"/b": FLOAT64}))


def test_a_row_missing_from_an_sqlite3_bag_is_refused(tmp_path):
    bag = write_bag(tmp_path / "bag", _floats(3), storage="sqlite3")
    with sqlite3.connect(next(bag.glob("*.db3"))) as con:
        con.execute("DELETE FROM messages WHERE id = 2")
    con.close()
    with pytest.raises(
        WEBagsError, match="counts 3 message.s. on '/b', the sqlite3 storage holds 2"
    ):
        list(read_bag(bag, {"/b": FLOAT64}))


def _rosbags_bag_from_log_time_zero(path, n):
    """A bag as other tools may write it: rosbags' own Writer, first log time 0."""
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/b", FLOAT64, typestore=TYPESTORE)
        for k in range(n):
            writer.write(conn, k * 10_000_000, TYPESTORE.serialize_cdr(float64_msg(k), FLOAT64))
    return path


def test_a_rosbags_bag_starting_at_log_time_zero_reads_whole_without_a_workaround(tmp_path):
    bag = _rosbags_bag_from_log_time_zero(tmp_path / "bag", 390)
    with Reader(bag) as reader:  # what rosbags' own mcap reader makes of it: nothing
        assert list(reader.messages()) == []
    records = list(read_bag(bag, {"/b": FLOAT64}))
    assert [r.log_time_ns for r in records] == [k * 10_000_000 for k in range(390)]
    assert [r.msg.data for r in records[:3]] == [0.0, 1.0, 2.0]


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_what_is_read_is_counted_against_metadata_yaml_after_the_last_message(tmp_path, storage):
    bag = write_bag(tmp_path / "bag", _floats(3), storage=storage)
    _set_metadata_count(bag, "/b", 4)
    with pytest.raises(WEBagsError, match="read 3 message.s. on '/b', metadata.yaml counts 4"):
        list(read_bag(bag, {"/b": FLOAT64}, verify=False))


# ---------------------------------------------------------------- writer failures


def test_an_unwritable_output_directory_is_a_clear_error(tmp_path, monkeypatch):
    def refuse(**kwargs):
        raise PermissionError(errno.EACCES, "Permission denied", kwargs["dir"])

    monkeypatch.setattr("we_bags.bag_io.tempfile.mkdtemp", refuse)
    with (
        pytest.raises(
            WEBagsError, match=r"cannot create output bag .*/out' in .*: Permission denied"
        ),
        BagWriter(tmp_path / "out", {"/b": FLOAT64}),
    ):
        pass
    assert list(tmp_path.iterdir()) == []


def test_an_output_under_proc_is_a_clear_error():
    with (
        pytest.raises(WEBagsError, match="in '/proc': No such file or directory"),
        BagWriter("/proc/we_filter_out", {"/b": FLOAT64}),
    ):
        pass


@pytest.mark.parametrize("where", ["write", "close"])
def test_a_full_disk_inside_the_storage_writer_is_a_clear_error_and_leaves_nothing(
    tmp_path, monkeypatch, where
):
    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(McapStorageWriter, where, full)
    with pytest.raises(WEBagsError, match="output bag .*: No space left on device"):
        write_bag(tmp_path / "out", _floats(3))
    assert list(tmp_path.iterdir()) == []


def test_a_stamp_past_2038_is_refused_as_unserialisable_and_leaves_nothing(tmp_path):
    late = LATEST_STAMP_NS + 1
    msg = twist_stamped_msg(StampedTwist(late, "f", TWIST_VEC))
    with pytest.raises(WEBagsError, match="cannot serialise a geometry_msgs/msg/TwistStamped"):
        write_bag(tmp_path / "out", [("/a", late, msg)])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("exc", [KeyboardInterrupt, SystemExit])
def test_an_interrupted_writer_leaves_nothing(tmp_path, exc):
    def interrupted():
        with BagWriter(tmp_path / "out", {"/b": FLOAT64}) as bag:
            bag.write("/b", S, float64_msg(1.0))
            raise exc

    with pytest.raises(exc):
        interrupted()
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- bags other tools wrote

ARRAYS = "test_msgs/msg/Arrays"  # a valid ROS 2 type that the Jazzy typestore does not hold


def _recorded_bag(path, channels, files=1, flip_at=None):
    """A bag as ``ros2 bag record`` writes it, its mcap files written with the mcap library
    directly: ``channels`` maps topic -> (type, message definition, [(log time, CDR bytes)]),
    split round-robin over ``files`` files (chunk CRCs on, zstd chunks)."""
    path.mkdir()
    names = [f"{path.name}_{k}.mcap" for k in range(files)]
    writers = []
    for name in names:
        f = (path / name).open("wb")
        writer = McapWriter(f, compression=CompressionType.ZSTD)
        writer.start(profile="ros2", library="rosbag2 (as)")
        writers.append((f, writer, {}))
    topics_meta, total = [], 0
    for topic, (msgtype, msgdef, messages) in channels.items():
        for k, (t, data) in enumerate(messages):
            f, writer, ids = writers[k % files]
            if topic not in ids:
                schema = writer.register_schema(msgtype, "ros2msg", msgdef.encode())
                qos = {"offered_qos_profiles": ""}
                ids[topic] = writer.register_channel(topic, "cdr", schema, qos)
            writer.add_message(ids[topic], log_time=t, data=data, publish_time=t)
        total += len(messages)
        topics_meta.append(
            {
                "topic_metadata": {
                    "name": topic,
                    "type": msgtype,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": [],
                    "type_description_hash": "RIHS01_" + "0" * 64,
                },
                "message_count": len(messages),
            }
        )
    for f, writer, _ in writers:
        writer.finish()
        f.close()
    info = {
        "version": 9,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": 0},
        "starting_time": {"nanoseconds_since_epoch": 0},
        "message_count": total,
        "topics_with_message_count": topics_meta,
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": names,
        "files": [],
        "custom_data": {},
        "ros_distro": "jazzy",
    }
    (path / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}))
    return path


def _float_cdr(value):
    return TYPESTORE.serialize_cdr(float64_msg(value), FLOAT64)


def _arrays_and_floats(path, **kw):
    arrays = [(k * S, b"\x00\x01\x00\x00\x01\x00\x01") for k in range(1, 8)]
    floats = [(k * S + 1, _float_cdr(k)) for k in range(1, 6)]
    channels = {
        "/arrays": (ARRAYS, "bool[3] bool_values\nbyte[3] byte_values", arrays),
        "/b": (FLOAT64, "float64 data", floats),
    }
    return _recorded_bag(path, channels, **kw)


def test_a_valid_bag_with_a_type_unknown_here_is_counted_and_reported_not_decoded(tmp_path):
    bag = _arrays_and_floats(tmp_path / "bag")
    check = verify_bag(bag)
    assert check.message_counts == {"/arrays": 7, "/b": 5}
    assert check.undecoded == {"/arrays": ARRAYS}
    assert "1 chunk CRC(s)" in check.verified
    records = list(read_bag(bag, bag_topics(bag)))
    arrays = [r for r in records if r.topic == "/arrays"]
    assert [(r.decoded, r.msg) for r in arrays] == [(False, b"\x00\x01\x00\x00\x01\x00\x01")] * 7
    assert [r.msg.data for r in records if r.topic == "/b"] == [1.0, 2.0, 3.0, 4.0, 5.0]
    assert [r.log_time_ns for r in records] == sorted(r.log_time_ns for r in records)


def test_a_split_bag_is_read_in_log_time_order_across_its_files(tmp_path):
    bag = _arrays_and_floats(tmp_path / "bag", files=2)
    assert verify_bag(bag).message_counts == {"/arrays": 7, "/b": 5}
    times = [r.log_time_ns for r in read_bag(bag, bag_topics(bag))]
    assert times == sorted(times)
    assert len(times) == 12


def test_a_flipped_byte_in_a_chunk_of_a_recorded_bag_is_caught_naming_file_and_offset(tmp_path):
    bag = _arrays_and_floats(tmp_path / "bag")
    mcap = next(bag.glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    at = 8
    while data[at] != 0x06:  # the first chunk record
        at += 9 + int.from_bytes(data[at + 1 : at + 9], "little")
    data[at + 70] ^= 0x01  # inside its compressed records
    mcap.write_bytes(bytes(data))
    with pytest.raises(WEBagsError, match=rf"mcap file '{mcap}' is corrupt: at byte {at}: chunk"):
        list(read_bag(bag, bag_topics(bag)))


def test_metadata_yaml_has_rosbag2_version_9_fields_and_rosbags_reads_the_bag_back(tmp_path):
    bag = write_bag(tmp_path / "bag", [*_floats(3), ("/a", 5 * S, twist_stamped_msg(
        StampedTwist(5 * S, "panda_link0", TWIST_VEC)))])  # fmt: skip
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    # The fields rosbag2 (jazzy) reads for version 9 (rosbag2_storage/yaml.hpp), with their types.
    assert info["version"] == 9
    assert info["storage_identifier"] == "mcap"
    assert isinstance(info["duration"]["nanoseconds"], int)
    assert info["starting_time"]["nanoseconds_since_epoch"] == S
    assert info["message_count"] == 4
    assert info["relative_file_paths"] == ["bag.mcap"]
    assert (info["compression_format"], info["compression_mode"]) == ("", "")
    assert [f["path"] for f in info["files"]] == ["bag.mcap"]
    assert {"starting_time", "duration", "message_count"} <= set(info["files"][0])
    assert isinstance(info["ros_distro"], str)
    assert info["custom_data"] in (None, {})
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert {n: t["message_count"] for n, t in topics.items()} == {"/a": 1, "/b": 3}
    for entry in topics.values():
        meta = entry["topic_metadata"]
        assert set(meta) == {
            "name",
            "type",
            "serialization_format",
            "offered_qos_profiles",
            "type_description_hash",
        }
        assert meta["serialization_format"] == "cdr"
        assert meta["type_description_hash"].startswith("RIHS01_")
    with Reader(bag) as reader:  # rosbags' own reader, not ours
        read = [
            (c.topic, t, TYPESTORE.deserialize_cdr(raw, c.msgtype))
            for c, t, raw in reader.messages()
        ]
    assert [(topic, t) for topic, t, _ in read] == [
        ("/b", S),
        ("/b", 2 * S),
        ("/b", 3 * S),
        ("/a", 5 * S),
    ]
    assert read[1][2].data == 2.0
    assert twist_from_twist_stamped(read[3][2]).frame_id == "panda_link0"


def test_the_mcap_file_carries_what_ros2_bag_record_writes(tmp_path):
    bag = write_bag(tmp_path / "bag", _floats(3))
    with (bag / "bag.mcap").open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        header = reader.get_header()
        summary = reader.get_summary()
        metadata = list(reader.iter_metadata())
    assert header.profile == "ros2"
    assert {s.name: s.encoding for s in summary.schemas.values()} == {
        TWIST_STAMPED: "ros2msg",
        FLOAT64: "ros2msg",
    }
    assert {c.topic: c.message_encoding for c in summary.channels.values()} == {
        "/a": "cdr",
        "/b": "cdr",
    }
    assert all("offered_qos_profiles" in c.metadata for c in summary.channels.values())
    assert [m.name for m in metadata] == ["rosbag2"]
    assert "version: 9" in metadata[0].metadata["serialized_metadata"]
    assert summary.statistics.message_count == 3
