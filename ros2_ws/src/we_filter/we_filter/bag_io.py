"""rosbag2 bags without ROS: reading (mcap, sqlite3), atomic mcap writing, message conversion.

Messages are the Jazzy definitions of the rosbags typestore (:data:`TYPESTORE`), so the bags this
module writes carry correct Jazzy types and are playable by ``ros2 bag play``. The conversion
functions turn the session's plain data (``we_filter.stamped``, ``we_filter.session``) into those
messages; reading goes the other way with the duck-typed readers of ``we_filter.stamped``.

Reuse (e.g. for recorded evaluation episodes)::

    with BagWriter(out_dir, {"/teleop/filtered_twist": TWIST_STAMPED}) as bag:
        bag.write("/teleop/filtered_twist", t_ns, twist_stamped_msg(stamped_twist))

    for rec in read_bag(in_dir, {"/teleop/human_twist": TWIST_STAMPED}):
        plain = twist_from_twist_stamped(rec.msg)

Every failure (missing or corrupt bag, topic of the wrong type, existing output) raises
:class:`~we_filter.errors.WEFilterError`; a :class:`BagWriter` that fails leaves nothing behind.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from we_filter.errors import WEFilterError
from we_filter.messages import MessageBuilder
from we_filter.session import DiagnosticsReport, FilterDebug
from we_filter.stamped import StampedScalar, StampedTwist

__all__ = [
    "DIAGNOSTIC_ARRAY",
    "FLOAT64",
    "FLOAT64_MULTI_ARRAY",
    "TWIST",
    "TWIST_STAMPED",
    "TYPESTORE",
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
]

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)

TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
TWIST = "geometry_msgs/msg/Twist"
FLOAT64 = "std_msgs/msg/Float64"
FLOAT64_MULTI_ARRAY = "std_msgs/msg/Float64MultiArray"
DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"

_BUILD = MessageBuilder(
    TYPESTORE.types.__getitem__,
    float_array=lambda values: np.asarray(values, dtype=np.float64),
    byte=int,
)


# ---------------------------------------------------------------------- plain data -> messages


def time_msg(stamp_ns: int) -> Any:
    """``builtin_interfaces/msg/Time`` of integer nanoseconds."""
    return _BUILD.time(stamp_ns)


def header_msg(stamp_ns: int, frame_id: str) -> Any:
    """``std_msgs/msg/Header``."""
    return _BUILD.header(stamp_ns, frame_id)


def twist_msg(twist: Sequence[float] | np.ndarray) -> Any:
    """``geometry_msgs/msg/Twist`` of ``[vx, vy, vz, wx, wy, wz]`` (m/s, rad/s)."""
    return _BUILD.twist(twist)


def twist_stamped_msg(twist: StampedTwist) -> Any:
    """``geometry_msgs/msg/TwistStamped`` of a :class:`StampedTwist`."""
    return _BUILD.twist_stamped(twist)


def float64_msg(value: float | StampedScalar) -> Any:
    """``std_msgs/msg/Float64`` (the stamp of a :class:`StampedScalar` has no place in it)."""
    return _BUILD.float64(value.value if isinstance(value, StampedScalar) else value)


def debug_msg(debug: FilterDebug) -> Any:
    """``std_msgs/msg/Float64MultiArray`` with the labelled layout of ``FilterDebug.layout``."""
    return _BUILD.debug(debug)


def diagnostics_msg(report: DiagnosticsReport, name: str, hardware_id: str = "") -> Any:
    """``diagnostic_msgs/msg/DiagnosticArray`` with one status named ``name``."""
    return _BUILD.diagnostics(report, name, hardware_id)


# ---------------------------------------------------------------------- reading


@dataclass(frozen=True, slots=True)
class BagRecord:
    """One message of a bag: its topic, type, log (receive) time in ns and deserialised message."""

    topic: str
    msgtype: str
    log_time_ns: int
    msg: Any


def _open_reader(path: Path) -> Reader:
    if not path.exists():
        raise WEFilterError(f"input bag {str(path)!r} does not exist")
    try:
        reader = Reader(path)
        reader.open()
    except Exception as err:  # rosbags raises several types for unreadable storage
        raise WEFilterError(f"cannot open bag {str(path)!r}: {err}") from err
    return reader


def bag_topics(path: str | os.PathLike[str]) -> dict[str, str]:
    """Topic name to message type of the bag at ``path``."""
    reader = _open_reader(Path(path))
    try:
        return {c.topic: c.msgtype for c in reader.connections}
    finally:
        reader.close()


def read_bag(
    path: str | os.PathLike[str],
    topics: Mapping[str, str | tuple[str, ...]],
    *,
    required: Sequence[str] = (),
) -> Iterator[BagRecord]:
    """The messages of ``topics`` (name to accepted type or types) in recorded order.

    A topic in ``required`` that is absent, or any listed topic recorded with another type, raises
    before the first message; a corrupt message raises when it is reached.
    """
    path = Path(path)
    reader = _open_reader(path)
    try:
        present = {c.topic: c.msgtype for c in reader.connections}
        missing = [t for t in required if t not in present]
        if missing:
            raise WEFilterError(
                f"bag {str(path)!r} lacks topic(s) {', '.join(missing)}; it has: "
                + (", ".join(f"{t} [{m}]" for t, m in sorted(present.items())) or "no topics")
            )
        for topic, msgtype in present.items():
            accepted = topics.get(topic)
            if accepted is None:
                continue
            allowed = (accepted,) if isinstance(accepted, str) else tuple(accepted)
            if msgtype not in allowed:
                raise WEFilterError(
                    f"topic {topic!r} in bag {str(path)!r} has type {msgtype}, expected "
                    f"{' or '.join(allowed)}"
                )
        wanted = [c for c in reader.connections if c.topic in topics]
        if not wanted:
            return
        stream = reader.messages(connections=wanted)
        while True:
            try:
                item = next(stream, None)
                if item is None:
                    return
                conn, log_time, raw = item
                msg = TYPESTORE.deserialize_cdr(raw, conn.msgtype)
            except WEFilterError:
                raise
            except Exception as err:  # corrupt chunk or message: rosbags/struct/zstd errors
                raise WEFilterError(f"bag {str(path)!r} is corrupt: {err}") from err
            yield BagRecord(conn.topic, conn.msgtype, int(log_time), msg)
    finally:
        reader.close()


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
            raise WEFilterError(f"storage {storage!r} is not one of {', '.join(plugins)}")
        self._plugin = plugins[storage]
        self.path = Path(path)
        self._topics = dict(topics)
        unknown = [t for t in self._topics.values() if t not in TYPESTORE.types]
        if unknown:
            raise WEFilterError(f"message type(s) {', '.join(unknown)} are not Jazzy types")
        self._tmpdir: Path | None = None
        self._writer: Writer | None = None
        self._connections: dict[str, Any] = {}
        self.counts: dict[str, int] = dict.fromkeys(self._topics, 0)

    def __enter__(self) -> BagWriter:
        if self.path.exists():
            raise WEFilterError(f"output bag {str(self.path)!r} exists already; not overwriting")
        parent = self.path.parent
        if not parent.is_dir():
            raise WEFilterError(f"directory {str(parent)!r} of the output bag does not exist")
        self._tmpdir = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", dir=parent))
        try:
            self._writer = Writer(
                self._tmpdir / self.path.name, version=9, storage_plugin=self._plugin
            )
            self._writer.open()
            for topic, msgtype in self._topics.items():
                self._connections[topic] = self._writer.add_connection(
                    topic, msgtype, typestore=TYPESTORE
                )
        except Exception:
            self._discard()
            raise
        return self

    def write(self, topic: str, log_time_ns: int, msg: Any) -> None:
        """Serialise ``msg`` (a typestore message) onto ``topic`` at ``log_time_ns``."""
        if self._writer is None:
            raise WEFilterError("BagWriter.write outside its with block")
        conn = self._connections.get(topic)
        if conn is None:
            declared = ", ".join(self._topics)
            raise WEFilterError(f"topic {topic!r} was not declared (declared: {declared})")
        if int(log_time_ns) <= 0:
            # rosbags' mcap reader skips every chunk whose first message has log time 0, so such
            # a bag would read back silently empty; ros2 bag record never writes one.
            raise WEFilterError(f"log time must be positive (ns), got {log_time_ns}")
        self._writer.write(conn, int(log_time_ns), TYPESTORE.serialize_cdr(msg, conn.msgtype))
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
            raise WEFilterError(f"cannot finish output bag {str(self.path)!r}: {err}") from err
        self._tmpdir.rmdir()
        self._tmpdir = None

    def _discard(self) -> None:
        writer, self._writer = self._writer, None
        if writer is not None and writer.storage is not None:
            # Already failing: the partial bag is deleted below anyway.
            with contextlib.suppress(Exception):
                writer.close()
        if self._tmpdir is not None:
            shutil.rmtree(self._tmpdir, ignore_errors=True)
            self._tmpdir = None
