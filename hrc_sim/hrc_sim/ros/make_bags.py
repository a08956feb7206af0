"""Make the shipped bags: synthetic D415 frames of a person reaching into the arm's path.

The clouds are 160×120 organized x, y, z, rgb — a 640×480 D415 after a RealSense decimation
filter of magnitude 4 — so a few seconds at 30 Hz fit in about 10 MB of zstd MCAP. Depth
noise is off (noise floats do not compress); stereo holes stay on.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from hrc_perception.ros.conversions import arrays_to_pointcloud2, sec_to_stamp
from rclpy.serialization import serialize_message

from hrc_sim.ros.bags import BagMessage, BagRecorder

__all__ = ["CLOUD_TOPIC", "make_synthetic_bag"]

CLOUD_TOPIC = "/camera/camera/depth/color/points"


def make_synthetic_bag(
    path: str | Path, *, duration_s: float = 2.4, rate_hz: float = 30.0, decimation: int = 4,
    t0_s: float = 0.3, noise: bool = False, frame_id: str = "camera_color_optical_frame",
) -> dict[str, int]:  # fmt: skip
    """Render the default scene (person reaching from t = 0.5 s) into a new MCAP bag."""
    from hrc_sim.camera import SyntheticD415, default_scene

    i = SyntheticD415().intrinsics
    k = decimation
    small = dataclasses.replace(i, width=i.width // k, height=i.height // k, fx=i.fx / k,
                                fy=i.fy / k, cx=i.cx / k, cy=i.cy / k)  # fmt: skip
    cam = SyntheticD415(intrinsics=small, noise=noise, seed=0)
    scene = default_scene()
    n = round(duration_s * rate_hz)
    with BagRecorder(path) as rec:
        for j in range(n):
            t = t0_s + j / rate_hz
            f = cam.render(scene, t=t)
            stamp = 1_000_000_000 + round(j * 1e9 / rate_hz)
            msg = arrays_to_pointcloud2(
                f.xyz, f.rgb, frame_id=frame_id, stamp=sec_to_stamp(stamp * 1e-9)
            )
            rec.write_all(
                [
                    BagMessage(
                        CLOUD_TOPIC, "sensor_msgs/msg/PointCloud2", stamp, serialize_message(msg)
                    )
                ]
            )
        return dict(rec.counts)
