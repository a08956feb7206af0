"""Compile the perception kernels before the first camera frame (pure, no ROS).

The numba kernels are cached on disk (``cache=True``), but a fresh clone has no cache: the
first frame compiled them inside the node's first callback, and the first human model came
8.8 s after the first camera frame of ``make demo`` (a blind controller for seconds on a real
cell). :func:`warm_up` runs a throwaway :class:`~hrc_perception.pipeline.Perception` on a
shipped frame of a person reaching (``data/warmup_frame.npz``, moved into the config's camera
frame), organized and unorganized, so the pipeline's kernels are compiled (or loaded from the
cache) before a node subscribes.
"""

from __future__ import annotations

import time
from importlib import resources

import numpy as np

from hrc_perception.cloud import Cloud
from hrc_perception.config import PerceptionConfig

__all__ = ["warm_up", "warmup_cloud"]


def warmup_cloud(cfg: PerceptionConfig) -> Cloud:
    """The shipped warm-up frame (a person reaching, base frame) in ``cfg``'s camera frame."""
    with resources.files("hrc_perception").joinpath("data/warmup_frame.npz").open("rb") as f:
        data = np.load(f)
        base, rgb = data["xyz_base"].astype(float), data["rgb"]
    T = np.asarray(cfg.extrinsic, float)  # camera → base; back into this camera's frame
    cam = (base.reshape(-1, 3) - T[:3, 3]) @ T[:3, :3]
    return Cloud(xyz=cam.astype(np.float32).reshape(base.shape), rgb=rgb, frame="warm_up",
                 stamp=0.0)  # fmt: skip


def warm_up(cfg: PerceptionConfig) -> float:
    """Run the pipeline on synthetic frames (organized and flat); returns the seconds it took."""
    from hrc_perception.pipeline import Perception

    t0 = time.perf_counter()
    cloud = warmup_cloud(cfg)
    # A decoded PointCloud2 is a strided view (x, y, z of x, y, z, rgb): numba compiles
    # another specialization for that layout than for a contiguous array.
    padded = np.zeros((*cloud.xyz.shape[:2], 4), np.float32)
    padded[..., :3] = cloud.xyz
    strided = padded[..., :3]
    for xyz in (cloud.xyz, strided):
        p = Perception(cfg)
        for k in range(3):  # tracking (predict + associate) runs from the second frame on
            p.process(Cloud(xyz=xyz, rgb=cloud.rgb, frame=cloud.frame, stamp=0.033 * k))
    flat = Cloud(xyz=cloud.xyz.reshape(-1, 3), rgb=cloud.rgb.reshape(-1, 3), frame=cloud.frame,
                 stamp=0.2)  # fmt: skip
    Perception(cfg).process(flat)
    return time.perf_counter() - t0
