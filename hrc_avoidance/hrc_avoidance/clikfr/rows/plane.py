"""Plane avoidance rows, one per (plane, capsule) pair (thesis 4.34–4.37, 4.45–4.46)."""

from __future__ import annotations

import numpy as np

from hrc_avoidance.clikfr.rows.base import FloatArray, Rows, StepContext, sigmoid_weight

__all__ = ["PlaneRows"]


class PlaneRows(Rows):
    r"""Keep every capsule centre line at least ``d_p`` on the robot side of each plane.

    The plane is ``s(p) = nᵀp + d`` with ``n`` toward the robot. For a capsule the critical
    point is the axis endpoint with the smaller ``s`` (the thesis's "one of the joints or
    the end-effector", 4.35), with linear Jacobian ``J_p``; ``ṡ = nᵀJ_p q̇`` (static plane).
    Row: ``nᵀJ_p q̇ ≥ K_p (d_p − s)`` with ``d_p = max(d_p_thesis, r_cap + clearance)``,
    weight ``ρ·w`` with ``w`` from 4.36 centred at ``d_p + margin``. The thesis's 4.35 uses
    ``|nᵀp + d|``; the signed form keeps a capsule that crossed the plane pushing back.

    Attributes:
        n_planes, n_capsules: rows = n_planes·n_capsules; missing planes are inactive.
    """

    one_sided = True

    def __init__(
        self,
        n_planes: int,
        n_capsules: int,
        *,
        center_distance_m: float,
        clearance_m: float,
        gain: float,
        alpha: float,
        margin_m: float,
        weight: float,
        one_sided: bool = True,
    ) -> None:
        self.n_planes = int(n_planes)
        self.n_capsules = int(n_capsules)
        self.size = self.n_planes * self.n_capsules
        self.names = tuple(
            f"plane{p}.capsule{c}" for p in range(n_planes) for c in range(n_capsules)
        )
        self.center_distance_m = center_distance_m
        self.clearance_m = clearance_m
        self.gain = gain
        self.alpha = alpha
        self.margin_m = margin_m
        self.weight = weight
        self.one_sided = one_sided
        self.surface_distance = np.full(self.size, np.inf)

    def fill(
        self, ctx: StepContext, A: FloatArray, b: FloatArray, w: FloatArray, act: FloatArray
    ) -> None:
        """Rows for the first ``n_planes`` planes of ``ctx``."""
        A[:] = 0.0
        b[:] = 0.0
        w[:] = 0.0
        act[:] = 0.0
        self.surface_distance[:] = np.inf
        m = self.n_capsules
        d_p = np.maximum(self.center_distance_m, ctx.cap_radii + self.clearance_m)
        for p, plane in enumerate(ctx.planes[: self.n_planes]):
            nrm, off = plane.normal, plane.offset
            s_a = ctx.seg_a @ nrm + off
            s_b = ctx.seg_b @ nrm + off
            use_b = s_b < s_a
            s = np.where(use_b, s_b, s_a)
            pts = np.where(use_b[:, None], ctx.seg_b, ctx.seg_a)
            Jp = ctx.kin.point_jacobians(ctx.cap_links, pts)  # (m, 3, n)
            rows = slice(p * m, (p + 1) * m)
            A[rows] = np.einsum("i,min->mn", nrm, Jp)
            b[rows] = self.gain * (d_p - s)
            sig = sigmoid_weight(s, d_p + self.margin_m, self.alpha)
            act[rows] = sig
            w[rows] = self.weight * sig
            self.surface_distance[rows] = s - ctx.cap_radii
