"""A picture of one frame a person can check by eye (matplotlib Agg; open3d cannot render here).

Three panels: the colour image with the person's pixels tinted and the spheres projected; a top
view and a side view of the workspace points coloured by stage (grey: foreground, blue: other
clusters, green: person, orange: torso-plane inliers, red: accepted skin seeds), with the spheres
as circles and the torso planes as lines.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hrc_perception.cloud import Cloud
from hrc_perception.config import PerceptionConfig
from hrc_perception.pipeline import FrameResult

__all__ = ["plot_frame"]


def _stage_colours(res: FrameResult) -> NDArray[np.float64]:
    d = res.debug
    vox_col = np.tile([0.75, 0.75, 0.75], (d.grid.n, 1))
    if d.grid.n:
        sizes = np.bincount(d.labels)
        vox_col[sizes[d.labels] >= 20] = [0.45, 0.6, 0.95]
    vox_col[d.person >= 0] = [0.2, 0.7, 0.3]
    vox_col[d.plane_inlier] = [1.0, 0.6, 0.1]
    vox_col[d.seed] = [0.85, 0.1, 0.1]
    return vox_col


def _fit_pinhole(xyz: NDArray[np.floating]) -> tuple[float, float, float, float] | None:
    """Recover fx, cx, fy, cy from an organized cloud (u = fx·x/z + cx) by least squares."""
    h, w = xyz.shape[:2]
    v, u = np.mgrid[0:h, 0:w]
    z = xyz[..., 2]
    ok = np.isfinite(z) & (z > 0)
    if ok.sum() < 100:
        return None
    a = xyz[..., 0][ok] / z[ok]
    b = xyz[..., 1][ok] / z[ok]
    fx, cx = np.polyfit(a, u[ok], 1)
    fy, cy = np.polyfit(b, v[ok], 1)
    return float(fx), float(cx), float(fy), float(cy)


def plot_frame(
    res: FrameResult, cloud: Cloud, cfg: PerceptionConfig, path: str | Path, title: str = ""
) -> None:
    """Draw the frame's stages, torso planes and spheres into a PNG at ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    m, d = res.model, res.debug
    col = _stage_colours(res)[d.grid.point_voxel] if d.grid.n else np.zeros((0, 3))
    has_img = cloud.organized
    n_pan = 3 if has_img else 2
    fig, axes = plt.subplots(1, n_pan, figsize=(6.2 * n_pan, 5.6))
    axes = list(np.atleast_1d(axes))
    if has_img:
        ax = axes.pop(0)
        h, w = cloud.xyz.shape[:2]
        img = (
            cloud.rgb.astype(float) / 255
            if cloud.rgb is not None
            else np.repeat(
                np.nan_to_num(cloud.xyz[..., 2:3]) / max(np.nanmax(cloud.xyz[..., 2]), 1e-6),
                3,
                axis=2,
            )
        )
        img = img.copy()
        s = d.stride
        ws = (w + s - 1) // s
        on = d.person[d.grid.point_voxel] >= 0 if d.grid.n else np.zeros(0, bool)
        if on.any() and d.pixel[0] >= 0:
            rows, cols_ = (d.pixel[on] // ws) * s, (d.pixel[on] % ws) * s
            for dr in range(s):
                for dc in range(s):
                    rr, cc = np.minimum(rows + dr, h - 1), np.minimum(cols_ + dc, w - 1)
                    img[rr, cc] = 0.5 * img[rr, cc] + 0.5 * np.array([0.2, 0.9, 0.3])
        ax.imshow(np.clip(img, 0, 1))
        K = _fit_pinhole(cloud.xyz)
        if K is not None and m.n_spheres:
            fx, cx, fy, cy = K
            Tinv = np.linalg.inv(cfg.extrinsic)
            pc = m.centers @ Tinv[:3, :3].T + Tinv[:3, 3]
            for c, r in zip(pc, m.radii, strict=True):
                if c[2] <= 0:
                    continue
                ax.add_patch(
                    Circle((fx * c[0] / c[2] + cx, fy * c[1] / c[2] + cy), fx * r / c[2],
                           fill=False, color="red", lw=1.2)
                )  # fmt: skip
        ax.set_title("colour, person pixels (green), spheres (red)")
        ax.set_axis_off()
    lo, hi = cfg.workspace_min, cfg.workspace_max
    for ax, (i, j), name in zip(
        axes, ((1, 0), (0, 2)), ("top view (y, x)", "side view (x, z)"), strict=True
    ):
        step = max(1, d.points.shape[0] // 20000)
        ax.scatter(d.points[::step, i], d.points[::step, j], c=col[::step], s=1.0, lw=0)
        for c, r in zip(m.centers, m.radii, strict=True):
            ax.add_patch(Circle((c[i], c[j]), r, fill=False, color="red", lw=1.0))
        for pl in m.planes:
            # Trace of the plane in this view through the inlier centroid region.
            n = pl.normal
            t = np.linspace(-1, 1, 2)
            p0 = -pl.offset * n
            dirn = np.cross(n, np.eye(3)[3 - i - j]) if i != j else n
            if np.linalg.norm(dirn) < 1e-6:
                continue
            dirn = dirn / np.linalg.norm(dirn)
            # Pick the point of the plane nearest to the person's voxels for a short segment.
            near = d.plane_inlier & (np.abs(d.grid.centroids @ n + pl.offset) < 0.08)
            anchor = d.grid.centroids[near].mean(axis=0) if near.any() else p0
            anchor = anchor - (anchor @ n + pl.offset) * n
            seg = anchor + 0.35 * np.outer(t, dirn)
            ax.plot(seg[:, i], seg[:, j], color="darkorange", lw=2.5)
            ax.arrow(
                anchor[i], anchor[j], 0.15 * n[i], 0.15 * n[j], color="darkorange", width=0.005
            )
        ax.set_xlim(lo[i], hi[i])
        ax.set_ylim(lo[j], hi[j])
        if i == 1:
            ax.invert_xaxis()
        ax.set_aspect("equal")
        ax.set_xlabel("xyz"[i] + " (m)")
        ax.set_ylabel("xyz"[j] + " (m)")
        ax.set_title(name + ", base frame")
        ax.grid(True, lw=0.3)
    tm = m.timings_s
    fig.suptitle(
        f"{title}  seeding={m.seeding.value}  planes={len(m.planes)}  spheres={m.n_spheres}  "
        f"total {tm.get('total', 0) * 1e3:.1f} ms",
        fontsize=11,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
