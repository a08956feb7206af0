"""Union of spheres on the points in front of the torso plane (thesis Algorithm 3.2, repaired).

As printed, Algorithm 3.2 never removes the points a sphere covers, so ``d_max`` never falls and
the outer loop repeats the same sphere forever; it also stops at the first small group
(``n_current <= N_min → break``), leaving the rest of the arm bare. Here every iteration removes the
points inside the new sphere (at least the seed itself), so the loop ends after at most N
iterations, and a small group is dropped as noise and the loop goes on.

Conservative radii: the camera sees only the front surface of a limb. Each sphere's centre is
pushed back along the viewing ray by the assumed limb radius ``r_l`` and its radius is the
largest seed-to-point distance ``r_v`` plus ``r_l`` plus a margin. A limb of radius ≤ r_l whose
front surface lies within r_v of the old centre then lies within ``r_v + r_l`` of the new one
(front point f, back point ≈ f + 2 r_l·ray: |f + 2 r_l·ray − (c + r_l·ray)| ≤ |f − c| + r_l).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["SphereFit", "fit_spheres"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SphereFit:
    """Spheres fitted to one point set.

    Attributes:
        centers: (k, 3) conservative centres (m).
        radii: (k,) conservative radii (m).
        visible_centers: (k, 3) mean-shift centres on the visible surface, before the push-back.
        support: (k,) points covered by each sphere.
        dropped: points discarded as groups smaller than ``min_points``.
    """

    centers: FloatArray
    radii: FloatArray
    visible_centers: FloatArray
    support: NDArray[np.int64]
    dropped: int


def fit_spheres(
    points: FloatArray,
    priority: FloatArray,
    camera: FloatArray,
    *,
    radius: float,
    min_points: int,
    limb_radius: float,
    margin: float,
    max_spheres: int,
    mean_shift_steps: int = 8,
) -> SphereFit:
    """Cover (N, 3) points with spheres, most dangerous points first (thesis Algorithm 3.2).

    Args:
        points: (N, 3) voxel centroids to cover (m), e.g. those in front of the torso plane.
        priority: (N,) seed order, largest first (thesis: distance in front of the plane).
        camera: (3,) camera centre in the same frame, for the viewing rays.
        radius: R_s, the mean-shift neighbourhood radius (m).
        min_points: N_min; groups with fewer points get no sphere (dropped as noise).
        limb_radius: assumed limb radius behind the visible surface (m).
        margin: added to every radius (m).
        max_spheres: stop after this many spheres.
        mean_shift_steps: cap on mean-shift iterations per sphere.
    """
    n = points.shape[0]
    remaining = np.ones(n, dtype=bool)
    order = np.argsort(-priority, kind="stable")
    vis, radii, support = [], [], []
    dropped = 0
    r2 = radius * radius
    cursor = 0
    while len(vis) < max_spheres:
        while cursor < n and not remaining[order[cursor]]:
            cursor += 1
        if cursor >= n:
            break
        seed_i = order[cursor]
        seed = points[seed_i]
        rem_idx = np.nonzero(remaining)[0]
        q = points[rem_idx]
        c = seed
        inside = np.zeros(rem_idx.shape[0], dtype=bool)
        n_prev = 0
        for _ in range(mean_shift_steps):
            inside_new = ((q - c) ** 2).sum(axis=1) <= r2
            n_cur = int(inside_new.sum())
            if n_cur <= n_prev:  # thesis: stop when the count stops growing
                break
            c_new = q[inside_new].mean(axis=0)
            if float(((seed - c_new) ** 2).sum()) > r2:  # thesis: the seed must stay inside
                break
            inside, n_prev, c = inside_new, n_cur, c_new
        if n_prev == 0:  # the seed alone (cannot happen with r > 0, kept for safety)
            inside = np.zeros(rem_idx.shape[0], dtype=bool)
        inside[np.searchsorted(rem_idx, seed_i)] = True  # progress is guaranteed
        covered = rem_idx[inside]
        remaining[covered] = False
        if covered.shape[0] < min_points:
            dropped += int(covered.shape[0])
            continue
        r_vis = float(np.sqrt(((points[covered] - c) ** 2).sum(axis=1).max()))
        vis.append(c)
        radii.append(r_vis)
        support.append(covered.shape[0])
    if not vis:
        z3 = np.zeros((0, 3))
        return SphereFit(z3, np.zeros(0), z3, np.zeros(0, dtype=np.int64), dropped)
    vis_c = np.array(vis)
    ray = vis_c - camera
    ray /= np.maximum(np.linalg.norm(ray, axis=1, keepdims=True), 1e-9)
    centers = vis_c + limb_radius * ray
    r = np.array(radii) + limb_radius + margin
    return SphereFit(centers, r, vis_c, np.array(support, dtype=np.int64), dropped)
