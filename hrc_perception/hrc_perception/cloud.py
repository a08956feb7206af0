"""The input cloud: xyz (m, camera optical frame) plus optional colour, organized or not.

An organized cloud keeps the camera grid, ``xyz`` of shape (H, W, 3) with NaN where the depth is
invalid; an unorganized cloud is (N, 3) with invalid points already dropped (what realsense2_camera
publishes unless ``pointcloud.ordered_pc`` is set). Colour, when present, is uint8 RGB with the
same leading shape. :func:`cloud_from_depth` back-projects a depth image (thesis 3.1–3.2, pinhole
model; note the thesis's 3.2 puts depth in x, we follow REP 103 optical frames: z forward).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hrc_perception.errors import InvalidCloud

__all__ = ["CameraIntrinsics", "Cloud", "cloud_from_depth"]

FloatArray = NDArray[np.floating]
ByteArray = NDArray[np.uint8]


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of a depth image (px) and its depth unit (m per count)."""

    fx: float
    fy: float
    cx: float
    cy: float
    depth_scale: float = 0.001

    def __post_init__(self) -> None:
        vals = (self.fx, self.fy, self.cx, self.cy, self.depth_scale)
        if not all(np.isfinite(v) for v in vals) or self.fx <= 0 or self.fy <= 0:
            raise InvalidCloud(f"intrinsics need finite fx, fy > 0, got {vals}")
        if self.depth_scale <= 0:
            raise InvalidCloud(f"depth_scale must be > 0 m per count, got {self.depth_scale}")


@dataclass(frozen=True)
class Cloud:
    """A point cloud in the camera optical frame (m), organized (H, W, 3) or unorganized (N, 3).

    Attributes:
        xyz: float32 coordinates; NaN marks invalid pixels of an organized cloud.
        rgb: uint8 colour with the same leading shape, or None for a cloud without colour.
        frame: frame id of ``xyz``.
        stamp: acquisition time (s).
    """

    xyz: FloatArray
    rgb: ByteArray | None = None
    frame: str = "camera_color_optical_frame"
    stamp: float = 0.0

    def __post_init__(self) -> None:
        xyz = np.asarray(self.xyz)
        if xyz.ndim not in (2, 3) or xyz.shape[-1] != 3:
            raise InvalidCloud(f"cloud xyz must be (N, 3) or (H, W, 3), got shape {xyz.shape}")
        if not np.issubdtype(xyz.dtype, np.floating):
            raise InvalidCloud(f"cloud xyz must be floating point (m), got {xyz.dtype}")
        xyz = xyz.astype(np.float32, copy=False)
        rgb = self.rgb
        if rgb is not None:
            rgb = np.asarray(rgb)
            if rgb.shape != xyz.shape or rgb.dtype != np.uint8:
                raise InvalidCloud(
                    f"cloud rgb must be uint8 of shape {xyz.shape}, got {rgb.dtype} {rgb.shape}"
                )
        if not np.isfinite(self.stamp):
            raise InvalidCloud(f"cloud stamp must be finite, got {self.stamp}")
        object.__setattr__(self, "xyz", xyz)
        object.__setattr__(self, "rgb", rgb)

    @property
    def organized(self) -> bool:
        """True when the cloud keeps the camera grid (H, W, 3)."""
        return self.xyz.ndim == 3

    @property
    def has_colour(self) -> bool:
        """True when the cloud carries RGB."""
        return self.rgb is not None

    def valid_mask(self) -> NDArray[np.bool_]:
        """Finite points with positive depth (leading shape of ``xyz``)."""
        z = self.xyz[..., 2]
        return np.isfinite(z) & (z > 0)

    def unorganized(self) -> Cloud:
        """The same cloud as (N, 3) with invalid points dropped."""
        m = self.valid_mask()
        rgb = None if self.rgb is None else self.rgb[m]
        return Cloud(self.xyz[m], rgb, self.frame, self.stamp)

    def without_colour(self) -> Cloud:
        """The same cloud with its colour removed (for geometry-only seeding)."""
        return Cloud(self.xyz, None, self.frame, self.stamp)


def cloud_from_depth(
    depth: ArrayLike,
    intrinsics: CameraIntrinsics,
    rgb: ArrayLike | None = None,
    *,
    frame: str = "camera_color_optical_frame",
    stamp: float = 0.0,
) -> Cloud:
    """Back-project a depth image (counts, 0 = invalid) into an organized cloud (thesis 3.1–3.2).

    Args:
        depth: (H, W) integer or float depth in units of ``intrinsics.depth_scale`` m.
        intrinsics: pinhole intrinsics of the depth image.
        rgb: optional (H, W, 3) uint8 colour image aligned pixel by pixel to ``depth``.
        frame: frame id of the optical frame.
        stamp: acquisition time (s).

    Returns:
        An organized cloud with NaN where depth is 0 or not finite.

    Raises:
        InvalidCloud: on bad shapes or dtypes.
    """
    d = np.asarray(depth)
    if d.ndim != 2 or d.size == 0:
        raise InvalidCloud(f"depth image must be (H, W), got shape {d.shape}")
    if not (np.issubdtype(d.dtype, np.integer) or np.issubdtype(d.dtype, np.floating)):
        raise InvalidCloud(f"depth image must be numeric, got {d.dtype}")
    if rgb is not None:
        rgb = np.asarray(rgb)
        if rgb.ndim == 3 and rgb.shape[2] == 4:
            rgb = rgb[..., :3]
        if rgb.shape != (*d.shape, 3) or rgb.dtype != np.uint8:
            raise InvalidCloud(
                f"colour image must be uint8 (H, W, 3) matching depth {d.shape}, "
                f"got {rgb.dtype} {rgb.shape}"
            )
        rgb = np.ascontiguousarray(rgb)
    h, w = d.shape
    z = d.astype(np.float32) * np.float32(intrinsics.depth_scale)
    z[~(np.isfinite(z) & (z > 0))] = np.nan
    u = (np.arange(w, dtype=np.float32) - np.float32(intrinsics.cx)) / np.float32(intrinsics.fx)
    v = (np.arange(h, dtype=np.float32) - np.float32(intrinsics.cy)) / np.float32(intrinsics.fy)
    xyz = np.empty((h, w, 3), dtype=np.float32)
    xyz[..., 0] = z * u[None, :]
    xyz[..., 1] = z * v[:, None]
    xyz[..., 2] = z
    return Cloud(xyz, rgb, frame, stamp)
