"""perception_node: newest PointCloud2 → human model (planes + spheres) and its markers.

Sensor-data QoS with depth 1 keeps only the newest camera frame: while one frame is being
processed, older ones are overwritten rather than queued, so the model is never behind.
The robot's own points are not removed here (the synthetic camera does not render the arm).
"""

from __future__ import annotations

import os
import sys
import threading
import time
from typing import Any

from hrc_ros.conversions import CdrPointCloud2, human_model_to_msg, pointcloud2_from_cdr
from hrc_ros.errors import MessageError, ParameterError
from hrc_ros.params import Param, declare_params, positive
from hrc_ros.spin import run_node
from hrc_ros.stamps import cdr_header_stamp
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2
from visualization_msgs.msg import MarkerArray

from hrc_interfaces.msg import HumanModel as HumanModelMsg
from hrc_perception.background import load_background
from hrc_perception.config import PerceptionConfig, load_config
from hrc_perception.errors import PerceptionError
from hrc_perception.pipeline import Perception
from hrc_perception.ros.conversions import cloud_from_msg, human_markers
from hrc_perception.ros.watchdog import EXIT_STALLED, Verdict, WatchState, check
from hrc_perception.warmup import warm_up
from hrc_ros import topics

PARAMS = (
    Param("config", "", "Perception preset name or YAML path (empty: the generic camera-frame "
          "default, base frame camera_link; give your camera's extrinsic and workspace).",
          read_only=True),
    Param("background", "", "Background model .npz (hrc perceive --learn-background) removed "
          "from every frame; empty: none (or learned, see learn_background_frames).",
          read_only=True),
    Param("learn_background_frames", 0, "Learn the background from the first N frames (the "
          "workspace must be empty then); 0: do not learn.", read_only=True),
    Param("markers", True, "Publish MarkerArray /hrc/markers/human."),
    Param("camera_frame", "", "Drop clouds whose frame_id is not this one (the frame the "
          "config's extrinsic places; empty: not checked).", read_only=True),
    Param("warm_up", True, "Compile the kernels on a shipped frame before subscribing "
          "(hrc_perception.warmup).", read_only=True),
    Param("max_frame_age", 0.1, "Skip camera frames already older than this on arrival (s): "
          "their model would be stale; skipping them drains a backlog at once.", positive),
    Param("watchdog_timeout", 1.0, "Frames arriving but no model for this long (s): logged as "
          "an error, the camera subscription is re-created.", positive, read_only=True),
    Param("stall_timeout", 2.0, "A matched camera that was sending silent for this long (s): "
          "logged as an error (a stalled executor; see ros/watchdog.py).", positive,
          read_only=True),
    Param("stall_exit", False, "On a stall, end the process with exit code 75 so that "
          "hrc launch's respawn restarts it (graphs/demo.yaml sets it).", read_only=True),
)  # fmt: skip


class PerceptionNode(Node):
    """Wraps :class:`hrc_perception.pipeline.Perception` on the camera topic."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("perception_node", **node_kwargs)
        self.p = declare_params(self, PARAMS)
        try:
            cfg = load_config(self.p["config"]) if self.p["config"] else PerceptionConfig()
        except PerceptionError as exc:
            raise ParameterError(self.get_name(), [f"config: {exc}"]) from None
        n_learn = self.p["learn_background_frames"]
        if isinstance(n_learn, bool) or not isinstance(n_learn, int) or n_learn < 0:
            raise ParameterError(
                self.get_name(),
                [f"learn_background_frames: must be an integer >= 0, got {n_learn!r}"],
            )
        try:
            bg = load_background(self.p["background"], cfg) if self.p["background"] else None
        except PerceptionError as exc:
            raise ParameterError(self.get_name(), [f"background: {exc}"]) from None
        if bg is not None and n_learn:
            raise ParameterError(
                self.get_name(), ["give either background or learn_background_frames, not both"]
            )
        self.perception = Perception(cfg, bg, learn_background_frames=n_learn)
        self.frames = self.dropped = self.stale = 0
        # Before subscribing: a fresh clone's first frame compiled every kernel in the callback
        # (8.8 s to the first model of make demo); the disk cache makes later starts fast.
        warm = warm_up(cfg) if self.p["warm_up"] else 0.0
        # Raw: the stamp is read from the CDR bytes, and a stale 5 MB frame is never decoded.
        self.sub = self._subscribe()
        self.watch = WatchState(time.monotonic(), -float("inf"), -float("inf"), 0, 0)
        self.watchdog_errors = {v.value: 0 for v in Verdict if v is not Verdict.OK}
        self.create_timer(0.25, self._check_models)
        self._watch_stop = threading.Event()
        threading.Thread(target=self._watch_stall, name="perception_watchdog", daemon=True).start()
        self.pub_model = self.create_publisher(HumanModelMsg, topics.HUMAN_MODEL, 2)
        self.pub_markers = self.create_publisher(MarkerArray, topics.MARKERS_HUMAN, 1)
        static = (
            f"background {self.p['background']!r}" if bg is not None
            else f"background learned from the first {n_learn} frames" if n_learn
            else "no background model (static scene = workspace box + support planes)"
        )  # fmt: skip
        self.ready = True  # kernels compiled, subscribed
        self.get_logger().info(
            f"ready: perception with config {cfg.source!r}, base {cfg.base_frame}, {static} "
            f"(warm-up {warm:.2f} s)"
        )

    def _subscribe(self) -> Any:
        return self.create_subscription(
            PointCloud2, topics.CLOUD, self._on_raw, topics.CLOUD_QOS, raw=True
        )

    def _check_models(self) -> None:
        """Executor timer: frames but no models for ``watchdog_timeout``: error, re-subscribe."""
        verdict, lasted = check(self.watch._replace(publishers=0), time.monotonic(),
                                self.p["watchdog_timeout"], float("inf"))  # fmt: skip
        if verdict is Verdict.NO_MODELS:
            self.watchdog_errors[verdict.value] += 1
            self.get_logger().error(
                f"watchdog: frames arriving but no model for {lasted:.1f} s ({self.stale} stale, "
                f"{self.dropped} dropped so far): re-creating the camera subscription")  # fmt: skip
            self.destroy_subscription(self.sub)
            self.sub = self._subscribe()
            self.watch = self.watch._replace(started=time.monotonic(), last_model=-float("inf"))

    def _watch_stall(self) -> None:
        """Plain thread: a camera that was sending and is matched, but no frame callback."""
        while not self._watch_stop.wait(0.25):
            try:
                pubs = self.sub.get_publisher_count()
            except Exception:
                return
            verdict, lasted = check(self.watch._replace(publishers=pubs), time.monotonic(),
                                    self.p["watchdog_timeout"], self.p["stall_timeout"])  # fmt: skip
            if verdict is not Verdict.STALLED:
                continue
            self.watchdog_errors[verdict.value] += 1
            msg = (f"watchdog: no camera frame handled for {lasted:.1f} s though {pubs} "
                   f"publisher(s) are matched: the executor is stalled")  # fmt: skip
            if self.p["stall_exit"]:
                print(f"perception_node: {msg}; exiting with code {EXIT_STALLED} for a restart",
                      file=sys.stderr, flush=True)  # fmt: skip
                os._exit(EXIT_STALLED)
            self.get_logger().error(msg, throttle_duration_sec=5.0)

    def close(self) -> None:
        """Stop the watchdog thread."""
        self._watch_stop.set()

    def _on_raw(self, data: bytes) -> None:
        self.watch = self.watch._replace(busy_since=time.monotonic(), frames=self.watch.frames + 1)
        try:
            self._on_frame(data)
        finally:
            self.watch = self.watch._replace(last_frame=time.monotonic(), busy_since=None)

    def _on_frame(self, data: bytes) -> None:
        t0 = time.perf_counter()
        now = self.get_clock().now().nanoseconds * 1e-9
        try:
            stamp = cdr_header_stamp(data)
        except MessageError as exc:
            self.dropped += 1
            self.get_logger().warning(f"dropped frame: {exc}", throttle_duration_sec=1.0)
            return
        if now - stamp > self.get_parameter("max_frame_age").value:
            self.stale += 1
            self.get_logger().warning(
                f"skipped frames older than max_frame_age ({self.stale} so far, this one "
                f"{(now - stamp) * 1e3:.0f} ms)", throttle_duration_sec=1.0)  # fmt: skip
            return
        try:
            # the point bytes stay where the middleware put them (deserialize_message copied
            # them: 2.2 ms of a 640×480 frame)
            msg = pointcloud2_from_cdr(data)
        except MessageError as exc:
            self.dropped += 1
            self.get_logger().warning(f"dropped frame: {exc}", throttle_duration_sec=1.0)
            return
        self._on_cloud(msg, t0, now - stamp)

    def _on_cloud(self, msg: CdrPointCloud2, t0: float, transport: float) -> None:
        """One fresh frame; ``transport``: camera stamp → this callback (DDS + executor wait)."""
        want = self.p["camera_frame"]
        if want and msg.header.frame_id != want:
            self.dropped += 1
            self.get_logger().warning(
                f"dropped frame: cloud frame_id {msg.header.frame_id!r}, the extrinsic is of "
                f"{want!r}", throttle_duration_sec=1.0)  # fmt: skip
            return
        try:
            cloud = cloud_from_msg(msg)
            model = self.perception.process(cloud)
        except (MessageError, PerceptionError) as exc:
            self.dropped += 1
            self.get_logger().warning(f"dropped frame: {exc}", throttle_duration_sec=1.0)
            return
        out = human_model_to_msg(model)
        out.timing_names.extend(["transport", "node_total"])
        out.timing_values.extend([transport, time.perf_counter() - t0])
        self.pub_model.publish(out)
        self.watch = self.watch._replace(last_model=time.monotonic())
        self.frames += 1
        if self.get_parameter("markers").value:
            self.pub_markers.publish(human_markers(model, msg.header.stamp))


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run hrc_perception perception_node``)."""
    return run_node(PerceptionNode, args, fatal=(ParameterError,), fatal_code=2)


if __name__ == "__main__":
    sys.exit(main())
