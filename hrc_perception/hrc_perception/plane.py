"""Torso plane by MLESAC (Torr & Zisserman 2000; the thesis uses MATLAB's pcfitplane, also MLESAC).

Hypotheses are drawn from 3 voxel centroids and scored all at once (hypotheses × points array):
the negative log-likelihood of a Gaussian-inlier / uniform-outlier mixture whose mixing weight is
estimated by a few EM steps per hypothesis. Hypotheses whose normal is tilted more than
``max_tilt_deg`` from horizontal are discarded before scoring, so a table or floor patch cannot
become the torso. The winner is refined by least squares (SVD) on its inliers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["PlaneFit", "fit_plane_mlesac", "orient_toward"]

FloatArray = NDArray[np.float64]

#: A drawn plane this much nearer to ``toward`` than a given one needs no margin to replace it (m).
NEARER_M = 0.005


@dataclass(frozen=True)
class PlaneFit:
    """A fitted plane ``n·p + d = 0`` with its inliers.

    Attributes:
        normal: (3,) unit normal.
        offset: d (m).
        inliers: (N,) bool mask over the input points.
        extent: (2,) spread (m) of the inliers along the two in-plane principal axes (5–95 %).
    """

    normal: FloatArray
    offset: float
    inliers: NDArray[np.bool_]
    extent: FloatArray


def fit_plane_mlesac(
    points: FloatArray,
    threshold: float,
    iterations: int,
    rng: np.random.Generator,
    *,
    up: FloatArray | None = None,
    max_tilt_deg: float = 90.0,
    em_steps: int = 3,
    max_score_points: int = 384,
    hypotheses: FloatArray | None = None,
    hypothesis_margin: float = 0.0,
    toward: FloatArray | None = None,
) -> PlaneFit | None:
    """Fit one plane to (N, 3) points; None when fewer than 3 points or no valid hypothesis.

    Args:
        points: (N, 3) points (m).
        threshold: inlier distance (m); the inlier σ is ``threshold / 1.96``.
        iterations: number of 3-point hypotheses.
        rng: random generator (seeded by the caller for reproducible frames).
        up: unit "up" vector; with ``max_tilt_deg`` < 90 only near-vertical planes are kept.
        max_tilt_deg: largest angle between the plane normal and the horizontal.
        em_steps: EM iterations for the inlier fraction of each hypothesis.
        max_score_points: hypotheses are scored on a random subset of this many points
            (5 people × 2.5k voxels × 128 hypotheses took 115 ms scored on all points; on the
            synthetic torso 200 × 512 took 3.3 ms, 128 × 384 1.6 ms).
        hypotheses: (h, 4) planes [n, d] scored beside the random ones and preferred on a tie,
            e.g. last frame's torso plane. A torso's points admit planes a few degrees apart
            with near-equal scores; drawn afresh every frame the plane tilted by 1.5–13°
            between frames on a standing person, and spheres near it came and went.
        hypothesis_margin: a given hypothesis is kept unless a drawn one scores better by more
            than this (nats per scored point).
        toward: the robot (3,): a drawn plane nearer to it than the given one (by more than
            ``NEARER_M``) replaces it when it scores better at all, so a torso leaning toward
            the robot is never held back by the margin.
    """
    n_pts = points.shape[0]
    if n_pts < 3:
        return None
    idx = rng.integers(0, n_pts, size=(iterations, 3))
    a, b, c = points[idx[:, 0]], points[idx[:, 1]], points[idx[:, 2]]
    nrm = np.cross(b - a, c - a)
    norm = np.linalg.norm(nrm, axis=1)
    ok = norm > 1e-9
    nrm = nrm[ok] / norm[ok, None]
    a = a[ok]
    if up is not None and max_tilt_deg < 90.0:
        keep = np.abs(nrm @ up) <= np.sin(np.radians(max_tilt_deg))
        nrm, a = nrm[keep], a[keep]
    d = -np.einsum("ij,ij->i", nrm, a)
    n_prior = 0
    if not (np.isfinite(hypothesis_margin) and hypothesis_margin >= 0):
        raise ValueError(f"hypothesis_margin must be >= 0, got {hypothesis_margin}")
    if hypotheses is not None:
        h = np.asarray(hypotheses, dtype=float)
        if h.ndim != 2 or h.shape[1] != 4:
            raise ValueError(f"hypotheses must be (h, 4) planes [n, d], got shape {h.shape}")
        hn = np.linalg.norm(h[:, :3], axis=1)
        ok_h = np.isfinite(h).all(axis=1) & (hn > 1e-9)  # a zero normal is no plane: skipped
        h = h[ok_h] / hn[ok_h, None]
        n_prior = h.shape[0]
        nrm, d = np.concatenate([h[:, :3], nrm]), np.concatenate([h[:, 3], d])
    if nrm.shape[0] == 0:
        return None
    sub = points
    if n_pts > max_score_points:
        sub = points[rng.choice(n_pts, max_score_points, replace=False)]
    res = (sub @ nrm.T + d).astype(np.float32)  # (N', H) residuals
    sigma = threshold / 1.96
    span = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))) + threshold
    g_in = np.exp(np.float32(-0.5 / sigma**2) * res * res) * np.float32(
        1.0 / (np.sqrt(2 * np.pi) * sigma)
    )
    p_out = np.float32(1.0 / span)
    gamma = np.full(nrm.shape[0], 0.5, dtype=np.float32)
    for _ in range(em_steps):
        num = gamma * g_in
        gamma = (num / (num + (1 - gamma) * p_out)).mean(axis=0)
    nll = -np.log(gamma * g_in + (1 - gamma) * p_out).sum(axis=0)
    best = int(np.argmin(nll))
    if n_prior:  # a drawn plane replaces a given one only when it explains the points better
        j = int(np.argmin(nll[:n_prior]))
        better = np.nonzero(nll < nll[j])[0]
        keep = nll[j] <= nll[best] + hypothesis_margin * res.shape[0]
        if keep and better.size and toward is not None:
            # ... or at all, when it is nearer the robot (conservative): where each plane
            # crosses the line from the points' centre toward the robot.
            r = np.asarray(toward, dtype=float).reshape(3)
            c = points.mean(axis=0)
            u = (r - c) / max(float(np.linalg.norm(r - c)), 1e-9)
            idx = np.r_[j, better]
            nu = nrm[idx] @ u
            along = -(nrm[idx] @ c + d[idx]) / np.where(np.abs(nu) > 1e-3, nu, np.inf)
            keep = not np.any(along[1:] > along[0] + NEARER_M)
        if keep:
            best = j
    inl = np.abs(points @ nrm[best] + d[best]) <= threshold
    if inl.sum() < 3:
        return None
    # Least-squares refinement on the inliers (twice: the inlier set moves a little).
    normal, offset = nrm[best], float(d[best])
    for _ in range(2):
        q = points[inl]
        mu = q.mean(axis=0)
        _, _, vt = np.linalg.svd(q - mu, full_matrices=False)
        cand = vt[2]
        if up is not None and max_tilt_deg < 90.0:
            if abs(cand @ up) > np.sin(np.radians(max_tilt_deg)):
                break
        normal, offset = cand, float(-cand @ mu)
        inl = np.abs(points @ normal + offset) <= threshold
        if inl.sum() < 3:
            return None
    q = points[inl]
    mu = q.mean(axis=0)
    _, _, vt = np.linalg.svd(q - mu, full_matrices=False)
    u = (q - mu) @ vt[:2].T
    extent = np.percentile(u, 95, axis=0) - np.percentile(u, 5, axis=0)
    return PlaneFit(normal, offset, inl, np.abs(extent))


def orient_toward(
    normal: FloatArray, offset: float, target: FloatArray
) -> tuple[FloatArray, float]:
    """Flip (n, d) so the signed distance of ``target`` is positive (normal toward the robot)."""
    if float(normal @ target + offset) < 0:
        return -normal, -offset
    return normal, offset
