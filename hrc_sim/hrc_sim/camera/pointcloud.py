"""A frame as the packed structured array of a ``sensor_msgs/PointCloud2`` (no ROS import).

Layout is that of ``PointCloud2Modifier.setPointCloud2FieldsByString(2, "xyz", "rgb")``,
which realsense2_camera and PCL's ``PointXYZRGB`` use: x, y, z float32 at offsets 0, 4, 8,
padding, rgb at offset 16, point step 32. ``rgb`` is a float32 whose bytes are the uint32
``0x00RRGGBB`` (little endian: b, g, r, 0). Invalid points are NaN in an organized cloud
(``is_dense = False``) and dropped in an unorganized one (height 1).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from hrc_sim.camera.render import Frame

__all__ = ["POINTCLOUD2_FIELDS", "POINT_DTYPE", "pack_rgb", "to_pointcloud_fields", "unpack_rgb"]

POINT_DTYPE = np.dtype(
    {
        "names": ["x", "y", "z", "rgb"],
        "formats": ["<f4"] * 4,
        "offsets": [0, 4, 8, 16],
        "itemsize": 32,
    }
)
# (name, offset, sensor_msgs/PointField datatype, count); FLOAT32 = 7.
POINTCLOUD2_FIELDS = (("x", 0, 7, 1), ("y", 4, 7, 1), ("z", 8, 7, 1), ("rgb", 16, 7, 1))


def pack_rgb(rgb: NDArray[np.uint8]) -> NDArray[np.float32]:
    """Pack RGB (…, 3) uint8 into PCL's float32 ``rgb`` (bytes of uint32 0x00RRGGBB)."""
    c = np.asarray(rgb, dtype=np.uint32)
    packed = (c[..., 0] << 16) | (c[..., 1] << 8) | c[..., 2]
    return packed.astype("<u4").view("<f4")


def unpack_rgb(rgb: NDArray[np.float32]) -> NDArray[np.uint8]:
    """Inverse of :func:`pack_rgb`: (…,) float32 → (…, 3) uint8."""
    u = np.ascontiguousarray(rgb, dtype="<f4").view("<u4")
    return np.stack([(u >> 16) & 255, (u >> 8) & 255, u & 255], axis=-1).astype(np.uint8)


def to_pointcloud_fields(frame: Frame, organized: bool = True) -> tuple[np.ndarray, int, int]:
    """Structured points (``POINT_DTYPE``) of a frame, with the cloud's height and width.

    Args:
        frame: a rendered frame (points in the camera optical frame).
        organized: keep the H×W grid with NaN for invalid points; otherwise drop invalid
            points and return height 1.

    Returns:
        (points, height, width): ``points`` is (height·width,) and its raw bytes are a
        PointCloud2 ``data`` field with ``point_step = 32``, ``row_step = 32·width``.
    """
    H, W = frame.depth_m.shape
    xyz = frame.xyz.reshape(-1, 3)
    rgb = pack_rgb(frame.rgb.reshape(-1, 3))
    if not organized:
        keep = np.isfinite(frame.depth_m).reshape(-1)
        xyz, rgb = xyz[keep], rgb[keep]
    out = np.zeros(xyz.shape[0], dtype=POINT_DTYPE)
    out["x"], out["y"], out["z"], out["rgb"] = xyz[:, 0], xyz[:, 1], xyz[:, 2], rgb
    if organized:
        return out, H, W
    return out, 1, int(out.shape[0])
