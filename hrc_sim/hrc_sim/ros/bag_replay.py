"""bag_replay: publish the topics of a ROS 2 bag (MCAP or sqlite3) at the recorded rate.

Messages are published as the recorded CDR bytes (no Python conversion); with ``restamp`` the
header stamp of stamped messages is set to the publish time, so downstream age checks see a
live camera. Loops if asked; otherwise exits when the bag is done.

A looping replay keeps the decoded messages of the first pass in memory (up to
``cache_mb``), so later passes cost no decompression.

Messages go out from a thread of this node that sleeps until the next message is due (rclpy
publishers are thread-safe), not from an executor timer. The timer used to be re-armed from its
own callback (new period + ``reset()``) for each message; on the events executor that pattern
ended in a flood of timer events: gdb on a stalled perception process (grouped launch, bag
looping, other jobs loading the machine) showed the executor calling ``_tick`` back to back,
each finding its message not yet due and re-arming, while the process grew ~2.5 MB/s (the
event queue) and the perception subscription in the same process was never served again (no
model, no warning). A thread has no executor events to pile up.
"""

from __future__ import annotations

import importlib
import sys
import threading
from collections import deque
from collections.abc import Iterator
from typing import Any

import numpy as np
from hrc_ros.errors import ParameterError
from hrc_ros.params import Param, declare_params, in_range, positive, string_list
from hrc_ros.spin import run_node
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from hrc_sim.ros.bags import BagMessage, bag_topics, has_leading_header, read_bag, restamp_cdr
from hrc_sim.ros.errors import BagError

PARAMS = (
    Param("bag", "", "Path of the bag directory (or its .mcap/.db3 file).", read_only=True,
          check=lambda v: None if v else "must name a bag"),
    Param("topics", [], "Topics to play (empty: all).", string_list, read_only=True),
    Param("rate", 1.0, "Playback speed factor (1 = recorded rate).", positive),
    Param("loop", False, "Start again at the end of the bag."),
    Param("restamp", True, "Set header stamps to the publish time."),
    Param("start_delay", 0.5, "Seconds to wait before the first message (discovery).",
          in_range(0.0, 60.0)),
    Param("skip_late", True, "When behind, publish only the newest due message of a topic "
          "(a live sensor drops frames; a burst of stale 5 MB clouds would only add load)."),
    Param("cache_mb", 512.0, "Keep up to this many MB of messages in memory for loops.",
          in_range(0.0, 1e5), read_only=True),
)  # fmt: skip


def message_class(msgtype: str) -> type:
    """``pkg/msg/Name`` → the generated Python class."""
    pkg, _, name = msgtype.split("/")
    try:
        return getattr(importlib.import_module(f"{pkg}.msg"), name)
    except (ImportError, AttributeError):
        raise BagError(f"message type {msgtype} is not installed") from None


class BagReplay(Node):
    """Publishes a bag's messages at their recorded spacing (scaled by ``rate``)."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("bag_replay", **node_kwargs)
        self.p = declare_params(self, PARAMS)
        topics = bag_topics(self.p["bag"])
        wanted = self.p["topics"] or sorted(topics)
        missing = sorted(set(wanted) - set(topics))
        if missing:
            raise BagError(f"{self.p['bag']}: topics {missing} not in bag (has {sorted(topics)})")
        # Reliable, shallow: matches both sensor-data (best effort) and reliable subscribers.
        qos = QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE)
        self._pubs = {
            t: self.create_publisher(message_class(topics[t][0]), t, qos) for t in wanted
        }
        self._stamped = {t: has_leading_header(topics[t][0]) for t in wanted}
        self.topics = wanted
        self.done = False
        self.failed: str | None = None  # why the replay stopped early (run_node exits 1)
        self.published = self.skipped = 0
        self.passes = 0
        self._it: Iterator[BagMessage] | None = None
        self._next: BagMessage | None = None
        self._t0_bag = 0
        self._t0_wall = self.get_clock().now().nanoseconds + int(self.p["start_delay"] * 1e9)
        self._cache: list[BagMessage] | None = []  # first pass, None once over cache_mb
        self._cache_bytes = 0
        self._in_pass = 0
        # publish time − due time of the last 100 000 messages (bounded: a soak runs for hours)
        self.lateness_ns: deque[int] = deque(maxlen=100_000)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="bag_replay", daemon=True)
        # start_delay counts from the first spin (as the old timer did), not from construction:
        # nodes built after this one in the same process get their time to discover.
        self._starter = self.create_timer(0.001, self._start)
        self.get_logger().info(f"replaying {self.p['bag']}: {', '.join(wanted)}")

    @property
    def pass_start_ns(self) -> int:
        """Wall time (ns) at which the current pass's first message was due.

        A message at bag time t is due at ``pass_start_ns + (t − first t) / rate``.
        """
        return self._t0_wall

    def close(self) -> dict[str, float]:
        """Stop the replay thread; log and return how late messages went out (publish − due, s)."""
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        late = np.asarray(self.lateness_ns, float) * 1e-9
        out = {"published": float(self.published), "skipped": float(self.skipped),
               "passes": float(self.passes),
               "late_median_s": float(np.median(late)) if late.size else float("nan"),
               "late_p99_s": float(np.percentile(late, 99)) if late.size else float("nan")}  # fmt: skip
        self.get_logger().info(
            f"published {self.published} in {self.passes} passes ({self.skipped} skipped late), "
            f"lateness median "
            f"{out['late_median_s'] * 1e3:.2f} ms, p99 {out['late_p99_s'] * 1e3:.2f} ms"
        )
        return out

    def _start_pass(self, now_ns: int) -> None:
        if self.passes >= 1 and self._cache:
            self._it = iter(self._cache)
        else:
            self._it = self._read()
        self._next = next(self._it, None)
        self._in_pass = 0
        if self._next is None:
            raise BagError(f"{self.p['bag']} has no messages on {self.topics}")
        self._t0_bag, self._t0_wall = self._next.t_ns, now_ns
        self.passes += 1

    def _read(self) -> Iterator[BagMessage]:
        limit = self.p["cache_mb"] * 1e6 if self.get_parameter("loop").value else 0.0
        for m in read_bag(self.p["bag"], self.topics):
            if self._cache is not None:
                self._cache_bytes += len(m.data)
                if self._cache_bytes <= limit:
                    self._cache.append(m)
                else:
                    self._cache = None
            yield m

    def _start(self) -> None:
        self._starter.cancel()
        if self._thread.is_alive() or self._stop.is_set():
            return
        self._t0_wall = self.get_clock().now().nanoseconds + int(self.p["start_delay"] * 1e9)
        self._thread.start()

    def _run(self) -> None:
        """The replay thread: publish what is due, sleep until the next message, repeat."""
        try:
            while not self._stop.is_set():
                wait_ns = self._play(self.get_clock().now().nanoseconds)
                if wait_ns is None:
                    break
                self._stop.wait(wait_ns * 1e-9)
        except BagError as exc:  # e.g. a corrupt chunk mid-file: exit 1 with this one line
            self.failed = str(exc)
        except Exception as exc:
            if self.context.ok():
                self.failed = f"replay thread: {type(exc).__name__}: {exc}"
        finally:
            self.done = True

    def _play(self, now: int) -> int | None:
        """Publish every message due at ``now`` (ns); ns until the next one, None when done."""
        if now < self._t0_wall:
            return self._t0_wall - now
        if self._it is None:
            self._start_pass(now)
        rate = self.get_parameter("rate").value
        while self._next is not None:
            m = self._next
            due = self._t0_wall + int((m.t_ns - self._t0_bag) / rate)
            if due > now:
                return due - now
            nxt = next(self._it, None)
            if (self.get_parameter("skip_late").value and nxt is not None
                    and nxt.topic == m.topic
                    and self._t0_wall + int((nxt.t_ns - self._t0_bag) / rate) <= now):  # fmt: skip
                self.skipped += 1  # a newer message of this topic is due already
                self._next = nxt
                self._in_pass += 1
                continue
            self.lateness_ns.append(now - due)
            data = (
                restamp_cdr(m.data, now)
                if self.p["restamp"] and self._stamped[m.topic]
                else m.data
            )
            self._pubs[m.topic].publish(data)
            self.published += 1
            self._in_pass += 1
            self._next = nxt
            now = self.get_clock().now().nanoseconds
        if self.get_parameter("loop").value:
            # The next pass starts one mean message spacing after the last message.
            span = m.t_ns - self._t0_bag
            gap = span // max(self._in_pass - 1, 1)
            self._start_pass(self._t0_wall + int((span + gap) / rate))
            return max(self._t0_wall - now, 0)
        self.get_logger().info(f"bag done: {self.published} messages published")
        return None


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run hrc_sim bag_replay --ros-args -p bag:=...``)."""
    return run_node(BagReplay, args, fatal=(BagError, ParameterError), fatal_code=1)


if __name__ == "__main__":
    sys.exit(main())
