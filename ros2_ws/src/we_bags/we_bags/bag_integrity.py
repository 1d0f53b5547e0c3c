"""Integrity of rosbag2 storage files: every CRC an mcap file holds and every count, per file.

* :func:`scan_mcap` reads an mcap file record by record with the ``mcap`` library
  (``StreamReader(validate_crcs=True)``: the chunk CRCs and the data section CRC) and checks the
  summary CRC in the footer, then compares the messages it counted per channel with the file's
  statistics record (per channel, total, chunks). A record that does not parse, a CRC that does
  not match or a count that differs raises naming the file and the byte offset of the record.
* :func:`scan_sqlite3` counts each topic's messages and runs SQLite's ``quick_check``; an sqlite3
  bag holds no checksum of its messages.

Neither looks at what a message means: a channel of a message type that no typestore here knows
(test_msgs, a service's event type) is counted like any other, and its type is reported
(:attr:`StorageScan.types`) so that the caller can say it is not decoded. Every problem raises
:class:`~we_bags.errors.WEBagsError`.
"""

from __future__ import annotations

import sqlite3
import struct
import zlib
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

from mcap.exceptions import EndOfFile, McapError, RecordLengthLimitExceeded
from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Schema, Statistics
from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk

from we_bags.errors import WEBagsError

__all__ = ["StorageScan", "scan_mcap", "scan_sqlite3"]

# A footer record: opcode (1), length (8), summary start, summary offset start (8 each), CRC (4).
_FOOTER_RECORD = 1 + 8 + 8 + 8 + 4
_MAGIC = 8


@dataclass(frozen=True, slots=True)
class StorageScan:
    """What one storage file holds and what could be checked in it.

    ``counts`` are messages per topic, counted in the file itself; ``types`` the message type of
    each topic as the file declares it (mcap schemas; empty for sqlite3, whose types are
    metadata.yaml's); ``verified`` and ``unverified`` name the checks made and the ones the file
    gives no means for.
    """

    counts: dict[str, int]
    verified: tuple[str, ...]
    unverified: tuple[str, ...]
    types: dict[str, str] = field(default_factory=dict)


class _CorruptError(Exception):
    def __init__(self, offset: int | None, problem: str) -> None:
        super().__init__(problem if offset is None else f"at byte {offset}: {problem}")


class _McapCounts:
    """Messages per channel, counted while the records stream past (inside chunks too)."""

    def __init__(self) -> None:
        self.topics: dict[int, str] = {}
        self.types: dict[int, str] = {}
        self.schemas: dict[int, str] = {}
        self.messages: Counter[int] = Counter()
        self.chunks = self.chunk_crcs = 0
        self.data_crc = 0
        self.statistics: Statistics | None = None
        self.footer: Footer | None = None
        self.footer_at = 0
        self.summary_at: int | None = None  # where the data section ends

    def record(self, offset: int, record: object) -> None:
        if isinstance(record, Chunk):
            self.chunks += 1
            self.chunk_crcs += record.uncompressed_crc != 0
            try:
                inner = breakup_chunk(record, validate_crc=True)
            except CRCValidationError as err:
                raise _CorruptError(
                    offset, f"chunk CRC is 0x{err.actual:08x}, recorded 0x{err.expected:08x}"
                ) from err
            except Exception as err:  # zstd/lz4 errors, struct.error on a cut record
                raise _CorruptError(offset, f"chunk does not decode: {err}") from err
            for item in inner:
                self.record(offset, item)
        elif isinstance(record, Schema):
            self.schemas[record.id] = record.name
        elif isinstance(record, Channel):
            self.topics.setdefault(record.id, record.topic)
            self.types.setdefault(record.id, self.schemas.get(record.schema_id, ""))
        elif isinstance(record, Message):
            self.messages[record.channel_id] += 1
        elif isinstance(record, DataEnd):
            self.data_crc = record.data_section_crc
        elif isinstance(record, Statistics):
            self.statistics = record
        elif isinstance(record, Footer):
            self.footer, self.footer_at = record, offset

    def check_statistics(self) -> None:
        stats = self.statistics
        if stats is None:
            return
        if stats.message_count != self.messages.total():
            raise _CorruptError(
                None,
                f"the statistics record counts {stats.message_count} message(s), the file "
                f"holds {self.messages.total()}",
            )
        if stats.chunk_count != self.chunks:
            raise _CorruptError(
                None,
                f"the statistics record counts {stats.chunk_count} chunk(s), the file holds "
                f"{self.chunks}",
            )
        per_channel = dict(stats.channel_message_counts)
        for cid in sorted(set(per_channel) | set(self.messages)):
            if per_channel.get(cid, 0) != self.messages[cid]:
                raise _CorruptError(
                    None,
                    f"the statistics record counts {per_channel.get(cid, 0)} message(s) on "
                    f"{self.topics.get(cid, f'channel {cid}')!r}, the file holds "
                    f"{self.messages[cid]}",
                )


class _Capped:
    """A file whose ``read`` never asks for more than the file holds: a damaged length field
    (of a record or inside one) ends in a short read, not in a huge allocation."""

    def __init__(self, f: BinaryIO, size: int) -> None:
        self._f, self._size = f, size

    def read(self, n: int = -1) -> bytes:
        left = self._size - self._f.tell()
        return self._f.read(left if n < 0 else max(0, min(n, left)))


def _stream(path: Path, counts: _McapCounts) -> None:
    with path.open("rb") as f:
        size = path.stat().st_size
        reader = StreamReader(
            _Capped(f, size), emit_chunks=True, validate_crcs=True, record_size_limit=size
        )
        records = reader.records
        offset = 0
        while True:
            try:
                record = next(records, None)
            except CRCValidationError as err:  # the data section's (chunks: in record())
                raise _CorruptError(
                    offset,
                    f"data section CRC is 0x{err.actual:08x}, recorded 0x{err.expected:08x}",
                ) from err
            except EndOfFile as err:
                raise _CorruptError(offset, "the file ends inside a record") from err
            except RecordLengthLimitExceeded as err:
                raise _CorruptError(
                    offset, f"{err} (the file's size): it runs past the end"
                ) from err
            except McapError as err:  # the magic
                raise _CorruptError(offset, str(err)) from err
            except (struct.error, UnicodeDecodeError, ValueError, EOFError) as err:
                raise _CorruptError(offset, f"a record does not parse: {err}") from err
            if record is None:
                return
            counts.record(offset if offset else _MAGIC, record)
            offset = f.tell()
            if isinstance(record, DataEnd):
                counts.summary_at = offset


def _check_summary_crc(path: Path, counts: _McapCounts) -> bool:
    """Whether the footer carries a summary CRC (0: not computed); raises if it does not match."""
    footer = counts.footer
    assert footer is not None
    if counts.summary_at is None:
        raise _CorruptError(None, "no data end record before the footer")
    if footer.summary_start not in (0, counts.summary_at):
        raise _CorruptError(
            counts.footer_at,
            f"the footer puts the summary at byte {footer.summary_start}, not "
            f"{counts.summary_at}",
        )
    if not footer.summary_crc:
        return False
    start = footer.summary_start or counts.footer_at
    with path.open("rb") as f:
        f.seek(start)
        covered = f.read(counts.footer_at + _FOOTER_RECORD - 4 - start)
    actual = zlib.crc32(covered)
    if actual != footer.summary_crc:
        raise _CorruptError(
            counts.footer_at,
            f"summary CRC is 0x{actual:08x}, the footer records 0x{footer.summary_crc:08x}",
        )
    return True


def scan_mcap(path: str | Path) -> StorageScan:
    """Check every CRC and count of the mcap file at ``path``; its messages per topic."""
    path = Path(path)
    counts = _McapCounts()
    try:
        _stream(path, counts)
        if counts.footer is None:
            raise _CorruptError(None, "the file ends before its footer")
        summary_crc = _check_summary_crc(path, counts)
        counts.check_statistics()
        undefined = sorted(cid for cid in counts.messages if cid not in counts.topics)
        if undefined:
            raise _CorruptError(None, f"messages on undefined channel id(s) {undefined}")
    except _CorruptError as err:
        raise WEBagsError(f"mcap file {str(path)!r} is corrupt: {err}") from err
    except OSError as err:
        raise WEBagsError(f"cannot read {str(path)!r}: {err.strerror or err}") from err

    verified, unverified = [], []
    if counts.chunks:
        if counts.chunk_crcs:
            verified.append(f"{counts.chunk_crcs} chunk CRC(s)")
        if counts.chunk_crcs < counts.chunks:
            unverified.append(
                f"{counts.chunks - counts.chunk_crcs} of {counts.chunks} chunk(s) carry no CRC"
            )
    (verified if counts.data_crc else unverified).append(
        "data section CRC" + ("" if counts.data_crc else " (0)")
    )
    (verified if summary_crc else unverified).append(
        "summary CRC" + ("" if summary_crc else " (0)")
    )
    if counts.statistics is not None:
        verified.append("counts of the statistics record")
    else:
        unverified.append("no statistics record")
    per_topic: Counter[str] = Counter()
    for cid, n in counts.messages.items():
        per_topic[counts.topics[cid]] += n
    for topic in counts.topics.values():
        per_topic.setdefault(topic, 0)
    types = {counts.topics[cid]: t for cid, t in counts.types.items() if t}
    return StorageScan(dict(per_topic), tuple(verified), tuple(unverified), types)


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
