"""bag_integrity: every CRC and count of an mcap file through the mcap library; sqlite3 counts."""

from __future__ import annotations

import sqlite3
import struct

import pytest
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.rosbag2 import StoragePlugin, Writer
from we_bags.bag_integrity import scan_mcap, scan_sqlite3
from we_bags.bag_io import FLOAT64, TYPESTORE, BagWriter, float64_msg
from we_bags.errors import WEBagsError

S = 1_000_000_000
TOPICS = {"/a": FLOAT64, "/b": FLOAT64}


def records(n):
    return [("/a" if k % 3 else "/b", k * S, float64_msg(k / 7)) for k in range(1, n + 1)]


def bagwriter_bag(path, n=30, storage="mcap"):
    """A bag written by BagWriter (its mcap file by the mcap library, CRCs on)."""
    with BagWriter(path, TOPICS, storage=storage) as bag:
        for topic, t, msg in records(n):
            bag.write(topic, t, msg)
    return path


def rosbags_bag(path, stamps):
    """A bag written by rosbags' Writer alone: every CRC 0, no statistics, log times as given."""
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {t: writer.add_connection(t, FLOAT64, typestore=TYPESTORE) for t in TOPICS}
        for k, t in enumerate(stamps):
            raw = TYPESTORE.serialize_cdr(float64_msg(k), FLOAT64)
            writer.write(conns["/a" if k % 3 else "/b"], t, raw)
    return path


def mcap_file(bag):
    return next(bag.glob("*.mcap"))


def flipped(path, at):
    data = bytearray(path.read_bytes())
    data[at] ^= 0xFF
    path.write_bytes(bytes(data))


def first_chunk(data):
    """(offset, length) of the first chunk record, walking the records after the magic."""
    at = 8
    while True:
        op, length = struct.unpack_from("<BQ", data, at)
        if op == 0x06:
            return at, length
        at += 9 + length


def test_a_bag_written_by_bagwriter_carries_every_crc_and_statistics(tmp_path):
    scan = scan_mcap(mcap_file(bagwriter_bag(tmp_path / "bag")))
    assert scan.counts == {"/a": 20, "/b": 10}
    assert scan.types == {"/a": FLOAT64, "/b": FLOAT64}
    assert scan.verified == (
        "1 chunk CRC(s)",
        "data section CRC",
        "summary CRC",
        "counts of the statistics record",
    )
    assert scan.unverified == ()


def test_a_bag_written_by_rosbags_alone_is_reported_without_crcs(tmp_path):
    scan = scan_mcap(mcap_file(rosbags_bag(tmp_path / "bag", [k * S for k in range(1, 31)])))
    assert scan.counts == {"/a": 20, "/b": 10}
    assert scan.unverified == (
        "1 of 1 chunk(s) carry no CRC",
        "data section CRC (0)",
        "summary CRC (0)",
        "no statistics record",
    )


def test_every_single_byte_flip_of_a_written_file_is_detected(tmp_path):
    path = mcap_file(bagwriter_bag(tmp_path / "bag", n=8))
    data = path.read_bytes()
    copy = tmp_path / "copy.mcap"
    undetected = []
    for at in range(len(data)):
        copy.write_bytes(data)
        flipped(copy, at)
        try:
            scan_mcap(copy)
        except WEBagsError:
            continue
        undetected.append(at)
    assert undetected == []


def test_a_flipped_byte_in_a_chunk_names_the_file_the_chunk_crc_and_its_offset(tmp_path):
    path = mcap_file(bagwriter_bag(tmp_path / "bag"))
    at, length = first_chunk(path.read_bytes())
    flipped(path, at + 9 + length - 3)  # inside the last message's data
    with pytest.raises(
        WEBagsError,
        match=rf"mcap file '{path}' is corrupt: at byte {at}: chunk CRC is 0x[0-9a-f]{{8}}, "
        r"recorded 0x[0-9a-f]{8}",
    ):
        scan_mcap(path)


def test_a_flipped_byte_in_the_summary_fails_the_summary_crc(tmp_path):
    path = mcap_file(bagwriter_bag(tmp_path / "bag"))
    flipped(path, path.stat().st_size - 8 - 29 - 40)  # inside the summary, before the footer
    with pytest.raises(WEBagsError, match="summary CRC is 0x[0-9a-f]{8}, the footer records"):
        scan_mcap(path)


def test_messages_at_log_time_zero_are_counted_like_any_other(tmp_path):
    scan = scan_mcap(mcap_file(rosbags_bag(tmp_path / "bag", [k * S for k in range(30)])))
    assert scan.counts == {"/a": 20, "/b": 10}


def test_a_channel_of_a_type_nobody_here_knows_is_counted_with_its_type(tmp_path):
    path = tmp_path / "arrays.mcap"
    with path.open("wb") as f:
        writer = McapWriter(f, compression=CompressionType.ZSTD)
        writer.start(profile="ros2", library="test")
        schema = writer.register_schema("test_msgs/msg/Arrays", "ros2msg", b"bool[3] bool_values")
        channel = writer.register_channel("/arrays", "cdr", schema)
        for k in range(5):
            writer.add_message(
                channel, log_time=k * S, data=b"\x00\x01\x00\x00\x01\x00\x01", publish_time=k * S
            )
        writer.finish()
    scan = scan_mcap(path)
    assert scan.counts == {"/arrays": 5}
    assert scan.types == {"/arrays": "test_msgs/msg/Arrays"}
    assert "1 chunk CRC(s)" in scan.verified


def _with_statistics(path, total, chunks, per_channel):
    """Append a statistics record to the summary section, just before the footer (a rosbags
    file: no summary CRC to break)."""
    data = path.read_bytes()
    pairs = b"".join(struct.pack("<HQ", cid, n) for cid, n in per_channel.items())
    body = struct.pack("<QHIIIIQQ", total, 1, 2, 0, 0, chunks, 0, 0)
    body += struct.pack("<I", len(pairs)) + pairs
    record = struct.pack("<BQ", 0x0B, len(body)) + body
    path.write_bytes(data[:-37] + record + data[-37:])


def test_counts_of_the_statistics_record_are_checked(tmp_path):
    path = mcap_file(rosbags_bag(tmp_path / "bag", [k * S for k in range(1, 31)]))
    _with_statistics(path, 30, 1, {1: 20, 2: 10})
    assert "counts of the statistics record" in scan_mcap(path).verified


@pytest.mark.parametrize(
    ("total", "chunks", "per_channel", "match"),
    [
        (31, 1, {1: 20, 2: 10}, "statistics record counts 31 message.s., the file holds 30"),
        (30, 2, {1: 20, 2: 10}, "statistics record counts 2 chunk.s., the file holds 1"),
        (
            30,
            1,
            {1: 19, 2: 11},
            "statistics record counts 19 message.s. on '/a', the file holds 20",
        ),
    ],
    ids=["total", "chunks", "channel"],
)
def test_statistics_that_disagree_with_the_file_are_refused(
    tmp_path, total, chunks, per_channel, match
):
    path = mcap_file(rosbags_bag(tmp_path / "bag", [k * S for k in range(1, 31)]))
    _with_statistics(path, total, chunks, per_channel)
    with pytest.raises(WEBagsError, match=match):
        scan_mcap(path)


@pytest.mark.parametrize(
    ("cut", "match"),
    [
        (lambda d: d[:200], "runs past the end"),
        (lambda d: b"x" + d[1:], "at byte 0: not a valid MCAP file, invalid magic"),
    ],
    ids=["truncated", "magic"],
)
def test_a_damaged_file_is_refused_by_name(tmp_path, cut, match):
    path = mcap_file(bagwriter_bag(tmp_path / "bag"))
    path.write_bytes(cut(path.read_bytes()))
    with pytest.raises(WEBagsError, match=rf"mcap file '{path}' is corrupt: .*{match}"):
        scan_mcap(path)


def test_sqlite3_scan_counts_topics_and_says_what_it_cannot_check(tmp_path):
    bag = bagwriter_bag(tmp_path / "bag", storage="sqlite3")
    scan = scan_sqlite3(next(bag.glob("*.db3")))
    assert scan.counts == {"/a": 20, "/b": 10}
    assert scan.verified == ("SQLite quick_check",)
    assert scan.unverified == ("message contents (sqlite3 bags carry no checksums)",)


def test_sqlite3_scan_refuses_a_file_that_is_no_database(tmp_path):
    path = tmp_path / "x.db3"
    path.write_bytes(b"not a database" * 100)
    with pytest.raises(WEBagsError, match=r"sqlite3 file .* is unreadable"):
        scan_sqlite3(path)


def test_sqlite3_scan_refuses_messages_of_no_topic(tmp_path):
    bag = bagwriter_bag(tmp_path / "bag", storage="sqlite3")
    db = next(bag.glob("*.db3"))
    with sqlite3.connect(db) as con:
        con.execute("UPDATE messages SET topic_id = 99 WHERE id = 1")
    con.close()
    with pytest.raises(WEBagsError, match="1 message.s. of no topic"):
        scan_sqlite3(db)
