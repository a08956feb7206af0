"""The synthetic RealSense D415: analytic ray casting plus the stereo noise and hole model.

Every pixel's ray is intersected with every shape whose bounding box projects onto it
(numpy, vectorized over the pixels of that box); the nearest hit wins (z-buffer). Depth
then gets the D415 stereo noise σ_Z = Z²·subpixel/(f·B) along the ray, and holes:

* range: Z outside [min_range_m, max_range_m] (always);
* stereo occlusion: pixels the right imager cannot see (the invalid band left of near
  objects of a real D415: pixel u is lost when a pixel u' > u maps to u' − fB/Z(u') ≤
  u − fB/Z(u) in the right image);
* depth edges: a jump to a 4-neighbour larger than ``edge_jump_rel``·Z (flying pixels);
* grazing incidence: the surface is seen at more than ``grazing_deg`` from its normal;
* random dropouts, single pixels and ``clump_px``-square clumps.

Colour is aligned to depth (as ``align_depth`` in realsense2_camera): one shaded RGB per
pixel, ``base·(ambient + (1 − ambient)·cos θ)`` with a head light, plus per-pixel noise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from hrc_kinematics.obstacles import Plane
from numpy.typing import NDArray
from scipy.special import erfinv

from hrc_sim.camera import kernels
from hrc_sim.camera.errors import InvalidCameraConfig
from hrc_sim.camera.intrinsics import CameraIntrinsics
from hrc_sim.camera.person import TruthCapsule
from hrc_sim.camera.scene import Scene, default_camera_pose
from hrc_sim.camera.shapes import Box, Capsule, HalfSpacePlane, Shape, transform_shape

FloatArray = NDArray[np.float64]

__all__ = ["Frame", "SyntheticD415"]


@dataclass(frozen=True)
class Frame:
    """One rendered RGB-D frame with its ground truth.

    Attributes:
        xyz: (H, W, 3) float32 points in the camera optical frame (m), NaN where invalid.
        rgb: (H, W, 3) uint8 colour aligned to depth.
        depth_m: (H, W) float32 depth Z along the optical axis (m), NaN where invalid.
        labels: (H, W) int16 index into ``label_names`` of the surface each pixel sees
            (−1: nothing), noise-free ground truth also for invalid pixels.
        label_names: names of the surfaces ("table", "person/right_forearm", ...).
        label_skin: per label, whether its material is skin (ground truth for skin tests).
        stamp: scene time (s).
        T_base_camera: (4, 4) optical frame pose in the robot base frame.
        intrinsics: the camera intrinsics.
        truth: ground-truth person capsules in the base frame (m, m/s).
        truth_planes: ground-truth torso plane(s), normal toward the robot.
        table_plane: the table top plane (normal up).
    """

    xyz: NDArray[np.float32]
    rgb: NDArray[np.uint8]
    depth_m: NDArray[np.float32]
    labels: NDArray[np.int16]
    label_names: tuple[str, ...]
    label_skin: tuple[bool, ...]
    stamp: float
    T_base_camera: FloatArray
    intrinsics: CameraIntrinsics
    truth: tuple[TruthCapsule, ...] = ()
    truth_planes: tuple[Plane, ...] = ()
    table_plane: Plane | None = None

    @property
    def valid(self) -> NDArray[np.bool_]:
        """(H, W) pixels with a valid depth."""
        return np.isfinite(self.depth_m)

    def label_mask(self, prefix: str) -> NDArray[np.bool_]:
        """(H, W) pixels whose surface name starts with ``prefix`` (e.g. "person/")."""
        ids = [i for i, n in enumerate(self.label_names) if n.startswith(prefix)]
        return np.isin(self.labels, ids)

    @property
    def skin_mask(self) -> NDArray[np.bool_]:
        """(H, W) pixels that see a skin-coloured material (ground truth)."""
        ids = [i for i, s in enumerate(self.label_skin) if s]
        return np.isin(self.labels, ids)

    def points_base(self) -> tuple[FloatArray, NDArray[np.uint8]]:
        """Valid points in the robot base frame (N, 3) and their colours (N, 3)."""
        v = self.valid
        p = self.xyz[v].astype(float)
        return p @ self.T_base_camera[:3, :3].T + self.T_base_camera[:3, 3], self.rgb[v]


@dataclass
class SyntheticD415:
    """A simulated Intel RealSense D415 rendering organized RGB-D clouds of a :class:`Scene`.

    Attributes:
        intrinsics: pinhole intrinsics and stereo parameters.
        T_base_camera: (4, 4) optical frame pose in the robot base frame.
        noise: add depth and colour noise.
        holes: add stereo-occlusion, edge, grazing and random holes (range limits always apply).
        seed: noise seed; a frame is a pure function of (seed, t).
        dropout_prob: probability of a single-pixel dropout.
        clump_prob: probability that a ``clump_px`` square block drops out.
        clump_px: side of a dropout clump (px).
        grazing_deg: largest viewing angle from the surface normal that still gives depth.
        edge_jump_rel: relative depth jump to a neighbour that invalidates a pixel.
        colour_noise: per-channel colour noise standard deviation (0–255 units).
        ambient: shading floor (0–1) of the head-light model.
    """

    intrinsics: CameraIntrinsics = field(default_factory=CameraIntrinsics.d415_640x480)
    T_base_camera: FloatArray = field(default_factory=default_camera_pose)
    noise: bool = True
    holes: bool = True
    seed: int = 0
    dropout_prob: float = 0.004
    clump_prob: float = 0.002
    clump_px: int = 8
    grazing_deg: float = 82.0
    edge_jump_rel: float = 0.05
    colour_noise: float = 2.0
    ambient: float = 0.65

    def __post_init__(self) -> None:
        T = np.asarray(self.T_base_camera, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise InvalidCameraConfig("T_base_camera", T.shape, "must be a finite 4×4 matrix")
        R = T[:3, :3]
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise InvalidCameraConfig("T_base_camera", "rotation", "is not a rotation matrix")
        if not np.allclose(T[3], [0, 0, 0, 1]):
            raise InvalidCameraConfig("T_base_camera", T[3], "last row must be [0, 0, 0, 1]")
        self.T_base_camera = T
        for name in ("dropout_prob", "clump_prob"):
            if not 0.0 <= getattr(self, name) < 1.0:
                raise InvalidCameraConfig(name, getattr(self, name), "must be in [0, 1)")
        if not 0.0 < self.grazing_deg <= 90.0:
            raise InvalidCameraConfig("grazing_deg", self.grazing_deg, "must be in (0, 90]")
        if self.edge_jump_rel <= 0 or self.colour_noise < 0 or not 0 <= self.ambient <= 1:
            raise InvalidCameraConfig(
                "edge_jump_rel/colour_noise/ambient",
                (self.edge_jump_rel, self.colour_noise, self.ambient),
                "need edge_jump_rel > 0, colour_noise ≥ 0, 0 ≤ ambient ≤ 1",
            )
        if int(self.clump_px) < 1:
            raise InvalidCameraConfig("clump_px", self.clump_px, "must be ≥ 1")
        rays = self.intrinsics.pixel_rays()
        self._rays_z1 = rays.astype(np.float32)
        self._rd = rays / np.linalg.norm(rays, axis=-1, keepdims=True)
        # Colour noise: a random byte picks a quantile of N(0, colour_noise²).
        q = (np.arange(256) + 0.5) / 256
        self._gauss_lut = (self.colour_noise * np.sqrt(2) * erfinv(2 * q - 1)).astype(np.float32)

    def render(self, scene: Scene, t: float = 0.0) -> Frame:
        """Render the scene at time ``t`` (s) into an organized RGB-D frame with ground truth."""
        if not isinstance(scene, Scene):
            raise InvalidCameraConfig("scene", type(scene).__name__, "must be a Scene")
        if not np.isfinite(t):
            raise InvalidCameraConfig("t", t, "render time must be finite")
        K = self.intrinsics
        H, W = K.shape
        shapes = self._optical_shapes(scene, t)
        tbuf, labels, cos_inc = self._cast(shapes)

        rng = np.random.default_rng([int(self.seed) % 2**63, round(t * 1e6) % 2**63])
        if self.noise:
            # σ_Z/Z² is constant, so the kernel scales these draws by Z².
            z_noise = rng.standard_normal((H, W), dtype=np.float32)
            z_noise *= np.float32(K.subpixel / (K.fx * K.baseline_m))
            colour_bytes = rng.integers(0, 256, size=(H, W, 3), dtype=np.uint8)
        else:
            z_noise = np.zeros((H, W), dtype=np.float32)
            colour_bytes = np.zeros((H, W, 3), dtype=np.uint8)
        if self.holes:
            dropout = rng.random((H, W), dtype=np.float32) < self.dropout_prob
            c = int(self.clump_px)
            coarse = rng.random((-(-H // c), -(-W // c))) < self.clump_prob
            dropout |= np.repeat(np.repeat(coarse, c, axis=0), c, axis=1)[:H, :W]
        else:
            dropout = np.zeros((H, W), dtype=bool)
        base = np.array([s.material.rgb for s in shapes] + [(0, 0, 0)], dtype=np.float32)
        settings = np.array(
            [
                K.min_range_m,
                K.max_range_m,
                K.fx * K.baseline_m,
                np.cos(np.radians(self.grazing_deg)),
                self.edge_jump_rel,
                self.ambient,
                0.25,
            ]
        )
        xyz = np.empty((H, W, 3), dtype=np.float32)
        depth = np.empty((H, W), dtype=np.float32)
        rgb = np.empty((H, W, 3), dtype=np.uint8)
        kernels.finish(
            tbuf,
            labels,
            cos_inc,
            self._rd,
            self._rays_z1,
            z_noise,
            dropout,
            colour_bytes,
            self._gauss_lut if self.noise else np.zeros(256, np.float32),
            base,
            settings,
            bool(self.holes),
            xyz,
            depth,
            rgb,
        )
        for a in (xyz, depth, rgb, labels):
            a.setflags(write=False)  # a frame is a record; copy to modify
        names = tuple(s.name for s in shapes)
        return Frame(
            xyz=xyz,
            rgb=rgb,
            depth_m=depth,
            labels=labels,
            label_names=names,
            label_skin=tuple(bool(s.material.skin) for s in shapes),
            stamp=float(t),
            T_base_camera=self.T_base_camera.copy(),
            intrinsics=K,
            truth=scene.truth(t),
            truth_planes=scene.truth_planes(t),
            table_plane=scene.table_plane,
        )

    def ray_parameters(
        self, scene: Scene, t: float = 0.0, *, reference: bool = False
    ) -> tuple[FloatArray, NDArray[np.int16]]:
        """Noise-free ray parameters (H, W) (m along unit rays, inf: no hit) and shape indices.

        ``reference=True`` uses the numpy closed forms of :mod:`shapes` instead of the
        compiled kernel (same result; kept to check and benchmark the kernel).
        """
        shapes = self._optical_shapes(scene, t)
        if not reference:
            tbuf, labels, _ = self._cast(shapes)
            return tbuf, labels
        H, W = self.intrinsics.shape
        tbuf = np.full((H, W), np.inf)
        labels = np.full((H, W), -1, dtype=np.int16)
        for i, s in enumerate(shapes):
            rect = self._rect(s)
            if rect is None:
                continue
            v0, v1, u0, u1 = rect
            tt = s.intersect(self._rd[v0:v1, u0:u1])
            sub = tbuf[v0:v1, u0:u1]
            closer = tt < sub
            sub[closer] = tt[closer]
            labels[v0:v1, u0:u1][closer] = i
        return tbuf, labels

    # Private methods.

    def _optical_shapes(self, scene: Scene, t: float) -> list[Shape]:
        T_cb = np.linalg.inv(self.T_base_camera)
        return [transform_shape(s, T_cb[:3, :3], T_cb[:3, 3]) for s in scene.shapes(t)]

    def _rect(self, shape: Shape) -> tuple[int, int, int, int] | None:
        """Pixel rectangle (v0, v1, u0, u1) covering the shape's bounding box, or None."""
        K = self.intrinsics
        corners = shape.corners()
        if corners is None:
            return (0, K.height, 0, K.width)
        z = corners[:, 2]
        if np.all(z <= 1e-3):
            return None
        if np.any(z <= 1e-3):
            return (0, K.height, 0, K.width)
        uv = K.project(corners)
        u0 = max(int(np.floor(uv[:, 0].min())), 0)
        u1 = min(int(np.ceil(uv[:, 0].max())) + 1, K.width)
        v0 = max(int(np.floor(uv[:, 1].min())), 0)
        v1 = min(int(np.ceil(uv[:, 1].max())) + 1, K.height)
        if u0 >= u1 or v0 >= v1:
            return None
        return (v0, v1, u0, u1)

    def _cast(self, shapes: list[Shape]) -> tuple[FloatArray, NDArray[np.int16], FloatArray]:
        """Z-buffered ray parameters (H, W), index of the shape hit (−1: none), cos incidence."""
        H, W = self.intrinsics.shape
        n = len(shapes)
        kinds = np.empty(n, dtype=np.int64)
        params = np.zeros((n, 16))
        rects = np.zeros((n, 4), dtype=np.int64)
        for i, s in enumerate(shapes):
            kinds[i], params[i] = _pack(s)
            rect = self._rect(s)
            if rect is not None:
                rects[i] = rect
        tbuf = np.empty((H, W))
        labels = np.empty((H, W), dtype=np.int16)
        cos_inc = np.empty((H, W))
        kernels.cast(self._rd, kinds, params, rects, tbuf, labels, cos_inc)
        return tbuf, labels, cos_inc


def _pack(s: Shape) -> tuple[int, FloatArray]:
    """Kernel kind and (16,) parameters of an optical-frame shape (see :mod:`kernels`)."""
    p = np.zeros(16)
    if isinstance(s, HalfSpacePlane):
        p[:3], p[3] = s.normal_vec, s.offset
        return kernels.PLANE, p
    if isinstance(s, Box):
        p[:3], p[3:12], p[12:15] = s.center, s.rotation.reshape(-1), s.size / 2
        return kernels.BOX, p
    p[:3], p[3:6], p[6] = s.a, s.b, s.radius
    return (kernels.CAPSULE if isinstance(s, Capsule) else kernels.CYLINDER), p
