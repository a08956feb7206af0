"""A picture of a frame to check by eye: colour, depth with holes, skin rule, 3-D cloud + truth."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hrc_sim.camera.colours import is_skin_ycbcr
from hrc_sim.camera.errors import CameraError
from hrc_sim.camera.render import Frame

__all__ = ["plot_frames"]


def plot_frames(frames: Sequence[Frame], path: str | Path, *, max_points: int = 20000) -> Path:
    """Save a preview PNG: one row per frame (RGB, depth, skin rule, 3-D view in the base frame)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not frames:
        raise CameraError("plot_frames needs at least one frame")
    rows = len(frames)
    fig = plt.figure(figsize=(22, 5.0 * rows))
    for r, f in enumerate(frames):
        ax = fig.add_subplot(rows, 4, 4 * r + 1)
        ax.imshow(f.rgb)
        ax.set_title(f"RGB  t = {f.stamp:.2f} s")
        ax.axis("off")
        ax = fig.add_subplot(rows, 4, 4 * r + 2)
        d = np.ma.masked_invalid(f.depth_m)
        cmap = matplotlib.colormaps["viridis"].with_extremes(bad="white")
        im = ax.imshow(d, cmap=cmap)
        fig.colorbar(im, ax=ax, fraction=0.035, label="depth (m)")
        ax.set_title(f"depth, holes white ({100 * (1 - f.valid.mean()):.1f} % invalid)")
        ax.axis("off")
        ax = fig.add_subplot(rows, 4, 4 * r + 3)
        skin_rule = is_skin_ycbcr(f.rgb)
        overlay = (0.35 * f.rgb).astype(np.uint8)
        overlay[skin_rule & f.skin_mask] = (255, 160, 0)  # rule says skin, truth skin
        overlay[skin_rule & ~f.skin_mask] = (255, 0, 255)  # rule says skin, truth not
        overlay[~skin_rule & f.skin_mask] = (0, 200, 255)  # missed skin
        ax.imshow(overlay)
        ax.set_title("YCbCr rule: orange hit, magenta false, cyan missed")
        ax.axis("off")
        ax = fig.add_subplot(rows, 4, 4 * r + 4, projection="3d")
        pts, rgb = f.points_base()
        if len(pts) > max_points:
            idx = np.random.default_rng(0).choice(len(pts), max_points, replace=False)
            pts, rgb = pts[idx], rgb[idx]
        lo, hi = np.array([-0.4, -0.8, -0.05]), np.array([1.2, 0.8, 1.1])
        near = np.all((pts >= lo) & (pts <= hi), axis=1)
        ax.scatter(*pts[near].T, c=rgb[near] / 255.0, s=0.6, depthshade=False)
        for c in f.truth:
            if c.name.endswith("leg"):
                continue
            ax.plot(*np.stack([c.a, c.b]).T, color="k", lw=1.0)
            speed = float(np.linalg.norm(c.velocity_b))
            if speed > 0.05:
                ax.quiver(*c.b, *(0.3 * c.velocity_b), color="r", lw=1.5)
        for p in f.truth_planes:
            c0 = -p.offset * p.normal  # closest plane point to the origin
            ax.quiver(*c0, *(0.2 * p.normal), color="b", lw=2)
        ax.scatter([0], [0], [0], c="k", marker="^", s=60)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(tuple(hi - lo))
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.view_init(elev=20, azim=-125)
        ax.set_title("base frame: truth (k), ċ (r), torso n (b)")
    fig.tight_layout()
    p = Path(path)
    try:
        fig.savefig(p, dpi=70)
    except OSError as e:
        raise CameraError(f"cannot write {p}: {e.strerror}") from None
    finally:
        plt.close(fig)
    return p
