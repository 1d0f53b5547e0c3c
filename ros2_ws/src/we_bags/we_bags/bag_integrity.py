"""Integrity of rosbag2 storage files, read without rosbags' readers: checksums and counts.

rosbags 0.10.9 reads mcap without looking at a single CRC, skips every chunk whose first message
has log time 0 (``MCAPFile.messages``), and its writer leaves every CRC 0, which the mcap format
defines as "not computed". This module reads the files itself:

* :func:`scan_mcap` walks every record of an mcap file, checks each CRC present (chunk, data
  section, summary), counts each topic's messages inside and outside the chunks and compares the
  counts with the file's own statistics record and message indexes;
* :func:`seal_mcap` computes the CRCs of an mcap file that rosbags wrote and writes them in place
  (:class:`~we_bags.bag_io.BagWriter` does so before the bag is moved into place);
* :func:`scan_sqlite3` counts each topic's messages and runs SQLite's ``quick_check``; an sqlite3
  bag holds no checksum of its messages.

Every problem raises :class:`~we_bags.errors.WEBagsError` naming the file, and the byte offset
for an mcap file.
"""

from __future__ import annotations

import sqlite3
import struct
import zlib
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from rosbags.rosbag2.storage_mcap import DECOMPRESSORS

from we_bags.errors import WEBagsError

__all__ = ["StorageScan", "scan_mcap", "scan_sqlite3", "seal_mcap"]

MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_FOOTER, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 0x01, 0x02, 0x04, 0x05, 0x06
OP_MESSAGE_INDEX, OP_CHUNK_INDEX, OP_STATISTICS, OP_DATA_END = 0x07, 0x08, 0x0B, 0x0F
_HEAD = struct.Struct("<BQ")  # opcode, body length
_CHUNK_CRC_AT = 24  # in a chunk body: start time, end time, uncompressed size (u64 each), then CRC
_FOOTER_CRC_AT = 16  # in the footer body: summary start, summary offset start (u64 each), then CRC
_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")


@dataclass(frozen=True, slots=True)
class StorageScan:
    """What one storage file holds and what could be checked in it.

    ``counts`` are messages per topic, counted in the file itself; ``verified`` and ``unverified``
    name the checks made and the ones the file gives no means for; ``messages_in_zero_chunks``
    counts the messages of mcap chunks that start at log time 0 (rosbags' reader skips them).
    """

    counts: dict[str, int]
    verified: tuple[str, ...]
    unverified: tuple[str, ...]
    messages_in_zero_chunks: int = 0


class _CorruptError(Exception):
    """A structural problem at a byte offset, turned into a WEBagsError naming the file."""

    def __init__(self, offset: int | None, problem: str) -> None:
        super().__init__(problem if offset is None else f"at byte {offset}: {problem}")


# ---------------------------------------------------------------------- mcap records


def _read_record(f: BinaryIO, size: int) -> tuple[int, int, bytes, bytes]:
    """(offset, opcode, head bytes, body) of the record at the file position."""
    offset = f.tell()
    head = f.read(_HEAD.size)
    if len(head) < _HEAD.size:
        raise _CorruptError(offset, "the file ends inside a record header")
    op, length = _HEAD.unpack(head)
    if length > size - offset - _HEAD.size:
        raise _CorruptError(
            offset, f"record 0x{op:02x} of {length} bytes runs past the end of the file"
        )
    return offset, op, head, f.read(length)


def _string(body: bytes, at: int) -> tuple[str, int]:
    (n,) = _U32.unpack_from(body, at)
    if at + 4 + n > len(body):
        raise struct.error(f"a string of {n} bytes runs past its record")
    return body[at + 4 : at + 4 + n].decode(), at + 4 + n


@dataclass(frozen=True, slots=True)
class _Chunk:
    start_time: int
    crc: int
    records: bytes  # uncompressed


def _chunk(body: bytes, offset: int) -> _Chunk:
    start, _end, usize, crc = struct.unpack_from("<QQQI", body, 0)
    compression, at = _string(body, 28)
    (csize,) = _U64.unpack_from(body, at)
    data = body[at + 8 :]
    if csize != len(data):
        raise _CorruptError(
            offset, f"chunk says {csize} compressed bytes, its record holds {len(data)}"
        )
    decompress: Callable[[bytes, int], bytes] | None = DECOMPRESSORS.get(compression)
    if decompress is None:
        raise _CorruptError(offset, f"chunk compression {compression!r} is not supported")
    try:
        records = decompress(data, usize)
    except Exception as err:  # zstd and lz4 raise their own types on bad data
        raise _CorruptError(offset, f"chunk does not decompress: {err}") from err
    if len(records) != usize:
        raise _CorruptError(
            offset, f"chunk says {usize} bytes uncompressed, it holds {len(records)}"
        )
    return _Chunk(start, crc, records)


def _inner_records(chunk: _Chunk, offset: int) -> list[tuple[int, bytes]]:
    out, at = [], 0
    data = chunk.records
    while at < len(data):
        if at + _HEAD.size > len(data):
            raise _CorruptError(offset, f"chunk ends inside a record header at its byte {at}")
        op, length = _HEAD.unpack_from(data, at)
        at += _HEAD.size
        if at + length > len(data):
            raise _CorruptError(
                offset, f"a record inside the chunk runs past its end (chunk byte {at})"
            )
        out.append((op, data[at : at + length]))
        at += length
    return out


def _open_mcap(f: BinaryIO, offset: int = 0) -> int:
    """Check the leading magic; the running data-section CRC after it."""
    if f.read(len(MAGIC)) != MAGIC:
        raise _CorruptError(offset, "not an mcap file (no leading magic)")
    return zlib.crc32(MAGIC)


# ---------------------------------------------------------------------- scanning


class _McapScan:
    def __init__(self) -> None:
        self.topics: dict[int, str] = {}
        self.counts: Counter[int] = Counter()
        self.chunks = self.chunk_crcs = 0
        self.chunk_messages: dict[int, int] = {}  # chunk offset -> messages
        self.zero_chunks: set[int] = set()  # offsets of chunks starting at log time 0
        self.statistics: tuple[int, int, dict[int, int]] | None = None  # total, chunks, per channel
        self.indexed_chunks = 0
        self._chunk_counts: Counter[int] | None = None  # the latest chunk's, for its indexes
        self._chunk_indexed: Counter[int] = Counter()
        self._chunk_offset = 0

    def channel(self, body: bytes) -> None:
        (cid,) = _U16.unpack_from(body, 0)
        topic, _ = _string(body, 4)
        self.topics.setdefault(cid, topic)

    def data_record(self, offset: int, op: int, body: bytes) -> None:
        if op != OP_MESSAGE_INDEX:
            self.end_chunk()
        if op == OP_CHANNEL:
            self.channel(body)
        elif op == OP_MESSAGE:
            self.counts[_U16.unpack_from(body, 0)[0]] += 1
        elif op == OP_CHUNK:
            self.chunk(offset, body)
        elif op == OP_MESSAGE_INDEX:
            (cid,) = _U16.unpack_from(body, 0)
            (n,) = _U32.unpack_from(body, 2)
            if self._chunk_counts is None:
                raise _CorruptError(offset, "a message index that follows no chunk")
            self._chunk_indexed[cid] += n // 16

    def chunk(self, offset: int, body: bytes) -> None:
        chunk = _chunk(body, offset)
        self.chunks += 1
        if chunk.crc:
            actual = zlib.crc32(chunk.records)
            if actual != chunk.crc:
                raise _CorruptError(
                    offset, f"chunk CRC is 0x{actual:08x}, recorded 0x{chunk.crc:08x}"
                )
            self.chunk_crcs += 1
        counts: Counter[int] = Counter()
        for op, inner in _inner_records(chunk, offset):
            if op == OP_CHANNEL:
                self.channel(inner)
            elif op == OP_MESSAGE:
                counts[_U16.unpack_from(inner, 0)[0]] += 1
        if chunk.start_time == 0:
            self.zero_chunks.add(offset)
        self.chunk_messages[offset] = counts.total()
        self.counts.update(counts)
        self._chunk_counts, self._chunk_indexed, self._chunk_offset = counts, Counter(), offset

    def end_chunk(self) -> None:
        """Compare the latest chunk's counts with its message indexes, if it has any."""
        counts, self._chunk_counts = self._chunk_counts, None
        if counts is None or not self._chunk_indexed:
            return
        self.indexed_chunks += 1
        for cid in sorted(set(counts) | set(self._chunk_indexed)):
            if counts[cid] != self._chunk_indexed[cid]:
                raise _CorruptError(
                    self._chunk_offset,
                    f"chunk holds {counts[cid]} message(s) of channel {cid}, its message index "
                    f"lists {self._chunk_indexed[cid]}",
                )

    def summary_record(self, offset: int, op: int, body: bytes) -> None:
        if op == OP_CHANNEL:
            self.channel(body)
        elif op == OP_STATISTICS:
            total, _schemas, _channels, _att, _meta, chunks = struct.unpack_from("<QHIIII", body, 0)
            (n,) = _U32.unpack_from(body, 42)
            pairs = struct.iter_unpack("<HQ", body[46 : 46 + n])
            self.statistics = (total, chunks, dict(pairs))
        elif op == OP_CHUNK_INDEX:
            start, _end, chunk_at = struct.unpack_from("<QQQ", body, 0)
            if start == 0:  # rosbags selects chunks by their index entry
                self.zero_chunks.add(chunk_at)

    def check_statistics(self) -> None:
        if self.statistics is None:
            return
        total, chunks, per_channel = self.statistics
        if total != self.counts.total():
            raise _CorruptError(
                None, f"statistics count {total} messages, the file holds {self.total()}"
            )
        if chunks != self.chunks:
            raise _CorruptError(
                None, f"statistics count {chunks} chunks, the file holds {self.chunks}"
            )
        for cid in sorted(set(per_channel) | set(self.counts)):
            if per_channel.get(cid, 0) != self.counts[cid]:
                raise _CorruptError(
                    None,
                    f"statistics count {per_channel.get(cid, 0)} message(s) on {self.name(cid)!r}, "
                    f"the file holds {self.counts[cid]}",
                )

    def name(self, cid: int) -> str:
        return self.topics.get(cid, f"channel {cid}")

    def total(self) -> int:
        return self.counts.total()

    def zero_chunk_messages(self) -> int:
        return sum(self.chunk_messages.get(at, 0) for at in self.zero_chunks)


def scan_mcap(path: str | Path) -> StorageScan:
    """Check every CRC and count of the mcap file at ``path``; its messages per topic."""
    path = Path(path)
    try:
        with path.open("rb") as f:
            return _scan_mcap(f, path.stat().st_size)
    except _CorruptError as err:
        raise WEBagsError(f"mcap file {str(path)!r} is corrupt: {err}") from err
    except (struct.error, UnicodeDecodeError) as err:
        raise WEBagsError(f"mcap file {str(path)!r} is corrupt: {err}") from err
    except OSError as err:
        raise WEBagsError(f"cannot read {str(path)!r}: {err.strerror}") from err


def _scan_mcap(f: BinaryIO, size: int) -> StorageScan:
    scan = _McapScan()
    crc = _open_mcap(f)
    offset, op, head, body = _read_record(f, size)
    if op != OP_HEADER:
        raise _CorruptError(offset, f"first record is 0x{op:02x}, not a header")
    while op != OP_DATA_END:
        if op == OP_FOOTER:
            raise _CorruptError(offset, "footer before the data end record")
        crc = zlib.crc32(body, zlib.crc32(head, crc))
        scan.data_record(offset, op, body)
        offset, op, head, body = _read_record(f, size)
    scan.end_chunk()
    (data_crc,) = _U32.unpack_from(body, 0)
    if data_crc and data_crc != crc:
        raise _CorruptError(offset, f"data section CRC is 0x{crc:08x}, recorded 0x{data_crc:08x}")
    summary_at, summary_crc = f.tell(), 0
    offset, op, head, body = _read_record(f, size)
    while op != OP_FOOTER:
        summary_crc = zlib.crc32(body, zlib.crc32(head, summary_crc))
        scan.summary_record(offset, op, body)
        offset, op, head, body = _read_record(f, size)
    summary_start, _offsets, recorded = struct.unpack("<QQI", body)
    if summary_start not in (0, summary_at):
        raise _CorruptError(
            offset, f"footer puts the summary at byte {summary_start}, not {summary_at}"
        )
    summary_crc = zlib.crc32(body[:_FOOTER_CRC_AT], zlib.crc32(head, summary_crc))
    if recorded and recorded != summary_crc:
        raise _CorruptError(
            offset, f"summary CRC is 0x{summary_crc:08x}, recorded 0x{recorded:08x}"
        )
    if f.read() != MAGIC:
        raise _CorruptError(offset, "no closing magic after the footer")
    scan.check_statistics()
    undefined = sorted(cid for cid in scan.counts if cid not in scan.topics)
    if undefined:
        raise _CorruptError(None, f"messages on undefined channel id(s) {undefined}")

    verified, unverified = [], []
    if scan.chunks:
        if scan.chunk_crcs == scan.chunks:
            verified.append(f"{scan.chunks} chunk CRC(s)")
        else:
            missing = scan.chunks - scan.chunk_crcs
            unverified.append(f"{missing} of {scan.chunks} chunk(s) carry no CRC")
            if scan.chunk_crcs:
                verified.append(f"{scan.chunk_crcs} chunk CRC(s)")
    (verified if data_crc else unverified).append("data section CRC" + ("" if data_crc else " (0)"))
    (verified if recorded else unverified).append("summary CRC" + ("" if recorded else " (0)"))
    if scan.statistics is not None:
        verified.append("counts of the statistics record")
    else:
        unverified.append("no statistics record")
    if scan.indexed_chunks:
        verified.append("counts of the message indexes")
    counts: Counter[str] = Counter()
    for cid, n in scan.counts.items():
        counts[scan.topics[cid]] += n
    for topic in scan.topics.values():
        counts.setdefault(topic, 0)
    return StorageScan(dict(counts), tuple(verified), tuple(unverified), scan.zero_chunk_messages())


# ---------------------------------------------------------------------- sealing


def seal_mcap(path: str | Path) -> None:
    """Write the chunk, data section and summary CRCs into the mcap file at ``path`` in place.

    For the uncompressed files rosbags writes (all CRCs 0); each record is read once, one at a
    time, so memory stays at one chunk (rosbags closes a chunk at 1 MiB).
    """
    path = Path(path)
    size = path.stat().st_size
    try:
        with path.open("r+b") as f:
            crc = _open_mcap(f)
            offset, op, head, body = _read_record(f, size)
            while op != OP_DATA_END:
                if op == OP_FOOTER:
                    raise _CorruptError(offset, "footer before the data end record")
                if op == OP_CHUNK:
                    chunk_crc = _U32.pack(zlib.crc32(_chunk(body, offset).records))
                    body = body[:_CHUNK_CRC_AT] + chunk_crc + body[_CHUNK_CRC_AT + 4 :]
                    _patch(f, offset + _HEAD.size + _CHUNK_CRC_AT, chunk_crc)
                crc = zlib.crc32(body, zlib.crc32(head, crc))
                offset, op, head, body = _read_record(f, size)
            _patch(f, offset + _HEAD.size, _U32.pack(crc))
            summary_crc = 0
            offset, op, head, body = _read_record(f, size)
            while op != OP_FOOTER:
                summary_crc = zlib.crc32(body, zlib.crc32(head, summary_crc))
                offset, op, head, body = _read_record(f, size)
            if _U64.unpack_from(body, 0)[0] == 0:
                summary_crc = 0  # no summary section: the CRC covers the footer alone
            summary_crc = zlib.crc32(body[:_FOOTER_CRC_AT], zlib.crc32(head, summary_crc))
            _patch(f, offset + _HEAD.size + _FOOTER_CRC_AT, _U32.pack(summary_crc))
    except _CorruptError as err:
        raise WEBagsError(f"cannot seal mcap file {str(path)!r}: {err}") from err


def _patch(f: BinaryIO, at: int, data: bytes) -> None:
    back = f.tell()
    f.seek(at)
    f.write(data)
    f.seek(back)


# ---------------------------------------------------------------------- sqlite3


def scan_sqlite3(path: str | Path) -> StorageScan:
    """Messages per topic of the sqlite3 file at ``path``, after SQLite's ``quick_check``."""
    path = Path(path)
    try:
        con = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
        try:
            check = [row[0] for row in con.execute("PRAGMA quick_check")]
            rows = con.execute(
                "SELECT topics.name, COUNT(messages.id) FROM topics "
                "LEFT JOIN messages ON messages.topic_id = topics.id GROUP BY topics.id"
            ).fetchall()
            (orphans,) = con.execute(
                "SELECT COUNT(*) FROM messages WHERE topic_id NOT IN (SELECT id FROM topics)"
            ).fetchone()
        finally:
            con.close()
    except sqlite3.Error as err:
        raise WEBagsError(f"sqlite3 file {str(path)!r} is unreadable: {err}") from err
    if check != ["ok"]:
        raise WEBagsError(f"sqlite3 file {str(path)!r} is corrupt: {'; '.join(check[:3])}")
    if orphans:
        raise WEBagsError(f"sqlite3 file {str(path)!r} has {orphans} message(s) of no topic")
    counts: Counter[str] = Counter()
    for name, n in rows:
        counts[name] += n
    return StorageScan(
        dict(counts),
        ("SQLite quick_check",),
        ("message contents (sqlite3 bags carry no checksums)",),
    )
