"""Parameters of the perception pipeline: one frozen, validated dataclass, loadable from YAML.

Shipped presets live in ``hrc_perception/presets/*.yaml`` (load by name with :func:`load_config`).
Distances are in metres, angles in degrees where the name says ``_deg``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hrc_perception.errors import InvalidConfig

__all__ = ["PerceptionConfig", "load_config", "preset_names"]

FloatArray = NDArray[np.float64]


def _readonly(a: FloatArray) -> FloatArray:
    a.setflags(write=False)
    return a


def _rpy(rpy: FloatArray) -> FloatArray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


# The generic default: no robot, no dataset. The base frame is the camera's own body frame
# (``camera_link``, REP 103: x forward, y left, z up; the camera assumed level), the workspace the
# 0.2–3 m ahead of it, ±1.5 m sideways and up/down. p_link = R · p_optical.
_OPTICAL_TO_LINK = np.array(
    [[0.0, 0.0, 1.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)


@dataclass(frozen=True)
class PerceptionConfig:
    """Every parameter of :class:`hrc_perception.pipeline.Perception`.

    The defaults describe no particular camera mount: the model is in the camera's own level
    body frame ``camera_link`` and the workspace is the 0.2–3 m in front of it. A real set-up
    gives its own extrinsic, workspace and base frame (README, "Configure your camera").

    Attributes:
        extrinsic: (4, 4) camera optical frame → robot base frame, ``p_base = T @ p_cam``.
        workspace_min: (3,) lower corner of the volume of interest, base frame (m).
        workspace_max: (3,) upper corner (m). Its floor is the "height above the table".
        base_frame: frame id of the output model.
        pixel_stride: take every n-th row and column of an organized cloud, every n²-th point
            of an unorganized one (speed; the 20 mm voxels are still oversampled: at 1 m a D415
            pixel is 1.5 mm, stride 2 gives 3 mm).
        voxel_size_m: voxel edge (thesis: 20 mm).
        seeding: ``"auto"`` (skin when the cloud has colour, else geometry), ``"skin"`` or
            ``"geometry"``.
        cb_range / cr_range: skin chroma thresholds, inclusive (thesis 3.5: Cb 77–230, Cr 140–165).
        skin_min_fraction: a voxel is skin when at least this fraction of its points is.
        min_cluster_voxels: smallest foreground cluster considered at all.
        cluster_gap_voxels: voxels at most this many cells apart (Chebyshev) are connected.
        min_skin_voxels: smallest skin blob that can seed a person.
        max_skin_extent_m: a skin blob longer than this (bounding-box diagonal) is a floor,
            wall or desk, not a hand/forearm/face.
        min_skin_thickness_m: a skin blob whose RMS distance to its own best plane is below this
            is a flat surface (poster, desk), not a limb.
        min_person_voxels: a person cluster has at least this many voxels.
        max_person_voxels: a bigger cluster is people touching each other, or a wall or a
            cluttered desk: voxels count surface area (at 20 mm, 2500 voxels = 1 m², a whole
            body seen from the front), independent of the distance to the camera. It is split
            (``split_*``), never dropped for its size alone: a part with person evidence (seed,
            torso plane at most ``max_torso_width_m`` wide) is reported even if still bigger.
        max_people: keep at most this many person clusters (largest first).
        split_smooth_m / split_min_separation_m / split_saddle_ratio: a cluster bigger than
            ``max_person_voxels`` (people touching) is split at the peaks of its top-view
            voxel-count map (:func:`hrc_perception.split.split_by_columns`).
        max_torso_width_m: a part of a split cluster is a person only if its torso plane,
            extended over the whole cluster, is at most this wide (horizontal 5–95 % spread of
            its inliers); wider planes are walls, partitions or desk fronts cut by the split.
        require_torso: a person cluster must hold a torso plane (near-vertical, at least
            ``min_plane_inliers`` voxels spanning ``min_plane_extent_m`` both ways); rejects
            skin-coloured objects (globes, bottles, boxes). Turn off when only an arm can enter
            the workspace.
        segmentation: ``"euclidean"`` (voxel connectivity) or ``"region_growing"``
            (thesis Algorithm 3.1 on voxels, k-NN PCA normals).
        rg_k / rg_angle_deg / rg_curvature: Algorithm 3.1 parameters (thesis: 10, 10°, 0.05).
        plane_threshold_m: MLESAC inlier threshold (distance to plane).
        plane_iterations: MLESAC hypotheses.
        min_plane_inliers: fewer inlier voxels → no torso plane.
        min_plane_extent_m: the inliers must span this much in both in-plane directions.
        max_plane_tilt_deg: the torso normal must be within this angle of horizontal.
        plane_tolerance_m: d_pst of Algorithm 3.2 (thesis 80 mm): points up to this far in front
            of the fitted torso plane are left to the plane, which is published this far plus
            ``sphere_margin_m`` toward the robot, so every point not given to a sphere is at
            least the spheres' margin behind it (published at d_pst, points 20–30 mm in front
            were < 10 mm behind). 45 mm (was 30): with the forearms on the table the sloping
            upper arms tilt the fitted plane ~8° from the torso front, whose top then lies
            30–40 mm in front of it; those few voxels got 3–12-voxel spheres that re-tiled
            every frame and read as 0.1–0.9 m/s on a standing person (sphere speed p90 0.132
            / 0.054 m/s at the worst of 12 cases, seeds 13 / 7; with 45 mm 0.039 / 0.041, 84
            of 84 cases over seven seeds ≤ 0.05). Everything behind the published plane is kept
            out of reach by the plane row, so a larger value only costs workspace.
        sphere_radius_m: R_s of Algorithm 3.2 (neighbourhood radius of the mean shift).
        sphere_min_voxels: N_min of Algorithm 3.2.
        limb_radius_m: assumed radius of the limb behind the visible surface; sphere centres
            are pushed this far back along the viewing ray and radii grow by it.
        sphere_margin_m: extra radius added to every sphere.
        max_spheres: cap on spheres per person.
        track_gate_m: largest centre jump associated to an existing track.
        track_max_missed: frames a track survives unobserved.
        track_meas_noise_m: measurement noise σ of a sphere centre (Kalman filter).
        track_accel_noise: white-acceleration spectral density (m/s²)²·s of the Kalman filter.
        prior_speed_deadband_m_s: the steady spheres' priors (last frame's centres) are
            predicted with the tracked velocity scaled by |v|² / (|v|² + v0²): a standing
            person's velocity noise (a few cm/s) no longer moves the priors, which then moved the
            spheres and read as motion again (a feedback loop); a limb moving faster than ~2 v0
            is predicted in full. Only the sphere seeding uses it, never the reported velocity.
        plane_prior_margin_nats: with steady spheres, last frame's torso plane is scored beside
            MLESAC's random hypotheses and kept unless one of them scores better by more than
            this (negative log-likelihood per scored point), or better at all while more than
            5 mm nearer the robot. A torso admits planes a few degrees apart with near-equal
            scores: drawn afresh, a standing person's plane jumped 39–93 mm (at the robot base)
            and 4–8° between frames (36 random positions); kept, ≤ 5 mm at 33 of them. 0.3 nats
            is a plane ~0.9 σ (7 mm) off or ~6 % fewer inliers, so a moving torso is refitted.
        background_dilate_voxels: background voxels are grown by this many cells.
        background_min_fraction: a voxel is background when it is occupied in at least this
            fraction of the empty frames it was learned from (flying pixels and D415 noise
            outliers come and go; holes in a few frames do not remove a voxel).
        obstacles: every foreground cluster that is not a person, not the robot and not the
            static scene becomes spheres too (labelled ``UNKNOWN_OBJECT``). Off: only people
            are reported (the thesis's behaviour; a missed head is then not avoided).
        min_obstacle_voxels: smaller foreground components are noise (flying pixels).
        max_obstacle_spheres: cap on the spheres of unknown objects (closest to the robot first).
        support_planes: without a background model, large flat planes (floor, table, walls) in
            the foreground are the static scene and are removed before the obstacles.
        support_min_voxels: only clusters at least this big are searched for support planes.
        support_min_extent_m: a support plane's inliers span at least this much in both
            in-plane directions (5–95 %); a torso, a tray or a carried box is smaller.
        support_band_m: voxels within this distance of a support plane belong to it.
        support_max_tilt_deg: a support plane is within this angle of horizontal (floor, table
            top) or of vertical (wall, partition).

        robot_margin_m: self-filter inflation of the robot's link capsules (m); covers the
            joint-state latency and the camera calibration error.
    """

    extrinsic: FloatArray = field(default_factory=lambda: _OPTICAL_TO_LINK.copy())
    workspace_min: FloatArray = field(default_factory=lambda: np.array([0.2, -1.5, -1.5]))
    workspace_max: FloatArray = field(default_factory=lambda: np.array([3.0, 1.5, 1.5]))
    base_frame: str = "camera_link"
    pixel_stride: int = 2
    voxel_size_m: float = 0.02
    seeding: str = "auto"
    cb_range: tuple[float, float] = (77.0, 230.0)
    cr_range: tuple[float, float] = (140.0, 165.0)
    skin_min_fraction: float = 0.5
    min_cluster_voxels: int = 20
    cluster_gap_voxels: int = 1
    min_skin_voxels: int = 4
    max_skin_extent_m: float = 0.8
    min_skin_thickness_m: float = 0.004
    min_person_voxels: int = 40
    max_person_voxels: int = 4000
    max_people: int = 1
    split_smooth_m: float = 0.10
    split_min_separation_m: float = 0.20
    split_saddle_ratio: float = 0.5
    max_torso_width_m: float = 0.8
    require_torso: bool = True
    segmentation: str = "euclidean"
    rg_k: int = 10
    rg_angle_deg: float = 10.0
    rg_curvature: float = 0.05
    plane_threshold_m: float = 0.015
    plane_iterations: int = 128
    min_plane_inliers: int = 120
    min_plane_extent_m: float = 0.25
    max_plane_tilt_deg: float = 45.0
    plane_tolerance_m: float = 0.045
    sphere_radius_m: float = 0.06
    sphere_min_voxels: int = 3
    limb_radius_m: float = 0.045
    sphere_margin_m: float = 0.01
    max_spheres: int = 40
    track_gate_m: float = 0.08
    track_max_missed: int = 3
    track_meas_noise_m: float = 0.03
    track_accel_noise: float = 2.0
    prior_speed_deadband_m_s: float = 0.15
    plane_prior_margin_nats: float = 0.3
    background_dilate_voxels: int = 1
    background_min_fraction: float = 0.3
    obstacles: bool = True
    min_obstacle_voxels: int = 4
    max_obstacle_spheres: int = 60
    support_planes: bool = True
    support_min_voxels: int = 150
    support_min_extent_m: float = 0.6
    support_band_m: float = 0.025
    support_max_tilt_deg: float = 15.0
    robot_margin_m: float = 0.03
    source: str = "<defaults>"

    def __post_init__(self) -> None:
        src = self.source
        T = np.array(self.extrinsic, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise InvalidConfig(src, "extrinsic", f"must be a finite 4×4 matrix, got {T.shape}")
        R = T[:3, :3]
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-5) or np.linalg.det(R) < 0:
            raise InvalidConfig(src, "extrinsic", "rotation part is not a proper rotation")
        if not np.allclose(T[3], [0, 0, 0, 1]):
            raise InvalidConfig(src, "extrinsic", "last row must be [0, 0, 0, 1]")
        lo = np.array(self.workspace_min, dtype=float).reshape(-1)
        hi = np.array(self.workspace_max, dtype=float).reshape(-1)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(np.isfinite(lo) & np.isfinite(hi)):
            raise InvalidConfig(src, "workspace_min/max", "must be finite 3-vectors")
        if np.any(hi <= lo):
            raise InvalidConfig(src, "workspace_max", f"must exceed workspace_min {lo}, got {hi}")
        for name, arr in (("extrinsic", T), ("workspace_min", lo), ("workspace_max", hi)):
            object.__setattr__(self, name, _readonly(arr))
        if self.seeding not in ("auto", "skin", "geometry"):
            raise InvalidConfig(
                src, "seeding", f"must be auto, skin or geometry, not {self.seeding!r}"
            )
        if self.segmentation not in ("euclidean", "region_growing"):
            raise InvalidConfig(
                src,
                "segmentation",
                f"must be euclidean or region_growing, not {self.segmentation!r}",
            )
        for name in ("cb_range", "cr_range"):
            rng = tuple(float(v) for v in getattr(self, name))
            if len(rng) != 2 or not (0 <= rng[0] <= rng[1] <= 255):
                raise InvalidConfig(src, name, f"must be [lo, hi] within 0..255, got {rng}")
            object.__setattr__(self, name, rng)
        positive = (
            "voxel_size_m", "max_skin_extent_m", "plane_threshold_m", "min_plane_extent_m",
            "sphere_radius_m", "track_gate_m", "track_meas_noise_m", "track_accel_noise",
            "split_smooth_m", "split_min_separation_m", "max_torso_width_m",
            "support_min_extent_m", "support_band_m",
        )  # fmt: skip
        for name in positive:
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise InvalidConfig(src, name, f"must be > 0, got {v}")
        non_negative = (
            "min_skin_thickness_m", "plane_tolerance_m", "limb_radius_m", "sphere_margin_m",
            "rg_curvature", "robot_margin_m", "prior_speed_deadband_m_s", "plane_prior_margin_nats",
        )  # fmt: skip
        for name in non_negative:
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise InvalidConfig(src, name, f"must be >= 0, got {v}")
        counts = {
            "pixel_stride": 1, "min_cluster_voxels": 1,
            "min_skin_voxels": 1, "min_person_voxels": 1, "max_person_voxels": 1, "max_people": 1,
            "rg_k": 3,
            "plane_iterations": 1, "min_plane_inliers": 3, "sphere_min_voxels": 1,
            "max_spheres": 1, "track_max_missed": 0, "background_dilate_voxels": 0,
            "min_obstacle_voxels": 1, "max_obstacle_spheres": 1, "support_min_voxels": 3,
        }  # fmt: skip
        for name, lo_ in counts.items():
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < lo_:
                raise InvalidConfig(src, name, f"must be an integer >= {lo_}, got {v!r}")
        for name in ("require_torso", "obstacles", "support_planes"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidConfig(
                    src, name, f"must be true or false, got {getattr(self, name)!r}"
                )
        if not (0 < self.background_min_fraction <= 1):
            raise InvalidConfig(
                src, "background_min_fraction",
                f"must be in (0, 1], got {self.background_min_fraction}",
            )  # fmt: skip
        if self.max_person_voxels < self.min_person_voxels:
            raise InvalidConfig(src, "max_person_voxels", "must be >= min_person_voxels")
        if self.cluster_gap_voxels not in (1, 2):
            raise InvalidConfig(
                src, "cluster_gap_voxels", f"must be 1 or 2, got {self.cluster_gap_voxels!r}"
            )
        if not (0 < self.split_saddle_ratio < 1):
            raise InvalidConfig(
                src, "split_saddle_ratio", f"must be in (0, 1), got {self.split_saddle_ratio}"
            )
        if not (0 < self.skin_min_fraction <= 1):
            raise InvalidConfig(
                src, "skin_min_fraction", f"must be in (0, 1], got {self.skin_min_fraction}"
            )
        for name in ("rg_angle_deg", "max_plane_tilt_deg", "support_max_tilt_deg"):
            v = getattr(self, name)
            if not (0 < v <= 90):
                raise InvalidConfig(src, name, f"must be in (0, 90] degrees, got {v}")

    # Derived values.

    @property
    def camera_position(self) -> FloatArray:
        """Camera centre in the base frame (m)."""
        return np.array(self.extrinsic[:3, 3])

    def replace(self, **changes: Any) -> PerceptionConfig:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "<dict>") -> PerceptionConfig:
        """Build from a mapping; ``extrinsic`` may be a 4×4 list or ``{translation, rpy}``.

        Raises:
            InvalidConfig: unknown keys, wrong types or values out of range.
        """
        if not isinstance(data, dict):
            raise InvalidConfig(source, "<root>", f"must be a mapping, got {type(data).__name__}")
        names = {f.name for f in dataclasses.fields(cls)} - {"source"}
        unknown = set(data) - names
        if unknown:
            raise InvalidConfig(source, sorted(unknown)[0], "unknown parameter")
        kw = dict(data)
        ext = kw.get("extrinsic")
        if isinstance(ext, dict):
            try:
                t = np.asarray(ext.get("translation", [0, 0, 0]), dtype=float).reshape(3)
                rpy = np.asarray(ext.get("rpy", [0, 0, 0]), dtype=float).reshape(3)
            except (TypeError, ValueError) as exc:
                raise InvalidConfig(source, "extrinsic", f"translation/rpy: {exc}") from None
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = _rpy(rpy), t
            kw["extrinsic"] = T
        try:
            for key in ("extrinsic", "workspace_min", "workspace_max"):
                if key in kw:
                    kw[key] = np.asarray(kw[key], dtype=float)
            return cls(**kw, source=source)
        except (TypeError, ValueError) as exc:
            raise InvalidConfig(source, "<root>", str(exc)) from None

    @classmethod
    def from_yaml(cls, path: str | Path) -> PerceptionConfig:
        """Load a YAML file (see the presets in ``hrc_perception/presets``)."""
        import yaml

        try:
            data = yaml.safe_load(Path(path).read_text())
        except OSError as exc:
            raise InvalidConfig(path, "<file>", f"cannot read: {exc.strerror}") from None
        except yaml.YAMLError as exc:
            raise InvalidConfig(path, "<file>", f"bad YAML: {exc}") from None
        return cls.from_dict(data or {}, source=str(path))


def _presets_dir() -> Path:
    # Next to this file rather than importlib.resources.files("hrc_perception"): run from the
    # repository root, the folder hrc_perception/ (no __init__) shadows the package as a
    # namespace package and resources.files() then points at the wrong directory.
    return Path(__file__).resolve().parent / "presets"


def preset_names() -> list[str]:
    """Names of the shipped presets (``hrc_perception/presets/NAME.yaml``)."""
    return sorted(p.stem for p in _presets_dir().glob("*.yaml"))


def load_config(name_or_path: str | Path) -> PerceptionConfig:
    """Load a shipped preset by name, or a YAML file by path."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return PerceptionConfig.from_yaml(p)
    if str(name_or_path) not in preset_names():
        raise InvalidConfig(name_or_path, "<name>", f"no such preset; have {preset_names()}")
    return PerceptionConfig.from_yaml(_presets_dir() / f"{name_or_path}.yaml")
