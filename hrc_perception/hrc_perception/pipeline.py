"""The perception pipeline: cloud → workspace crop → voxels → person clusters → plane + spheres.

Stages (thesis 3.2, reordered for speed; deviations are listed in ``hrc_perception/README.md``):
  1. crop: camera → base transform and the workspace box on the (strided) organized grid;
     optional self-filter (robot capsules) and background model (voxels seen in empty frames);
  2. voxelize (20 mm) — before clustering, not after it as in the thesis;
  3. cluster: 26-connected voxel components (Euclidean clustering), or Algorithm 3.1;
  4. seed: skin blobs confirmed by geometry (colour), or the largest cluster(s) (no colour);
  5. plane: MLESAC torso plane per person, normal toward the robot (base origin);
  6. spheres: repaired Algorithm 3.2 on the voxels in front of the plane, made conservative;
  7. track (:class:`Perception` only): ids and filtered velocities.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np
from hrc_kinematics._numba_cache import flush_stale_caches
from hrc_kinematics.obstacles import UNKNOWN_OBJECT, HumanModel, Plane, Seeding
from numpy.typing import NDArray

from hrc_perception.background import Background, BackgroundCounts
from hrc_perception.cloud import Cloud
from hrc_perception.config import PerceptionConfig
from hrc_perception.errors import InvalidCloud, InvalidRobotBody
from hrc_perception.plane import PlaneFit, fit_plane_mlesac, orient_toward
from hrc_perception.robot_filter import RobotBody, points_off_robot
from hrc_perception.segmentation import SkinBlob, region_grow, skin_blobs
from hrc_perception.skin import skin_mask
from hrc_perception.spheres import fit_spheres
from hrc_perception.split import split_by_columns
from hrc_perception.tracking import SphereTracker
from hrc_perception.voxels import VoxelGrid, components, grid_dims, voxel_ids, voxelize

__all__ = [
    "Background",
    "BackgroundCounts",
    "FrameDebug",
    "FrameResult",
    "Perception",
    "RobotBody",
    "crop_to_workspace",
    "learn_background",
    "perceive_frame",
]

FloatArray = NDArray[np.float64]
_UP = np.array([0.0, 0.0, 1.0])  # REP 103 base frame: z up


@dataclass(frozen=True)
class FrameDebug:
    """Intermediate results of one frame, for plots and tests (base frame, m).

    Attributes:
        points: (N, 3) foreground points in the workspace.
        skin: (N,) skin mask of those points, or None without colour.
        grid: their voxels.
        labels: (n,) cluster label per voxel.
        person: (n,) person index per voxel, -1 for none.
        plane_inlier: (n,) voxels inlying a torso plane.
        seed: (n,) voxels of accepted skin blobs.
        blobs: every skin blob with its verdict.
        visible_centers: (k, 3) sphere centres before the conservative push-back.
        n_valid: valid points in the (strided) input.
        dropped_voxels: voxels dropped by Algorithm 3.2 as small groups.
        pixel: (N,) flat index of each point in the strided grid (organized input), else -1.
        stride: the pixel stride used.
        split: voxel counts of the candidate parts cut from over-size clusters.
        oversize: indices of the people reported from a part bigger than
            ``max_person_voxels`` (merged people the split could not separate).
        robot_points: workspace points removed by the robot self-filter.
        obstacle: (n,) voxels given to unknown-object spheres.
        support: (n,) voxels explained by a fitted support plane (floor, table top, wall).
        background_points: workspace points removed by the background model.
    """

    points: FloatArray
    skin: NDArray[np.bool_] | None
    grid: VoxelGrid
    labels: NDArray[np.int64]
    person: NDArray[np.int64]
    plane_inlier: NDArray[np.bool_]
    seed: NDArray[np.bool_]
    blobs: tuple[SkinBlob, ...]
    visible_centers: FloatArray
    n_valid: int
    dropped_voxels: int
    pixel: NDArray[np.int64]
    stride: int
    split: tuple[int, ...] = ()
    oversize: tuple[int, ...] = ()
    robot_points: int = 0
    obstacle: NDArray[np.bool_] | None = None
    support: NDArray[np.bool_] | None = None
    background_points: int = 0


@dataclass(frozen=True)
class FrameResult:
    """One frame's model (ids 0..k-1, zero velocities: no tracking) and its debug data.

    ``person_of_sphere`` equals ``model.person``: the person index of each sphere, -1 for
    unknown objects.
    """

    model: HumanModel
    debug: FrameDebug
    person_of_sphere: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))


@numba.njit(cache=True)
def _crop_kernel(xyz, stride, T, lo, hi):  # type: ignore[no-untyped-def]  # pragma: no cover
    """One pass over the strided grid: transform, box test, gather (numba)."""
    h, w = xyz.shape[0], xyz.shape[1]
    hs, ws = (h + stride - 1) // stride, (w + stride - 1) // stride
    out = np.empty((hs * ws, 3))
    idx = np.empty(hs * ws, dtype=np.int64)
    n = 0
    n_valid = 0
    for r in range(hs):
        for c in range(ws):
            x = xyz[r * stride, c * stride, 0]
            y = xyz[r * stride, c * stride, 1]
            z = xyz[r * stride, c * stride, 2]
            if not (z > 0.0):  # NaN or no depth
                continue
            n_valid += 1
            pz = T[2, 0] * x + T[2, 1] * y + T[2, 2] * z + T[2, 3]
            if pz < lo[2] or pz > hi[2]:
                continue
            px = T[0, 0] * x + T[0, 1] * y + T[0, 2] * z + T[0, 3]
            if px < lo[0] or px > hi[0]:
                continue
            py = T[1, 0] * x + T[1, 1] * y + T[1, 2] * z + T[1, 3]
            if py < lo[1] or py > hi[1]:
                continue
            out[n, 0] = px
            out[n, 1] = py
            out[n, 2] = pz
            idx[n] = r * ws + c
            n += 1
    return out[:n], idx[:n], n_valid


def crop_to_workspace(
    cloud: Cloud, cfg: PerceptionConfig
) -> tuple[FloatArray, NDArray[np.uint8] | None, int, NDArray[np.int64]]:
    """Valid points inside the workspace box, in the base frame; (points, rgb, n_valid, index).

    Organized clouds are strided by ``cfg.pixel_stride`` (index arithmetic, no copy); ``index``
    is each point's flat index in the strided grid (unorganized: in the point list). One numba
    pass: 0.48 ms with the colour gather for a 640×480 frame at stride 2; numpy took 2.8 ms (strided copy,
    three transformed columns, masks, gathers; ``xyz @ R.T`` alone took 22 ms because BLAS
    sgemm is slow on NaN). Unorganized clouds (realsense2_camera's default: height 1, ~296k
    points at 640×480) have no grid to stride: the pass reads every ``pixel_stride²``-th point
    (a view, no copy): 0.3 ms for 296k points; capping the points per 10 mm cell in a dense
    count table (density-adaptive, "voxel-first") took 4–6 ms, its random table accesses
    missing the cache.
    """
    T = np.ascontiguousarray(cfg.extrinsic[:3])
    if cloud.organized:
        s = cfg.pixel_stride
        pts, idx, n_valid = _crop_kernel(cloud.xyz, s, T, cfg.workspace_min, cfg.workspace_max)
    else:
        # Every k-th point, k = pixel_stride²: the density a pixel stride gives an organized
        # cloud (realsense2_camera lists the valid pixels row by row), read in the same pass.
        k = cfg.pixel_stride**2
        xyz = cloud.xyz[None, ::k]
        pts, idx, n_valid = _crop_kernel(xyz, 1, T, cfg.workspace_min, cfg.workspace_max)
        idx = idx * k
    rgb = None
    if cloud.rgb is not None:
        if cloud.organized:
            w = cloud.xyz.shape[1]
            ws = (w + s - 1) // s
            full = (idx // ws) * s * w + (idx % ws) * s
            rgb = cloud.rgb.reshape(-1, 3)[full]
        else:
            rgb = cloud.rgb[idx]
    return pts, rgb, int(n_valid), idx


def learn_background(clouds: Sequence[Cloud], cfg: PerceptionConfig) -> Background:
    """The static scene from empty frames (see :mod:`hrc_perception.background`).

    Voxels occupied in ≥ ``background_min_fraction`` of them, dilated by
    ``background_dilate_voxels``.
    """
    counts = BackgroundCounts(cfg)
    for c in clouds:
        counts.add(frame_voxel_ids(c, cfg))
    return counts.model()


def frame_voxel_ids(cloud: Cloud, cfg: PerceptionConfig) -> NDArray[np.int64]:
    """Workspace voxel ids occupied by one cloud (for the background model)."""
    dims = grid_dims(cfg.workspace_min, cfg.workspace_max, cfg.voxel_size_m)
    p, _, _, _ = crop_to_workspace(cloud, cfg)
    return voxel_ids(p, cfg.workspace_min, cfg.voxel_size_m, dims)


def _split_oversize(
    groups: list[NDArray[np.int64]],
    grid: VoxelGrid,
    seed_vox: NDArray[np.bool_],
    mode: Seeding,
    cfg: PerceptionConfig,
) -> list[tuple[NDArray[np.int64], NDArray[np.int64] | None]]:
    """Person candidates, largest first: (voxels, the over-size cluster they were cut from).

    A cluster bigger than ``max_person_voxels`` is split into upright bodies (people touching
    each other merge into one cluster); with skin seeding only the parts holding a seed stay.
    Nothing is dropped for its size: a part that is still too big stays a candidate and must
    show a torso plane (at most ``max_torso_width_m`` wide over the whole cluster) to be
    reported. (Peeling wide planes off first and re-clustering the rest was tried: on the TUM
    desk it exposes the objects in front of the partition as torso-like parts, 34 of 40 seeds.)
    """
    out: list[tuple[NDArray[np.int64], NDArray[np.int64] | None]] = []
    for g in groups:
        if g.size <= cfg.max_person_voxels:
            if g.size >= cfg.min_person_voxels:
                out.append((g, None))
            continue
        parts = split_by_columns(
            grid.keys[g], cfg.voxel_size_m, smooth_m=cfg.split_smooth_m,
            min_separation_m=cfg.split_min_separation_m, saddle_ratio=cfg.split_saddle_ratio,
        )  # fmt: skip
        for p in parts:
            part = g[p]
            if part.size < cfg.min_person_voxels:
                continue
            if mode is Seeding.SKIN and not seed_vox[part].any():
                continue
            out.append((part, g))
    out.sort(key=lambda c: -c[0].size)
    return out


def _torso_plane(
    P: FloatArray,
    parent: FloatArray | None,
    cfg: PerceptionConfig,
    rng: np.random.Generator,
    hypotheses: FloatArray | None = None,
    robot: FloatArray | None = None,
) -> tuple[PlaneFit | None, bool]:
    """MLESAC torso plane of a candidate and whether it passes the torso tests.

    MLESAC is random: a plane that narrowly fails (five_people at stride 1, seed 0: the
    half-occluded blue shirt's plane spans 0.248 m < 0.25 m; 0.29–0.31 m with seeds 1–7) is
    fitted once more, so a person is dropped only when two independent fits both fail.
    ``parent``: the over-size cluster the candidate was cut from; its plane must then be at most
    ``max_torso_width_m`` wide over that whole cluster (else it is a wall the split cut up).
    ``hypotheses``: last frame's planes (fitted form) to keep unless beaten; ``robot``: where
    the robot is, a drawn plane nearer to it replaces them (:func:`fit_plane_mlesac`).
    """
    fit = None
    # Parts of split clusters get more hypotheses: the plane also decides "wall or torso".
    iterations = cfg.plane_iterations * (1 if parent is None else 4)
    for _ in range(2):
        fit = fit_plane_mlesac(
            P, cfg.plane_threshold_m, iterations, rng, up=_UP,
            max_tilt_deg=cfg.max_plane_tilt_deg, hypotheses=hypotheses,
            hypothesis_margin=cfg.plane_prior_margin_nats, toward=robot,
        )  # fmt: skip
        if (
            fit is None
            or int(fit.inliers.sum()) < cfg.min_plane_inliers
            or float(fit.extent.min()) < cfg.min_plane_extent_m
        ):
            continue
        if parent is not None and (
            _plane_width(parent, fit.normal, fit.offset, cfg) > cfg.max_torso_width_m
        ):
            continue
        return fit, True
    return fit, False


def _plane_width(
    points: FloatArray, normal: FloatArray, offset: float, cfg: PerceptionConfig
) -> float:
    """Horizontal 5–95 % spread (m) of the plane among ``points`` (base frame, z up).

    The larger of the spread of the given plane's inliers and that of the plane refitted (least
    squares, twice) to the points within two thresholds of it: a wall fitted on one of its parts
    is caught whole even when the part's plane is tilted a degree or two off the wall (TUM desk,
    stride 2: the partition's middle part measured 0.68 m instead of 0.92 m in 3 of 40 MLESAC
    seeds and passed as a torso).
    """
    n, o = np.asarray(normal, dtype=float), float(offset)
    width = _inlier_width(points, n, o, cfg)
    for _ in range(2):
        near = np.abs(points @ n + o) <= 2.0 * cfg.plane_threshold_m
        if int(near.sum()) < 3:
            return width
        q = points[near]
        mu = q.mean(axis=0)
        n_new = np.linalg.svd(q - mu, full_matrices=False)[2][2]
        n = n_new if n_new @ n >= 0 else -n_new
        o = -float(n @ mu)
    return max(width, _inlier_width(points, n, o, cfg))


def _inlier_width(
    points: FloatArray, normal: FloatArray, offset: float, cfg: PerceptionConfig
) -> float:
    """Horizontal 5–95 % spread (m) of the plane's inliers among ``points``."""
    inl = np.abs(points @ normal + offset) <= cfg.plane_threshold_m
    h = np.cross(_UP, normal)
    nh = float(np.linalg.norm(h))
    if nh < 1e-9 or inl.sum() < 2:
        return 0.0
    u = points[inl] @ (h / nh)
    lo, hi = np.percentile(u, [5.0, 95.0])
    return float(hi - lo)


def _obstacle_voxels(
    grid: VoxelGrid,
    labels: NDArray[np.int64],
    taken: NDArray[np.bool_],
    find_support: bool,
    cfg: PerceptionConfig,
    rng: np.random.Generator,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Foreground voxels that no person took and the static scene does not explain.

    Without a background model (``find_support``), the static scene is the workspace box (already
    cropped) plus the support planes fitted here: in every cluster of at least
    ``support_min_voxels``, up to three MLESAC planes within ``support_max_tilt_deg`` of
    horizontal (floor, table top) or vertical (wall, partition) whose inliers span at least
    ``support_min_extent_m`` both ways. What is left is re-clustered; components smaller than
    ``min_obstacle_voxels`` are noise. Returns (obstacle, support) masks over the voxels.
    """
    rest = ~taken
    support = np.zeros(grid.n, dtype=bool)
    if find_support and cfg.support_planes and rest.any():
        sizes = np.bincount(labels[rest], minlength=int(labels.max()) + 1)
        sin_t = np.sin(np.radians(cfg.support_max_tilt_deg))
        min_cells = cfg.support_min_extent_m / cfg.voxel_size_m
        for c in np.nonzero(sizes >= cfg.support_min_voxels)[0]:
            idx = np.nonzero(rest & (labels == c))[0]
            span = np.sort(np.ptp(grid.keys[idx], axis=0))
            if span[1] < min_cells:  # no plane 0.6 m × 0.6 m fits in its bounding box
                continue
            for _ in range(3):
                if idx.size < cfg.support_min_voxels:
                    break
                fit = fit_plane_mlesac(grid.centroids[idx], cfg.support_band_m, 64, rng)
                if fit is None:
                    break
                tilt = abs(float(fit.normal @ _UP))
                flat = tilt >= np.cos(np.radians(cfg.support_max_tilt_deg)) or tilt <= sin_t
                if not flat or float(fit.extent.min()) < cfg.support_min_extent_m:
                    break
                support[idx[fit.inliers]] = True
                idx = idx[~fit.inliers]
    obstacle = rest & ~support
    if obstacle.any():
        # Component sizes from the clusters; only clusters a support plane cut are re-clustered.
        lab = labels.copy()
        cut = np.unique(labels[support])
        if cut.size:
            sel = np.nonzero(obstacle & np.isin(labels, cut))[0]
            if sel.size:
                _, sub = components(grid.ids[sel], grid.dims, cfg.cluster_gap_voxels)
                lab[sel] = int(labels.max()) + 1 + sub
        size = np.bincount(lab[obstacle], minlength=int(lab.max()) + 1)
        obstacle &= size[lab] >= cfg.min_obstacle_voxels
    return obstacle, support


def _resolve_seeding(cloud: Cloud, cfg: PerceptionConfig) -> Seeding:
    if cfg.seeding == "auto":
        return Seeding.SKIN if cloud.has_colour else Seeding.GEOMETRY
    if cfg.seeding == "skin" and not cloud.has_colour:
        raise InvalidCloud("seeding 'skin' needs a coloured cloud; use 'auto' or 'geometry'")
    return Seeding(cfg.seeding)


def perceive_frame(
    cloud: Cloud,
    cfg: PerceptionConfig,
    *,
    background: Background | None = None,
    robot_segments: FloatArray | None = None,
    robot_radii: FloatArray | None = None,
    robot_margin_m: float | None = None,
    seed: int = 0,
    robot: RobotBody | None = None,
    priors: FloatArray | None = None,
    plane_priors: Sequence[Plane] = (),
) -> FrameResult:
    """Run stages 1–6 on one cloud (pure: same inputs, same output).

    Args:
        cloud: the camera cloud.
        cfg: parameters.
        background: voxels to ignore (from :func:`learn_background`).
        robot_segments: (m, 2, 3) robot capsule end points in the base frame (self-filter;
            older form of ``robot``).
        robot_radii: (m,) capsule radii; points within radius + margin are removed.
        robot_margin_m: self-filter margin (m) for ``robot_segments``; default
            ``cfg.robot_margin_m``.
        seed: seed of the MLESAC sampler.
        robot: the robot's inflated link capsules (:class:`RobotBody`, e.g.
            ``RobotBody.from_state(robot.state(q))``); its points are removed before anything.
        priors: (m, 3) visible sphere centres of the previous frame, predicted to this one;
            Algorithm 3.2 starts from them first (steady spheres, see :func:`fit_spheres`).
        plane_priors: the previous frame's published torso planes; MLESAC scores them beside
            its random hypotheses and keeps one unless a drawn plane fits better (steady plane).

    Returns:
        The model (ids 0..k-1, zero velocities) and the debug data.

    Raises:
        InvalidCloud: bad cloud or a background from another grid.
        InvalidRobotBody: bad robot capsules.
    """
    clock = time.perf_counter
    tm: dict[str, float] = {}
    t0 = clock()
    mode = _resolve_seeding(cloud, cfg)
    pts, rgb, n_valid, pix = crop_to_workspace(cloud, cfg)
    if robot is None and robot_segments is not None:
        if robot_radii is None:
            raise InvalidRobotBody("robot_segments given without robot_radii")
        margin = cfg.robot_margin_m if robot_margin_m is None else robot_margin_m
        robot = RobotBody.from_arrays(robot_segments, robot_radii, margin)
    n_robot = 0
    if robot is not None and pts.shape[0]:
        far = points_off_robot(pts, robot)
        n_robot = int(pts.shape[0] - far.sum())
        pts, pix = pts[far], pix[far]
        rgb = None if rgb is None else rgb[far]
    t1 = clock()
    tm["crop"] = t1 - t0
    grid = voxelize(pts, cfg.workspace_min, cfg.workspace_max, cfg.voxel_size_m)
    n_background = 0
    if background is not None and grid.n:
        why = background.mismatch(cfg)
        if why is not None:
            raise InvalidCloud(f"background model does not fit the config: {why}")
        pos = np.searchsorted(background.ids, grid.ids)
        pos = np.minimum(pos, max(background.ids.shape[0] - 1, 0))
        is_bg = (
            background.ids[pos] == grid.ids
            if background.ids.size
            else np.zeros(grid.n, dtype=bool)
        )
        if is_bg.any():
            keep_pts = ~is_bg[grid.point_voxel]
            n_background = int(pts.shape[0] - keep_pts.sum())
            pts, pix = pts[keep_pts], pix[keep_pts]
            rgb = None if rgb is None else rgb[keep_pts]
            grid = voxelize(pts, cfg.workspace_min, cfg.workspace_max, cfg.voxel_size_m)
    t2 = clock()
    tm["voxelize"] = t2 - t1
    skin_pts = None
    skin_vox = np.zeros(grid.n, dtype=bool)
    if mode is Seeding.SKIN and grid.n:
        skin_pts = skin_mask(rgb, cfg.cb_range, cfg.cr_range)
        frac = np.bincount(grid.point_voxel, weights=skin_pts, minlength=grid.n) / grid.counts
        skin_vox = frac >= cfg.skin_min_fraction
    t3 = clock()
    tm["skin"] = t3 - t2
    _, labels = components(grid.ids, grid.dims, cfg.cluster_gap_voxels)
    sizes = np.bincount(labels, minlength=1) if grid.n else np.zeros(0, dtype=np.int64)
    t4 = clock()
    tm["cluster"] = t4 - t3
    person = np.full(grid.n, -1, dtype=np.int64)
    seed_vox = np.zeros(grid.n, dtype=bool)
    blobs: list[SkinBlob] = []
    people: list[NDArray[np.int64]] = []
    groups: list[NDArray[np.int64]] = []
    cands: list[tuple[NDArray[np.int64], NDArray[np.int64] | None]] = []
    rng = np.random.default_rng(seed)
    if grid.n:
        big = sizes >= max(cfg.min_person_voxels, cfg.min_cluster_voxels)
        if mode is Seeding.SKIN:
            blobs = skin_blobs(
                grid.ids, grid.dims, grid.centroids, skin_vox & big[labels],
                gap=cfg.cluster_gap_voxels, min_voxels=cfg.min_skin_voxels,
                max_extent_m=cfg.max_skin_extent_m, min_thickness_m=cfg.min_skin_thickness_m,
            )  # fmt: skip
            for b in blobs:
                if b.accepted:
                    seed_vox[b.voxels] = True
            if cfg.segmentation == "region_growing" and seed_vox.any():
                region = region_grow(
                    grid.centroids, np.nonzero(seed_vox)[0], k=cfg.rg_k,
                    angle_deg=cfg.rg_angle_deg, curvature=cfg.rg_curvature,
                    max_link_m=(cfg.cluster_gap_voxels + 1) * cfg.voxel_size_m * np.sqrt(3),
                )  # fmt: skip
                # One region per cluster it started in; the clusters keep people apart.
                cand = np.unique(labels[seed_vox])
                groups = [np.nonzero(region & (labels == c))[0] for c in cand]
            else:
                cand = np.unique(labels[seed_vox])
                groups = [np.nonzero(labels == c)[0] for c in cand]
        else:
            cand = np.nonzero(big)[0]
            groups = [np.nonzero(labels == c)[0] for c in cand]
        cands = _split_oversize(groups, grid, seed_vox, mode, cfg)
    t5 = clock()
    tm["seed"] = t5 - t4
    robot = np.zeros(3)
    plane_inl = np.zeros(grid.n, dtype=bool)
    planes: list[Plane] = []
    sphere_sets: list[tuple[FloatArray, FloatArray, FloatArray, int]] = []
    oversize: list[int] = []
    t_plane = 0.0
    # Published planes sit plane_tolerance_m + sphere_margin_m toward the robot of the fitted
    # ones: the points left to the plane (within plane_tolerance_m in front of the fitted one)
    # are then at least the spheres' margin behind it, as a sphere's points are inside it.
    shift = cfg.plane_tolerance_m + cfg.sphere_margin_m
    prior_h = np.array([[*pl.normal, pl.offset + shift] for pl in plane_priors]).reshape(-1, 4)
    for g, parent in cands:
        if len(people) >= cfg.max_people:
            break
        ta = clock()
        P = grid.centroids[g]
        fit, torso = _torso_plane(
            P, None if parent is None else grid.centroids[parent], cfg, rng, prior_h, robot
        )
        big = g.size > cfg.max_person_voxels
        if not torso and (cfg.require_torso or big):
            t_plane += clock() - ta
            continue  # a skin-coloured object on the table, a wall, not a person
        person[g] = len(people)
        if big:
            oversize.append(len(people))
        people.append(g)
        if torso:
            assert fit is not None
            n, d = orient_toward(fit.normal, fit.offset, robot)
            planes.append(Plane(n, d - shift, int(fit.inliers.sum())))
            plane_inl[g[fit.inliers]] = True
            s = P @ n + d
            front = s > cfg.plane_tolerance_m
            Q, prio = P[front], s[front]
        else:
            Q, prio = P, -np.linalg.norm(P - robot, axis=1)
        tb = clock()
        t_plane += tb - ta
        # Over-size people (merged, not split) get proportionally more spheres.
        cap = cfg.max_spheres * max(1, -(-g.size // cfg.max_person_voxels))
        sf = fit_spheres(
            Q, prio, cfg.camera_position, radius=cfg.sphere_radius_m,
            min_points=cfg.sphere_min_voxels, limb_radius=cfg.limb_radius_m,
            margin=cfg.sphere_margin_m, max_spheres=cap, priors=priors,
        )  # fmt: skip
        sphere_sets.append((sf.centers, sf.radii, sf.visible_centers, sf.dropped, len(people) - 1))
        tm["spheres"] = tm.get("spheres", 0.0) + clock() - tb
    tm["plane"] = t_plane
    tm.setdefault("spheres", 0.0)
    tc = clock()
    obstacle = np.zeros(grid.n, dtype=bool)
    support = np.zeros(grid.n, dtype=bool)
    if cfg.obstacles and grid.n:
        obstacle, support = _obstacle_voxels(
            grid, labels, person >= 0, background is None, cfg, rng
        )
        if obstacle.any():
            Q = grid.centroids[obstacle]
            sf = fit_spheres(
                Q, -np.linalg.norm(Q - robot, axis=1), cfg.camera_position,
                radius=cfg.sphere_radius_m, min_points=1, limb_radius=cfg.limb_radius_m,
                margin=cfg.sphere_margin_m, max_spheres=cfg.max_obstacle_spheres, priors=priors,
            )  # fmt: skip
            sphere_sets.append(
                (sf.centers, sf.radii, sf.visible_centers, sf.dropped, UNKNOWN_OBJECT)
            )
    tm["obstacles"] = clock() - tc
    if sphere_sets:
        centers = np.concatenate([s[0] for s in sphere_sets])
        radii = np.concatenate([s[1] for s in sphere_sets])
        vis = np.concatenate([s[2] for s in sphere_sets])
        owner = np.concatenate([np.full(s[0].shape[0], s[4]) for s in sphere_sets])
        dropped = sum(s[3] for s in sphere_sets)
    else:
        centers, radii, vis = np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3))
        owner, dropped = np.zeros(0, dtype=np.int64), 0
    tm["total"] = clock() - t0
    found = Seeding.NONE if not people else mode
    model = HumanModel(
        centers=centers, radii=radii, planes=tuple(planes), stamp=cloud.stamp,
        frame=cfg.base_frame, seeding=found, timings_s=tm, person=owner,
    )  # fmt: skip
    debug = FrameDebug(
        pts, skin_pts, grid, labels, person, plane_inl, seed_vox, tuple(blobs), vis, n_valid,
        dropped, pix if cloud.organized else np.full(pts.shape[0], -1), cfg.pixel_stride,
        tuple(int(g.size) for g, parent in cands if parent is not None), tuple(oversize),
        n_robot, obstacle, support, n_background,
    )  # fmt: skip
    return FrameResult(model, debug, owner.astype(np.int64))


class Perception:
    """Stateful front door: :func:`perceive_frame` plus sphere tracking (ids, velocities).

    Attributes:
        config: the parameters.
        background: the static scene removed from every frame (None: no background model; the
            workspace box and fitted support planes are then the static scene).
        last: the previous frame's :class:`FrameResult` (for plots and diagnostics).
        learning: frames still to be learned into the background (0: not learning).
    """

    def __init__(
        self,
        config: PerceptionConfig,
        background: Background | None = None,
        *,
        learn_background_frames: int = 0,
        steady_spheres: bool = True,
    ) -> None:
        """Set up; optionally learn the background from the first frames.

        ``learn_background_frames`` > 0: learn the background from the first frames (the
        workspace must be empty then; those frames are still processed, without a model).
        ``steady_spheres``: seed each frame's spheres at the last frame's (predicted) centres
        and offer MLESAC the last frame's torso planes (``plane_prior_margin_nats``). Off: every
        frame is fitted afresh, as in the thesis.
        """
        self.config = config
        if background is not None:
            why = background.mismatch(config)
            if why is not None:
                raise InvalidCloud(f"background model does not fit the config: {why}")
        self.background = background
        self.tracker = SphereTracker(
            config.track_gate_m, config.track_max_missed, config.track_meas_noise_m,
            config.track_accel_noise,
        )  # fmt: skip
        self.last: FrameResult | None = None
        self.robot: RobotBody | None = None
        self.steady_spheres = steady_spheres
        self.learning = int(learn_background_frames)
        self._counts = BackgroundCounts(config) if self.learning > 0 else None
        self._frame = 0

    def reset(self) -> None:
        """Forget the tracks."""
        self.tracker.reset()
        self.last = None

    def set_robot(self, body: RobotBody | None) -> None:
        """Use these robot capsules in the self-filter of every later frame (None: no filter)."""
        self.robot = body

    def set_robot_state(self, state: Any, stamp: float | None = None) -> RobotBody:
        """Self-filter with the capsules of ``hrc_kinematics`` ``robot.state(q)`` (latest q).

        The capsules are inflated by ``config.robot_margin_m``; returns the body now in use.
        """
        body = RobotBody.from_state(state, self.config.robot_margin_m, stamp)
        self.robot = body
        return body

    def _priors(self, stamp: float) -> FloatArray | None:
        """Last frame's visible centres, predicted to ``stamp`` with the tracked velocities.

        Slow velocities are damped (``prior_speed_deadband_m_s``): predicting with a standing
        person's velocity noise moved the priors, the spheres followed and read as motion
        (10 standing-person cases: sphere speed p90 median 0.061 → 0.038 m/s, worst 0.103 →
        0.06; a reaching hand's tracked velocity error unchanged at 0.2–1.0 m/s).
        """
        last = self.last
        if not self.steady_spheres or last is None or not last.model.n_spheres:
            return None
        dt = float(np.clip(stamp - last.model.stamp, 0.0, 0.2))
        v = last.model.velocities
        v0 = self.config.prior_speed_deadband_m_s
        s2 = np.sum(v * v, axis=1, keepdims=True)
        gain = s2 / np.maximum(s2 + v0 * v0, 1e-12)
        return last.debug.visible_centers + v * gain * dt

    def _plane_priors(self) -> tuple[Plane, ...]:
        """Last frame's torso planes (steady spheres on): MLESAC keeps one unless beaten."""
        last = self.last
        if not self.steady_spheres or last is None:
            return ()
        return tuple(last.model.planes)

    def process(
        self,
        cloud: Cloud,
        *,
        robot_segments: FloatArray | None = None,
        robot_radii: FloatArray | None = None,
        robot: RobotBody | None = None,
    ) -> HumanModel:
        """One frame → the tracked human model (base frame, m, m/s); stamp from the cloud.

        The self-filter uses ``robot`` (or ``robot_segments`` / ``robot_radii``) when given,
        else the body from the last :meth:`set_robot` / :meth:`set_robot_state`.
        """
        if robot is None and robot_segments is None:
            robot = self.robot
        res = perceive_frame(
            cloud, self.config, background=self.background, robot_segments=robot_segments,
            robot_radii=robot_radii, seed=self._frame, robot=robot,
            priors=self._priors(cloud.stamp), plane_priors=self._plane_priors(),
        )  # fmt: skip
        self._frame += 1
        if self._counts is not None:
            self._counts.add(res.debug.grid.ids)
            self.learning -= 1
            if self.learning <= 0:
                self.background, self._counts, self.learning = self._counts.model(), None, 0
        t0 = time.perf_counter()
        tr = self.tracker.update(res.model.centers, cloud.stamp)
        tm = dict(res.model.timings_s)
        tm["track"] = time.perf_counter() - t0
        tm["total"] += tm["track"]
        m = res.model
        model = HumanModel(
            centers=m.centers, radii=m.radii, velocities=tr.velocities, ids=tr.ids,
            planes=m.planes, stamp=m.stamp, frame=m.frame, seeding=m.seeding, timings_s=tm,
            person=m.person,
        )  # fmt: skip
        self.last = FrameResult(model, res.debug, res.person_of_sphere)
        return model


flush_stale_caches(__name__)  # numba checks only this file (hrc_kinematics._numba_cache)
