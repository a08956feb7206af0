"""builtin_interfaces/Time ↔ seconds, and the header stamp of a serialized message."""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time

from hrc_ros.errors import PointCloudMessageError

__all__ = ["cdr_header_stamp", "sec_to_stamp", "stamp_to_sec"]


def stamp_to_sec(stamp: Time) -> float:
    """builtin_interfaces/Time → seconds (float)."""
    return stamp.sec + stamp.nanosec * 1e-9


def sec_to_stamp(t: float) -> Time:
    """Seconds (float, ≥ 0) → builtin_interfaces/Time, nanoseconds rounded."""
    if not math.isfinite(t) or t < 0:
        raise ValueError(f"a ROS stamp needs finite t >= 0 s, got {t}")
    sec = math.floor(t)
    ns = round((t - sec) * 1e9)  # split first: t * 1e9 would lose ~100 ns at epoch times
    if ns >= 1_000_000_000:
        sec, ns = sec + 1, ns - 1_000_000_000
    return Time(sec=sec, nanosec=ns)


def cdr_header_stamp(data: bytes | memoryview) -> float:
    """Header stamp (s) of a CDR-serialized message whose first field is a std_msgs/Header.

    XCDR1: a 4-byte encapsulation header (byte 1: 0x01 little endian, 0x00 big), then the
    stamp as int32 sec, uint32 nanosec at bytes 4..12 — read without deserializing.

    Raises:
        PointCloudMessageError: too short or not CDR.
    """
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        raise PointCloudMessageError(f"not a CDR message ({len(data)} bytes)")
    order = "little" if data[1] == 1 else "big"
    sec = int.from_bytes(data[4:8], order, signed=True)
    return sec + int.from_bytes(data[8:12], order) * 1e-9
