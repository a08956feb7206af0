"""D415 pinhole intrinsics, the stereo depth-noise model and the camera pose helper.

Optical frame (REP 103 camera convention): z forward, x right, y down. Pixel (u, v) =
(column, row) sees the ray ``((u − cx)/fx, (v − cy)/fy, 1)`` (the thesis' pinhole model,
section 3.2, with u0 = cx, v0 = cy).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hrc_sim.camera.errors import InvalidCameraConfig

FloatArray = NDArray[np.float64]

__all__ = ["CameraIntrinsics", "look_at"]


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics plus the D415 stereo parameters of the depth-noise model.

    Attributes:
        width: image width (px).
        height: image height (px).
        fx: focal length along x (px).
        fy: focal length along y (px).
        cx: principal point column (px).
        cy: principal point row (px).
        min_range_m: closest valid depth (m); nearer surfaces are invalid.
        max_range_m: farthest valid depth (m).
        baseline_m: stereo baseline B (m).
        subpixel: stereo matching RMS error (px), Intel's recommended 0.08.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    min_range_m: float = 0.16
    max_range_m: float = 6.0
    baseline_m: float = 0.055
    subpixel: float = 0.08

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if int(v) != v or v < 2:
                raise InvalidCameraConfig(name, v, "must be an integer ≥ 2")
            object.__setattr__(self, name, int(v))
        for name in ("fx", "fy", "baseline_m", "min_range_m"):
            v = float(getattr(self, name))
            if not np.isfinite(v) or v <= 0:
                raise InvalidCameraConfig(name, v, "must be finite and > 0")
        for name in ("cx", "cy", "subpixel"):
            if not np.isfinite(float(getattr(self, name))) or float(getattr(self, name)) < 0:
                raise InvalidCameraConfig(name, getattr(self, name), "must be finite and ≥ 0")
        if not self.max_range_m > self.min_range_m:
            raise InvalidCameraConfig("max_range_m", self.max_range_m, "must exceed min_range_m")

    @classmethod
    def d415_640x480(cls) -> CameraIntrinsics:
        """D415 depth at 640×480: f ≈ 670 px (derived from HFOV 65° at 1280×720, crop + scale)."""
        return cls(width=640, height=480, fx=670.0, fy=670.0, cx=320.0, cy=240.0)

    @classmethod
    def d415_1280x720(cls) -> CameraIntrinsics:
        """D415 depth at 1280×720: f = 640/tan(32.5°) ≈ 1005 px."""
        return cls(width=1280, height=720, fx=1005.0, fy=1005.0, cx=640.0, cy=360.0)

    @property
    def shape(self) -> tuple[int, int]:
        """Image shape (height, width)."""
        return (self.height, self.width)

    @property
    def matrix(self) -> FloatArray:
        """The 3×3 camera matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def depth_rms_m(self, z_m: ArrayLike) -> FloatArray:
        """Depth noise RMS σ_Z = Z²·subpixel/(f·B) (m) — Intel's stereo RMS formula."""
        z = np.asarray(z_m, dtype=float)
        return z * z * self.subpixel / (self.fx * self.baseline_m)

    def pixel_rays(self) -> FloatArray:
        """Rays (H, W, 3) through every pixel centre with unit z, so ``p = ray·Z``."""
        u = (np.arange(self.width, dtype=float) - self.cx) / self.fx
        v = (np.arange(self.height, dtype=float) - self.cy) / self.fy
        rays = np.empty((self.height, self.width, 3))
        rays[..., 0] = u[None, :]
        rays[..., 1] = v[:, None]
        rays[..., 2] = 1.0
        return rays

    def project(self, points_cam: ArrayLike) -> FloatArray:
        """Pixel coordinates (…, 2) = (u, v) of optical-frame points (…, 3) with z > 0."""
        p = np.asarray(points_cam, dtype=float)
        z = p[..., 2]
        return np.stack(
            [self.fx * p[..., 0] / z + self.cx, self.fy * p[..., 1] / z + self.cy], axis=-1
        )


def look_at(eye: ArrayLike, target: ArrayLike, up: ArrayLike = (0.0, 0.0, 1.0)) -> FloatArray:
    """``T_base_camera`` (4, 4) of an optical frame at ``eye`` whose z axis looks at ``target``.

    x points right and y down in the image (REP 103 optical frame), with ``up`` (base
    frame) pointing up in the image.

    Raises:
        InvalidCameraConfig: if eye == target or the view direction is parallel to ``up``.
    """
    e = np.asarray(eye, dtype=float).reshape(3)
    z = np.asarray(target, dtype=float).reshape(3) - e
    u = np.asarray(up, dtype=float).reshape(3)
    nz = float(np.linalg.norm(z))
    if not np.all(np.isfinite(z)) or nz < 1e-9:
        raise InvalidCameraConfig("target", target, "must be finite and differ from eye")
    z /= nz
    x = np.cross(z, u)
    nx = float(np.linalg.norm(x))
    if nx < 1e-6:
        raise InvalidCameraConfig("up", up, "is parallel to the viewing direction")
    x /= nx
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, e
    return T
