"""A node that blocks its executor after ``after_s`` (a stand-in for the issue-13 stall).

Launched by test_ros_respawn.py in the perception process: once it blocks, no other callback
of that process runs (the camera subscription is never served), as in the stalled soaks.
Only the first process instance stalls (a marker file), so the restarted one runs normally.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from hrc_ros.spin import run_node
from rclpy.node import Node


class StallNode(Node):
    """Blocks the executor (sleeps in a callback) ``after_s`` after start, once per marker."""

    def __init__(self, **kw: Any) -> None:
        super().__init__("stall_node", **kw)
        self.after_s = self.declare_parameter("after_s", 3.0).value
        self.marker = Path(self.declare_parameter("marker", "").value)
        self.create_timer(self.after_s, self._block)

    def _block(self) -> None:
        if self.marker.exists():
            return
        self.marker.write_text(f"{time.time()}\n")
        while True:  # the executor never gets this thread back
            time.sleep(0.05)


def main(args: list[str] | None = None) -> int:
    return run_node(StallNode, args)


if __name__ == "__main__":
    sys.exit(main())
