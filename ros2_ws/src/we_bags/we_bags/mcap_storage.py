"""rosbag2's mcap storage through the ``mcap`` library: a storage writer for rosbags' ``Writer``
and the messages of mcap files in log-time order.

:class:`McapStorageWriter` is the storage half of a rosbag2 bag: rosbags' ``Writer`` keeps the
bag half (connections, counts, metadata.yaml version 9) and hands each message to it. It writes
what ``ros2 bag record`` writes (profile ``ros2``, one ``ros2msg`` schema per type, channels with
``cdr`` encoding and their ``offered_qos_profiles``, the ``rosbag2`` metadata record) with the
``mcap`` library's writer, which computes the chunk CRCs, the data section CRC and the summary CRC
while it writes (CRCs are never filled in afterwards) and adds the statistics record and indexes.
Chunks are uncompressed (1 MiB), as rosbags wrote them, so a bag reads with rosbags 0.10.9 too.

:func:`mcap_messages` reads messages with the ``mcap`` library's seeking reader (chunk CRCs
checked for every chunk it opens), in log-time order across the files of a split bag. Log time 0
is an ordinary time here (rosbags' own mcap reader skips a chunk that starts at 0).
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Iterator, Mapping, Sequence
from importlib.metadata import version
from pathlib import Path
from types import MappingProxyType
from typing import Any, ClassVar

from mcap.reader import make_reader
from mcap.writer import CompressionType
from mcap.writer import Writer as _McapWriter
from rosbags.interfaces import MessageDefinitionFormat
from rosbags.rosbag2 import StoragePlugin, Writer

__all__ = ["BagFileWriter", "McapStorageWriter", "mcap_messages"]

CHUNK_SIZE = 2**20  # bytes; rosbags' and rosbag2's default
LIBRARY = f"we_bags (mcap {version('mcap')})"


class McapStorageWriter:
    """rosbags' storage-writer protocol (``add_msgtype``, ``add_connection``, ``write``,
    ``close``) over the ``mcap`` library's writer, CRCs on."""

    def __init__(self, path: Path, compression: Any) -> None:
        del compression  # rosbags' storage compression (zstd chunks): not offered by BagWriter
        self.path = path / f"{path.name}.mcap"
        self.bio = self.path.open("xb")
        self._writer = _McapWriter(
            self.bio,
            chunk_size=CHUNK_SIZE,
            compression=CompressionType.NONE,
            enable_crcs=True,
            enable_data_crcs=True,
        )
        self._writer.start(profile="ros2", library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._channels: dict[int, int] = {}  # rosbags connection id -> mcap channel id

    def add_msgtype(self, connection: Any) -> None:
        msgdef = connection.msgdef
        encoding = "ros2msg" if msgdef.format == MessageDefinitionFormat.MSG else "ros2idl"
        self._schemas[connection.msgtype] = self._writer.register_schema(
            connection.msgtype, encoding, msgdef.data.encode()
        )

    def add_connection(self, connection: Any, offered_qos_profiles: str) -> None:
        self._channels[connection.id] = self._writer.register_channel(
            connection.topic,
            connection.ext.serialization_format,
            self._schemas[connection.msgtype],
            {"offered_qos_profiles": offered_qos_profiles},
        )

    def write(self, connection: Any, timestamp: int, data: bytes | memoryview) -> None:
        self._writer.add_message(
            self._channels[connection.id], log_time=timestamp, data=bytes(data),
            publish_time=timestamp,
        )  # fmt: skip

    def close(self, version: int, metadata: str) -> None:
        del version  # in ``metadata`` already
        self._writer.add_metadata("rosbag2", {"serialized_metadata": metadata})
        self._writer.finish()
        self.bio.close()


class BagFileWriter(Writer):
    """rosbags' rosbag2 ``Writer`` whose mcap files the ``mcap`` library writes."""

    STORAGE_PLUGINS: ClassVar[Mapping[StoragePlugin, Any]] = MappingProxyType(
        {**Writer.STORAGE_PLUGINS, StoragePlugin.MCAP: McapStorageWriter}
    )


def _file_messages(path: Path, topics: Sequence[str]) -> Iterator[tuple[int, int, str, bytes]]:
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        for seq, (_schema, channel, message) in enumerate(
            reader.iter_messages(topics=list(topics), log_time_order=True)
        ):
            yield message.log_time, seq, channel.topic, message.data


def mcap_messages(files: Iterable[Path], topics: Sequence[str]) -> Iterator[tuple[str, int, bytes]]:
    """(topic, log time, data) of the messages on ``topics`` in ``files``, in log-time order
    (equal times: file order)."""
    streams = [_file_messages(p, topics) for p in files]
    for log_time, _seq, topic, data in heapq.merge(*streams, key=lambda m: m[0]):
        yield topic, log_time, data
