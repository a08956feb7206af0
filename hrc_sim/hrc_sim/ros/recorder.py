"""bag_record: write chosen topics to a zstd-compressed MCAP bag (CDR bytes as received).

Subscriptions are raw (no deserialization) and best effort, which matches reliable and
best-effort publishers alike. A topic's type is taken from the graph once it appears.
"""

from __future__ import annotations

import sys
from typing import Any

import rclpy
from hrc_perception.ros.errors import ParameterError
from hrc_perception.ros.params import Param, declare_params, string_list
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from hrc_sim.ros.bag_replay import message_class
from hrc_sim.ros.bags import BagRecorder
from hrc_sim.ros.errors import BagError

PARAMS = (
    Param("output", "", "Bag directory to create (must not exist).", read_only=True,
          check=lambda v: None if v else "must name the output bag"),
    Param("topics", [], "Topics to record.", lambda v: string_list(v) or (None if v else "empty"),
          read_only=True),
    Param("depth", 10, "Subscription queue depth per topic.",
          lambda v: None if isinstance(v, int) and v > 0 else f"must be an int > 0, got {v!r}"),
)  # fmt: skip


class Recorder(Node):
    """Subscribes raw to ``topics`` as they appear and appends every message to the bag."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("bag_record", **node_kwargs)
        self.p = declare_params(self, PARAMS)
        self.bag = BagRecorder(self.p["output"])
        self._qos = QoSProfile(depth=self.p["depth"], reliability=ReliabilityPolicy.BEST_EFFORT)
        self._pending = set(self.p["topics"])
        self._discover()
        self.create_timer(0.2, self._discover)
        self.get_logger().info(f"recording {sorted(self._pending)} to {self.p['output']}")

    def _discover(self) -> None:
        if not self._pending:
            return
        for topic, types in self.get_topic_names_and_types():
            if topic in self._pending and types:
                msgtype = types[0]
                self.bag.add_topic(topic, msgtype)
                self.create_subscription(
                    message_class(msgtype), topic, self._writer(topic), self._qos, raw=True
                )
                self._pending.discard(topic)

    def _writer(self, topic: str):
        def write(data: bytes) -> None:
            self.bag.write(topic, self.get_clock().now().nanoseconds, data)

        return write

    def close(self) -> dict[str, int]:
        """Finish the bag; returns the message count per topic."""
        self.bag.close()
        return dict(self.bag.counts)


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run hrc_sim bag_record --ros-args -p output:=... -p topics:=[...]``)."""
    rclpy.init(args=args)
    node = None
    try:
        node = Recorder()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (BagError, ParameterError) as exc:
        print(f"bag_record: {exc}", file=sys.stderr)
        return 1
    finally:
        if node is not None:
            counts = node.close()
            print(f"bag_record: wrote {counts}", file=sys.stderr)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
