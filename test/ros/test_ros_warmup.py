"""Warm start: after warm_up, the first decoded camera frame compiles no kernel."""

from __future__ import annotations

import sys
import time
from importlib import resources
from pathlib import Path

import pytest
from hrc_perception.config import load_config
from hrc_perception.pipeline import Perception
from hrc_perception.ros.conversions import cloud_from_msg
from hrc_perception.warmup import warm_up
from hrc_sim.ros.bags import read_bag
from numba.core.registry import CPUDispatcher
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import PointCloud2

BAG = Path(__file__).resolve().parents[2] / "bags" / "synthetic_reach"
CONFIG = Path(str(resources.files("hrc_bringup") / "config" / "perception_synthetic.yaml"))


def _signatures() -> dict[str, int]:
    out = {}
    for name, mod in list(sys.modules.items()):
        if name.startswith(("hrc_perception", "hrc_kinematics")):
            for k, v in list(vars(mod).items()):
                if isinstance(v, CPUDispatcher):
                    out[f"{name}.{k}"] = len(v.signatures)
    return out


@pytest.mark.slow
def test_after_warm_up_the_first_camera_frames_compile_nothing():
    cfg = load_config(CONFIG)
    warm_up(cfg)
    before = _signatures()
    assert sum(before.values()) >= 3  # the pipeline's kernels were compiled (or loaded)
    p = Perception(cfg)
    t = []
    for _, m in zip(range(3), read_bag(BAG), strict=False):
        cloud = cloud_from_msg(deserialize_message(m.data, PointCloud2))
        t0 = time.perf_counter()
        p.process(cloud)
        t.append(time.perf_counter() - t0)
    after = _signatures()
    new = {k: (before.get(k, 0), n) for k, n in after.items() if n != before.get(k, 0)}
    assert not new, f"compiled on a real frame after warm-up: {new}"
    assert t[0] < 1.0, t  # was seconds (compiling) before the warm-up
