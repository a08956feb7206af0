"""ROS 2 bags without rclpy: read MCAP/sqlite3 bags and write zstd-compressed MCAP with rosbags.

Messages stay CDR-serialized bytes end to end (what rclpy publishes with ``publish(bytes)`` and
what a ``raw=True`` subscription hands over), so replay and recording never convert 5 MB clouds
through Python objects. The typestore knows ROS 2 Jazzy's standard types plus hrc_interfaces
(registered from the installed ``.msg`` files).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from rosbags.interfaces import Connection
from rosbags.rosbag2 import Reader, Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from hrc_sim.ros.errors import BagError

__all__ = [
    "BagMessage",
    "BagRecorder",
    "bag_topics",
    "has_leading_header",
    "hrc_typestore",
    "read_bag",
    "restamp_cdr",
]


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: topic, ROS type (``pkg/msg/Name``), receive time (ns), CDR bytes."""

    topic: str
    msgtype: str
    t_ns: int
    data: bytes


def _interface_msg_dir(package: str) -> Path | None:
    for prefix in [*os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep), sys.prefix]:
        d = Path(prefix) / "share" / package / "msg"
        if prefix and d.is_dir():
            return d
    return None


_TYPESTORE: Typestore | None = None


def hrc_typestore() -> Typestore:
    """Jazzy's typestore plus the hrc_interfaces messages (built once per process)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        store = get_typestore(Stores.ROS2_JAZZY)
        msg_dir = _interface_msg_dir("hrc_interfaces")
        if msg_dir is None:
            raise BagError("hrc_interfaces is not installed (no share/hrc_interfaces/msg)")
        types = {}
        for f in sorted(msg_dir.glob("*.msg")):
            types.update(get_types_from_msg(f.read_text(), f"hrc_interfaces/msg/{f.stem}"))
        store.register(types)
        _TYPESTORE = store
    return _TYPESTORE


def _open_reader(path: str | Path) -> Reader:
    p = Path(path)
    if not p.exists():
        raise BagError(f"{p}: no such bag")
    if p.is_file():  # a bare .mcap / .db3 inside its bag directory
        p = p.parent
    try:
        reader = Reader(p)
        reader.open()
    except Exception as exc:  # rosbags raises ReaderError and OSError subclasses
        raise BagError(f"{p}: cannot open bag: {exc}") from None
    return reader


def bag_topics(path: str | Path) -> dict[str, tuple[str, int]]:
    """Topics of a bag: ``{topic: (msgtype, message count)}``."""
    reader = _open_reader(path)
    try:
        out: dict[str, tuple[str, int]] = {}
        for c in reader.connections:
            _, n = out.get(c.topic, (c.msgtype, 0))
            out[c.topic] = (c.msgtype, n + c.msgcount)
        return out
    finally:
        reader.close()


def read_bag(path: str | Path, topics: Sequence[str] | None = None) -> Iterator[BagMessage]:
    """Messages of ``topics`` (all if None/empty) in receive-time order.

    Raises:
        BagError: the bag cannot be opened, or a requested topic is not in it.
    """
    reader = _open_reader(path)
    try:
        conns = list(reader.connections)
        if topics:
            have = {c.topic for c in conns}
            missing = sorted(set(topics) - have)
            if missing:
                raise BagError(f"{path}: topics {missing} not in bag (has {sorted(have)})")
            conns = [c for c in conns if c.topic in topics]
        it = reader.messages(connections=conns)
        n = 0
        while True:
            try:
                item = next(it, None)
            except Exception as exc:  # a corrupt chunk: zstd, struct, MCAP record errors
                reason = f"{type(exc).__name__}: {exc}".splitlines()[0]
                raise BagError(f"{path}: corrupt after {n} messages ({reason})") from None
            if item is None:
                break
            conn, t_ns, raw = item
            n += 1
            yield BagMessage(conn.topic, conn.msgtype, int(t_ns), bytes(raw))
    finally:
        reader.close()


def has_leading_header(msgtype: str) -> bool:
    """True when the type's first field is a ``std_msgs/msg/Header`` (stamp at CDR bytes 4..12)."""
    fields = hrc_typestore().fielddefs.get(msgtype)
    if not fields or not fields[1]:
        return False
    _, (_, name) = fields[1][0]
    return name == "std_msgs/msg/Header"


def restamp_cdr(data: bytes, t_ns: int) -> bytes:
    """Replace the header stamp of a CDR message whose first field is a Header.

    CDR (XCDR1) starts with a 4-byte encapsulation header; byte 1 is 0x01 for little endian.
    The Header's ``stamp`` (int32 sec, uint32 nanosec) follows at offsets 4 and 8, aligned,
    so the stamp is rewritten in place without deserializing a 5 MB cloud.
    """
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        raise BagError(f"not a CDR message ({len(data)} bytes, encapsulation {bytes(data[:2])!r})")
    order = "little" if data[1] == 1 else "big"
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    return b"".join(
        (data[:4], sec.to_bytes(4, order, signed=True), nsec.to_bytes(4, order), data[12:])
    )


class BagRecorder:
    """Write CDR messages to a new MCAP bag (zstd chunk compression); a context manager."""

    def __init__(self, path: str | Path, *, compress: bool = True) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"{self.path} exists already, not overwriting")
        self._store = hrc_typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        if compress:
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self._writer.open()
        self._conns: dict[str, Connection] = {}
        self.counts: dict[str, int] = {}

    def add_topic(self, topic: str, msgtype: str) -> None:
        """Register ``topic`` with its ROS type (``pkg/msg/Name``)."""
        if topic in self._conns:
            return
        if msgtype not in self._store.fielddefs:
            raise BagError(f"unknown message type {msgtype!r} for topic {topic}")
        self._conns[topic] = self._writer.add_connection(topic, msgtype, typestore=self._store)
        self.counts[topic] = 0

    def write(self, topic: str, t_ns: int, data: bytes | memoryview) -> None:
        """Append one CDR-serialized message received at ``t_ns``."""
        conn = self._conns.get(topic)
        if conn is None:
            raise BagError(f"topic {topic} was not added to {self.path}")
        self._writer.write(conn, int(t_ns), data)
        self.counts[topic] += 1

    def write_all(self, messages: Iterable[BagMessage]) -> None:
        """Append messages, registering their topics as they come."""
        for m in messages:
            self.add_topic(m.topic, m.msgtype)
            self.write(m.topic, m.t_ns, m.data)

    def close(self) -> None:
        """Finish the bag (writes metadata.yaml)."""
        self._writer.close()

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
