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

import numba
import numpy as np
from hrc_kinematics._numba_cache import flush_stale_caches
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


@numba.njit(cache=True)
def _shift(points, remaining, start, r2, steps):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Mean shift from ``start`` over the remaining points; (centre, count inside)."""
    n = points.shape[0]
    c = start.copy()
    n_prev = 0
    for _ in range(steps):
        s = np.zeros(3)
        k = 0
        for i in range(n):
            if not remaining[i]:
                continue
            d = 0.0
            for a in range(3):
                e = points[i, a] - c[a]
                d += e * e
            if d <= r2:
                k += 1
                for a in range(3):
                    s[a] += points[i, a]
        if k <= n_prev:  # thesis: stop when the count stops growing
            break
        c_new = s / k
        d0 = 0.0
        for a in range(3):
            e = start[a] - c_new[a]
            d0 += e * e
        if d0 > r2:  # thesis: the seed must stay inside
            break
        c, n_prev = c_new, k
    return c, n_prev


@numba.njit(cache=True)
def _take(points, remaining, c, r2, covered):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Mark the remaining points within r of c as covered; (count, largest distance)."""
    k = 0
    dmax = 0.0
    for i in range(points.shape[0]):
        if not remaining[i]:
            continue
        d = 0.0
        for a in range(3):
            e = points[i, a] - c[a]
            d += e * e
        if d <= r2:
            covered[k] = i
            k += 1
            dmax = max(dmax, d)
    return k, dmax


@numba.njit(cache=True)
def _cover(points, order, priors, r2, min_points, max_spheres, steps, lloyd_steps, claim):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Algorithm 3.2 (repaired), priors first; numba (the numpy loop took ~0.3 ms a sphere)."""
    n = points.shape[0]
    remaining = np.ones(n, dtype=np.bool_)
    vis = np.zeros((max_spheres, 3))
    radii = np.zeros(max_spheres)
    support = np.zeros(max_spheres, dtype=np.int64)
    covered = np.empty(n, dtype=np.int64)
    k = 0
    dropped = 0
    n_left = n
    # Priors: each claims the points nearest to it within r (a Voronoi cell); the sphere sits at
    # the mean of its cell. Across frames this is Lloyd's k-means iteration: on a still person it
    # settles, on a moving limb the cells follow the points. Points no prior claims are covered
    # by the loop below, as in the thesis.
    m_pri = priors.shape[0]
    keep = np.ones(m_pri, dtype=np.bool_)
    for j in range(m_pri):  # a prior on top of an earlier one adds nothing
        for i in range(j):
            if keep[i]:
                e = priors[i] - priors[j]
                if e[0] * e[0] + e[1] * e[1] + e[2] * e[2] < 0.25 * r2:
                    keep[j] = False
                    break
    cen = priors.copy()
    claim2 = r2 * claim * claim
    owner = np.full(n, -1, dtype=np.int64)
    sums = np.zeros((m_pri, 3))
    cnt = np.zeros(m_pri, dtype=np.int64)
    for _ in range(lloyd_steps if m_pri else 0):
        for i in range(n):
            best = claim2
            owner[i] = -1
            for j in range(m_pri):
                if not keep[j]:
                    continue
                d = 0.0
                for a in range(3):
                    e = points[i, a] - cen[j, a]
                    d += e * e
                if d <= best:
                    best = d
                    owner[i] = j
        sums[:] = 0.0
        cnt[:] = 0
        for i in range(n):
            j = owner[i]
            if j >= 0:
                cnt[j] += 1
                for a in range(3):
                    sums[j, a] += points[i, a]
        for j in range(m_pri):
            if cnt[j] > 0:
                cen[j] = sums[j] / cnt[j]
    slot = np.full(m_pri, -1, dtype=np.int64)
    for j in range(m_pri):
        if k >= max_spheres:
            break
        if cnt[j] >= min_points:
            slot[j] = k
            vis[k] = cen[j]
            support[k] = cnt[j]
            k += 1
    d2max = np.zeros(max_spheres)
    for i in range(n):
        j = owner[i]
        if j >= 0 and slot[j] >= 0:
            q = slot[j]
            remaining[i] = False
            n_left -= 1
            d = 0.0
            for a in range(3):
                e = points[i, a] - vis[q, a]
                d += e * e
            d2max[q] = max(d2max[q], d)
    for q in range(k):
        radii[q] = np.sqrt(d2max[q])
    cursor = 0
    while k < max_spheres:
        while cursor < n and not remaining[order[cursor]]:
            cursor += 1
        if cursor >= n:
            break
        seed_i = order[cursor]
        c, _ = _shift(points, remaining, points[seed_i], r2, steps)
        m, dmax = _take(points, remaining, c, r2, covered)
        # progress is guaranteed: the seed is covered even if the shift moved away from it
        found = False
        for i in range(m):
            if covered[i] == seed_i:
                found = True
        if not found:
            covered[m] = seed_i
            m += 1
            e = points[seed_i] - c
            dmax = max(dmax, e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
        for i in range(m):
            remaining[covered[i]] = False
        if m < min_points:
            dropped += m
            continue
        vis[k] = c
        radii[k] = np.sqrt(dmax)
        support[k] = m
        k += 1
    return vis[:k], radii[:k], support[:k], dropped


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
    priors: FloatArray | None = None,
    lloyd_steps: int = 1,
    prior_claim: float = 1.5,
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
        priors: (m, 3) visible centres of the previous frame (predicted to this frame). Each
            claims the points nearest to it within ``radius`` and its sphere moves to their
            mean (Lloyd's iteration across frames), so a standing person's spheres stay where
            they were instead of re-tiling the limb from its most protruding voxel every frame.
            A prior with fewer than ``min_points`` points is dropped; the points no prior
            claims are covered as before, most dangerous first.
        lloyd_steps: assignment/mean steps of the priors per frame (1: measured steadiest).
        prior_claim: a prior claims points within this many ``radius`` of it.
    """
    order = np.argsort(-priority, kind="stable")
    pri = np.zeros((0, 3)) if priors is None else np.asarray(priors, dtype=float).reshape(-1, 3)
    vis_a, radii_a, support_a, dropped = _cover(
        np.ascontiguousarray(points, dtype=float), order, np.ascontiguousarray(pri),
        radius * radius, int(min_points), int(max_spheres), int(mean_shift_steps),
        int(lloyd_steps), float(prior_claim),
    )  # fmt: skip
    vis, radii, support = list(vis_a), list(radii_a), list(support_a)
    if not vis:
        z3 = np.zeros((0, 3))
        return SphereFit(z3, np.zeros(0), z3, np.zeros(0, dtype=np.int64), dropped)
    vis_c = np.array(vis)
    ray = vis_c - camera
    ray /= np.maximum(np.linalg.norm(ray, axis=1, keepdims=True), 1e-9)
    centers = vis_c + limb_radius * ray
    r = np.array(radii) + limb_radius + margin
    return SphereFit(centers, r, vis_c, np.array(support, dtype=np.int64), dropped)


flush_stale_caches(__name__)  # numba checks only this file (hrc_kinematics._numba_cache)
