"""rosbag2 bags without ROS: reading (mcap, sqlite3), atomic mcap writing, Jazzy messages.

Messages are the Jazzy definitions of the rosbags typestore (:data:`TYPESTORE`), so the bags this
module writes carry correct Jazzy types and are playable by ``ros2 bag play``. The functions
``time_msg``, ``header_msg``, ``twist_msg``, ``twist_stamped_msg``, ``float64_msg``, ``debug_msg``
and ``diagnostics_msg`` are :class:`we_filter.messages.MessageBuilder`'s for this typestore (the
node builds the same messages from rclpy's classes); reading goes the other way with the readers
of :mod:`we_filter.messages`.

Reuse (e.g. for recorded evaluation episodes)::

    topic = f"{DEFAULT_NAMESPACE}/{FILTERED_TWIST}"  # we_common.interfaces
    with BagWriter(out_dir, {topic: TWIST_STAMPED}) as bag:
        bag.write(topic, t_ns, twist_stamped_msg(stamped_twist))

    for rec in read_bag(in_dir, {f"{DEFAULT_NAMESPACE}/{HUMAN_TWIST}": TWIST_STAMPED}):
        plain = twist_from_twist_stamped(rec.msg)  # we_filter.messages

Which library does what, and why:

* mcap files are written and read with the ``mcap`` library (:mod:`we_bags.mcap_storage`), the
  format's own implementation: it writes the chunk, data section and summary CRCs while it writes,
  checks them when it reads, and has no trouble with log time 0;
* rosbags stays for what it does well and the ``mcap`` library does not do: the rosbag2 half of a
  bag (metadata.yaml version 9, as ``ros2 bag`` reads it: rosbags' ``Writer`` and ``Reader``), the
  sqlite3 storage, and CDR (de)serialisation with the Jazzy typestore, which needs no ROS install
  (rclpy's ``serialize_message`` would need the message packages imported and a typestore for the
  bag tools' plain data all the same).

Nothing is lost silently. :func:`read_bag` first runs :func:`verify_bag`: every storage file is
read by :mod:`we_bags.bag_integrity`, each CRC it holds is checked and each topic's message count
must equal metadata.yaml's and the file's statistics; at the end of the messages the count
delivered must equal it too. sqlite3 storage has no checksums: only its counts and SQLite's own
structure check. A topic whose type the Jazzy typestore does not know (test_msgs, a service's
event type) is counted and verified like any other and reported in
:attr:`BagIntegrity.undecoded`; :func:`read_bag` yields its messages undecoded (the CDR bytes,
``decoded=False``) rather than calling a valid bag corrupt.

Every failure (missing, corrupt or inconsistent bag, topic of the wrong type, existing or
unwritable output, full disk) raises :class:`~we_bags.errors.WEBagsError`; a
:class:`BagWriter` that fails, or is interrupted, leaves nothing behind.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections import Counter
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any

from rosbags.rosbag2 import Reader, StoragePlugin
from rosbags.typesys import Stores, get_typestore
from we_filter.messages import (
    DIAGNOSTIC_ARRAY,
    FLOAT64,
    FLOAT64_MULTI_ARRAY,
    TWIST,
    TWIST_STAMPED,
    MessageBuilder,
)

from we_bags.bag_integrity import StorageScan, scan_mcap, scan_sqlite3
from we_bags.errors import WEBagsError
from we_bags.mcap_storage import BagFileWriter, mcap_messages

__all__ = [
    "DIAGNOSTIC_ARRAY",
    "FLOAT64",
    "FLOAT64_MULTI_ARRAY",
    "TWIST",
    "TWIST_STAMPED",
    "LATEST_STAMP_NS",
    "TYPESTORE",
    "BagIntegrity",
    "BagRecord",
    "BagWriter",
    "bag_topics",
    "debug_msg",
    "diagnostics_msg",
    "float64_msg",
    "header_msg",
    "read_bag",
    "time_msg",
    "twist_msg",
    "twist_stamped_msg",
    "verify_bag",
]

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)

# builtin_interfaces/Time has int32 seconds: nothing after 2038-01-19T03:14:07Z fits in a stamp.
LATEST_STAMP_NS = (2**31 - 1) * 1_000_000_000 + 999_999_999

_BUILD = MessageBuilder.for_typestore(TYPESTORE)
time_msg = _BUILD.time
header_msg = _BUILD.header
twist_msg = _BUILD.twist
twist_stamped_msg = _BUILD.twist_stamped
float64_msg = _BUILD.float64
debug_msg = _BUILD.debug
diagnostics_msg = _BUILD.diagnostics


# ---------------------------------------------------------------------- reading


@dataclass(frozen=True, slots=True)
class BagRecord:
    """One message of a bag: its topic, type, log (receive) time in ns and deserialised message
    (``decoded``), or its CDR bytes (a type the Jazzy typestore does not know, or
    ``deserialize=False``)."""

    topic: str
    msgtype: str
    log_time_ns: int
    msg: Any
    decoded: bool = True


def _open_reader(path: Path, *, storage: bool = True) -> Reader:
    """rosbags' reader of the bag at ``path``: its metadata.yaml always, and (``storage``) its
    storage files opened (sqlite3 bags; mcap files are the ``mcap`` library's)."""
    if not path.exists():
        raise WEBagsError(f"input bag {str(path)!r} does not exist")
    try:
        reader = Reader(path)
        if storage:
            reader.open()
    except Exception as err:  # rosbags raises several types for unreadable storage
        raise WEBagsError(f"cannot open bag {str(path)!r}: {err}") from err
    return reader


def _is_mcap(reader: Reader) -> bool:
    storage = str(reader.metadata["storage_identifier"])
    return storage == "mcap" and reader.compression_mode != "file"


def _metadata_counts(reader: Reader) -> Counter[str]:
    counts: Counter[str] = Counter()
    for conn in reader.connections:
        counts[conn.topic] += conn.msgcount
    return counts


@dataclass(frozen=True, slots=True)
class BagIntegrity:
    """What :func:`verify_bag` checked in a bag: its storage, the messages of each topic (counted
    in the storage files), the checks made and those the storage gives no means for, and the
    topics (to their types) whose type the Jazzy typestore does not know: counted, not decoded."""

    storage: str
    message_counts: dict[str, int]
    verified: tuple[str, ...]
    unverified: tuple[str, ...]
    undecoded: dict[str, str] = field(default_factory=dict)


def verify_bag(path: str | os.PathLike[str]) -> BagIntegrity:
    """Check the bag's storage files against their own checksums and metadata.yaml's counts.

    A topic whose count in the files differs from metadata.yaml's, a bad CRC, a broken structure
    or a count that differs from the file's statistics raise naming the topic and both counts, or
    the file and byte.
    """
    path = Path(path)
    reader = _open_reader(path, storage=False)
    storage = str(reader.metadata["storage_identifier"])
    expected = _metadata_counts(reader)
    files = list(reader.paths)
    undecoded = _undecoded({c.topic: c.msgtype for c in reader.connections})
    checked = f"message counts of {len(expected)} topic(s) against metadata.yaml"
    if reader.compression_mode == "file":
        # Each file is compressed whole; only the count of what rosbags reads is compared.
        unverified = ("storage files (compressed whole)",)
        return BagIntegrity(storage, dict(expected), (), unverified, undecoded)
    scanner = scan_mcap if storage == "mcap" else scan_sqlite3
    scans: list[tuple[str, StorageScan]] = [(f.name, scanner(f)) for f in files]
    counts: Counter[str] = Counter()
    for _name, scan in scans:
        counts.update(scan.counts)
    for topic in sorted(set(expected) | set(counts)):
        if expected[topic] != counts[topic]:
            raise WEBagsError(
                f"bag {str(path)!r}: metadata.yaml counts {expected[topic]} message(s) on "
                f"{topic!r}, the {storage} storage holds {counts[topic]}"
            )
    prefix = (lambda name: f"{name}: ") if len(scans) > 1 else (lambda name: "")
    verified = [checked] + [prefix(n) + v for n, scan in scans for v in scan.verified]
    unverified = [prefix(n) + u for n, scan in scans for u in scan.unverified]
    return BagIntegrity(storage, dict(counts), tuple(verified), tuple(unverified), undecoded)


def _undecoded(types: Mapping[str, str]) -> dict[str, str]:
    return {topic: t for topic, t in sorted(types.items()) if t not in TYPESTORE.types}


def bag_topics(path: str | os.PathLike[str]) -> dict[str, str]:
    """Topic name to message type of the bag at ``path`` (from its metadata.yaml)."""
    reader = _open_reader(Path(path), storage=False)
    return {c.topic: c.msgtype for c in reader.connections}


def read_bag(
    path: str | os.PathLike[str],
    topics: Mapping[str, str | tuple[str, ...]],
    *,
    required: Sequence[str] = (),
    deserialize: bool = True,
    verify: bool = True,
) -> Iterator[BagRecord]:
    """The messages of ``topics`` (name to accepted type or types) in recorded order.

    First :func:`verify_bag` (unless ``verify`` is false: the caller ran it). A topic in
    ``required`` that is absent, or any listed topic recorded with another type, raises before the
    first message; a corrupt message raises when it is reached, and a topic of which another
    number of messages was read than metadata.yaml counts raises after the last one. With
    ``deserialize=False`` each record's ``msg`` is the stored CDR bytes (a player republishes them);
    so is that of a type the Jazzy typestore does not know (``decoded`` false).
    """
    path = Path(path)
    if verify:
        verify_bag(path)
    reader = _open_reader(path, storage=False)
    if not _is_mcap(reader):
        reader = _open_reader(path)
    try:
        expected = _metadata_counts(reader)
        present = {c.topic: c.msgtype for c in reader.connections}
        missing = [t for t in required if t not in present]
        if missing:
            raise WEBagsError(
                f"bag {str(path)!r} lacks topic(s) {', '.join(missing)}; it has: "
                + (", ".join(f"{t} [{m}]" for t, m in sorted(present.items())) or "no topics")
            )
        for topic, msgtype in present.items():
            accepted = topics.get(topic)
            if accepted is None:
                continue
            allowed = (accepted,) if isinstance(accepted, str) else tuple(accepted)
            if msgtype not in allowed:
                raise WEBagsError(
                    f"topic {topic!r} in bag {str(path)!r} has type {msgtype}, expected "
                    f"{' or '.join(allowed)}"
                )
        wanted = {c.topic: c.msgtype for c in reader.connections if c.topic in topics}
        if not wanted:
            return
        if _is_mcap(reader):
            stream: Iterator[tuple[str, int, Any]] = mcap_messages(reader.paths, list(wanted))
        else:
            conns = [c for c in reader.connections if c.topic in wanted]
            stream = ((c.topic, t, raw) for c, t, raw in reader.messages(connections=conns))
        decode = {t: deserialize and m in TYPESTORE.types for t, m in wanted.items()}
        delivered: Counter[str] = Counter()
        while True:
            try:
                item = next(stream, None)
                if item is None:
                    _check_delivered(path, set(wanted), expected, delivered)
                    return
                topic, log_time, raw = item
                msgtype = wanted[topic]
                msg = TYPESTORE.deserialize_cdr(raw, msgtype) if decode[topic] else bytes(raw)
            except WEBagsError:
                raise
            except Exception as err:  # corrupt chunk or message: mcap/rosbags/struct/zstd errors
                raise WEBagsError(f"bag {str(path)!r} is corrupt: {err}") from err
            delivered[topic] += 1
            yield BagRecord(topic, msgtype, int(log_time), msg, decode[topic] or not deserialize)
    finally:
        if reader.storage is not None:
            reader.close()


def _check_delivered(
    path: Path, topics: set[str], expected: Counter[str], delivered: Counter[str]
) -> None:
    for topic in sorted(topics):
        if delivered[topic] != expected[topic]:
            raise WEBagsError(
                f"bag {str(path)!r}: read {delivered[topic]} message(s) on {topic!r}, "
                f"metadata.yaml counts {expected[topic]}"
            )


# ---------------------------------------------------------------------- writing


class BagWriter:
    """A rosbag2 (version 9) writer that creates ``path`` only when it closes successfully.

    The bag is written into a temporary directory beside ``path`` and renamed into place on a
    clean exit from the ``with`` block; on an exception the temporary directory is removed and
    ``path`` never appears. ``topics`` maps topic name to Jazzy message type; ``storage`` is
    ``"mcap"`` (default, what Jazzy records) or ``"sqlite3"``.
    """

    def __init__(
        self, path: str | os.PathLike[str], topics: Mapping[str, str], *, storage: str = "mcap"
    ) -> None:
        plugins = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
        if storage not in plugins:
            raise WEBagsError(f"storage {storage!r} is not one of {', '.join(plugins)}")
        self._plugin = plugins[storage]
        self.path = Path(path)
        self._topics = dict(topics)
        unknown = [t for t in self._topics.values() if t not in TYPESTORE.types]
        if unknown:
            raise WEBagsError(f"message type(s) {', '.join(unknown)} are not Jazzy types")
        self._tmpdir: Path | None = None
        self._writer: BagFileWriter | None = None
        self._connections: dict[str, Any] = {}
        self.counts: dict[str, int] = dict.fromkeys(self._topics, 0)

    def __enter__(self) -> BagWriter:
        if self.path.exists():
            raise WEBagsError(f"output bag {str(self.path)!r} exists already; not overwriting")
        parent = self.path.parent
        if not parent.is_dir():
            raise WEBagsError(f"directory {str(parent)!r} of the output bag does not exist")
        try:
            self._tmpdir = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", dir=parent))
        except OSError as err:  # not writable, /proc, read-only file system, full disk
            raise WEBagsError(
                f"cannot create output bag {str(self.path)!r} in {str(parent)!r}: "
                f"{err.strerror or err}"
            ) from err
        try:
            self._writer = BagFileWriter(
                self._tmpdir / self.path.name, version=9, storage_plugin=self._plugin
            )
            self._writer.open()
            for topic, msgtype in self._topics.items():
                self._connect(topic, msgtype)
        except Exception as err:
            self._discard()
            if isinstance(err, WEBagsError):
                raise
            raise WEBagsError(f"cannot create output bag {str(self.path)!r}: {err}") from err
        return self

    def _connect(self, topic: str, msgtype: str) -> None:
        assert self._writer is not None
        self._connections[topic] = self._writer.add_connection(topic, msgtype, typestore=TYPESTORE)

    def add_topic(self, topic: str, msgtype: str) -> None:
        """Declare one more topic, also inside the ``with`` block (a recorder discovers topics
        while it runs); an unknown type or a topic declared already raises."""
        if msgtype not in TYPESTORE.types:
            raise WEBagsError(f"message type {msgtype} of topic {topic!r} is not a Jazzy type")
        if topic in self._topics:
            raise WEBagsError(f"topic {topic!r} is declared already ({self._topics[topic]})")
        if self._writer is not None:
            self._connect(topic, msgtype)
        self._topics[topic] = msgtype
        self.counts[topic] = 0

    def write(self, topic: str, log_time_ns: int, msg: Any) -> None:
        """Serialise ``msg`` (a typestore message) onto ``topic`` at ``log_time_ns``."""
        msgtype = self._topics.get(topic)
        try:
            data = TYPESTORE.serialize_cdr(msg, msgtype) if msgtype is not None else b""
        except Exception as err:  # struct.error for a stamp past 2038, others for a bad field
            raise WEBagsError(
                f"cannot serialise a {msgtype} for {topic!r} at log time {log_time_ns}: {err}"
            ) from err
        self.write_raw(topic, log_time_ns, data)

    def write_raw(self, topic: str, log_time_ns: int, data: bytes) -> None:
        """Write ``data`` (CDR bytes of the topic's type, as received) onto ``topic``."""
        if self._writer is None:
            raise WEBagsError("BagWriter.write outside its with block")
        conn = self._connections.get(topic)
        if conn is None:
            declared = ", ".join(self._topics)
            raise WEBagsError(f"topic {topic!r} was not declared (declared: {declared})")
        if int(log_time_ns) < 0:
            raise WEBagsError(f"log time must not be negative (ns), got {log_time_ns}")
        try:
            self._writer.write(conn, int(log_time_ns), data)
        except Exception as err:  # OSError (a full disk) from mcap, sqlite3.Error from sqlite3
            raise WEBagsError(
                f"cannot write output bag {str(self.path)!r}: {_reason(err)}"
            ) from err
        self.counts[topic] += 1

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is not None:
            self._discard()
            return
        assert self._writer is not None
        assert self._tmpdir is not None
        try:
            self._writer.close()
            self._writer = None
            os.rename(self._tmpdir / self.path.name, self.path)
        except Exception as err:
            self._discard()
            raise WEBagsError(
                f"cannot finish output bag {str(self.path)!r}: {_reason(err)}"
            ) from err
        self._tmpdir.rmdir()
        self._tmpdir = None

    def _discard(self) -> None:
        """Remove the temporary directory (also on KeyboardInterrupt or a signal's exception)."""
        writer, self._writer = self._writer, None
        if writer is not None and writer.storage is not None:
            # Already failing: the partial bag is deleted below anyway.
            with contextlib.suppress(Exception):
                writer.close()
            # A close that failed half-way (a full disk) leaves rosbags' file open: an open file
            # keeps its space allocated and its file system busy (no umount) until collected.
            for handle in (
                getattr(writer.storage, "bio", None),
                getattr(writer.storage, "conn", None),
            ):
                with contextlib.suppress(Exception):
                    if handle is not None:
                        handle.close()
        if self._tmpdir is not None:
            shutil.rmtree(self._tmpdir, ignore_errors=True)
            self._tmpdir = None


def _reason(err: BaseException) -> str:
    return err.strerror if isinstance(err, OSError) and err.strerror else str(err)
