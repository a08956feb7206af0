"""bag_record: write chosen topics to a zstd-compressed MCAP bag (CDR bytes as received).

Subscriptions are raw (no deserialization). ``decimate`` keeps every n-th message of a topic
(``"topic:n"``): ``hrc demo`` records the camera cloud at 3 Hz, so Foxglove/RViz can replay it
without a 30 Hz cloud stream in the recording. A topic is subscribed once a publisher of it
appears, with its type from the graph: reliable when every publisher is reliable (so a busy
recorder loses nothing), best effort otherwise (which matches any publisher).
"""

from __future__ import annotations

import sys
from typing import Any

from hrc_ros.errors import ParameterError
from hrc_ros.params import Param, declare_params, string_list
from hrc_ros.spin import run_node
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from hrc_sim.ros.bag_replay import message_class
from hrc_sim.ros.bags import BagRecorder
from hrc_sim.ros.errors import BagError

PARAMS = (
    Param("output", "", "Bag directory to create (must not exist).", read_only=True,
          check=lambda v: None if v else "must name the output bag"),
    Param("topics", [], "Topics to record.", lambda v: string_list(v) or (None if v else "empty"),
          read_only=True),
    Param("decimate", [""], "Record only every n-th message of a topic: \"topic:n\" entries.",
          lambda v: _decimate_error(v), read_only=True),
    Param("depth", 10, "Subscription queue depth per topic.",
          lambda v: None if isinstance(v, int) and v > 0 else f"must be an int > 0, got {v!r}"),
)  # fmt: skip


def _parse_decimate(v: list[str]) -> dict[str, int]:
    out = {}
    for e in v:
        if not e:
            continue
        topic, _, n = e.rpartition(":")
        out[topic.lstrip("/")] = int(n)
    return out


def _decimate_error(v: object) -> str | None:
    try:
        ok = isinstance(v, list) and all(n >= 1 for n in _parse_decimate(v).values())
    except (TypeError, ValueError):
        ok = False
    return None if ok else f'must be "topic:n" strings with n >= 1, got {v!r}'


class Recorder(Node):
    """Subscribes raw to ``topics`` as they appear and appends every message to the bag."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("bag_record", **node_kwargs)
        self.p = declare_params(self, PARAMS)
        self.bag = BagRecorder(self.p["output"])
        self._closed = False
        self._pending = set(self.p["topics"])
        self._every = _parse_decimate(self.p["decimate"])
        self._discover()
        self.create_timer(0.2, self._discover)
        self.get_logger().info(f"recording {sorted(self._pending)} to {self.p['output']}")

    def _discover(self) -> None:
        if not self._pending:
            return
        for topic, types in self.get_topic_names_and_types():
            pubs = self.get_publishers_info_by_topic(topic) if topic in self._pending else []
            if not (pubs and types):
                continue
            reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in pubs)
            # Latched topics (/tf_static): transient local, or the one message is missed.
            latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                          for i in pubs)  # fmt: skip
            qos = QoSProfile(depth=self.p["depth"], reliability=ReliabilityPolicy.RELIABLE
                             if reliable else ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                             else DurabilityPolicy.VOLATILE)  # fmt: skip
            self.bag.add_topic(topic, types[0])
            self.create_subscription(
                message_class(types[0]), topic, self._writer(topic), qos, raw=True
            )
            self._pending.discard(topic)

    def _writer(self, topic: str):
        every = self._every.get(topic.lstrip("/"), 1)
        seen = [0]

        def write(data: bytes) -> None:
            seen[0] += 1
            if (seen[0] - 1) % every == 0:
                self.bag.write(topic, self.get_clock().now().nanoseconds, data)

        return write

    def close(self) -> dict[str, int]:
        """Finish the bag (once; later calls only count); returns the messages per topic."""
        if not self._closed:
            self._closed = True
            self.bag.close()
            print(f"bag_record: wrote {dict(self.bag.counts)}", file=sys.stderr)
        return dict(self.bag.counts)


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run hrc_sim bag_record --ros-args -p output:=... -p topics:=[...]``)."""
    return run_node(Recorder, args, fatal=(BagError, ParameterError), fatal_code=1)


if __name__ == "__main__":
    sys.exit(main())
