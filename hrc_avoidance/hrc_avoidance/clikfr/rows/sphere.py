"""Sphere avoidance rows, one per obstacle sphere (thesis 4.16–4.28, 4.43–4.44)."""

from __future__ import annotations

import numpy as np
from hrc_kinematics.geometry import capsule_sphere

from hrc_avoidance.clikfr._step_kernel import AHEAD_EPS
from hrc_avoidance.clikfr.params import ObstacleVelocityTerm
from hrc_avoidance.clikfr.rows.base import FloatArray, Rows, StepContext, sigmoid_weight
from hrc_avoidance.errors import InvalidParameter
from hrc_avoidance.separation import SeparationPad

__all__ = ["SphereRows"]


class SphereRows(Rows):
    r"""Keep every capsule centre line at least ``d_s`` from each sphere centre.

    One row per (sphere, capsule) pair. For sphere ``i`` and capsule ``j`` the critical point
    ``p`` is the closest point on the capsule axis (4.16–4.18); ``J_p`` is the linear
    Jacobian of that point taken as rigid
    on the capsule's link (exact for the distance rate: at the minimizing segment parameter
    ``∂δ/∂t = 0``, or ``t`` is clamped at an end). With ``d = p − c``, ``δ = ‖d‖``, ``n = d/δ``:

    .. math:: \frac{d}{dt}\tfrac12\|d\|^2 = d^T(J_p\dot q - \dot c)
              \;\Rightarrow\; \dot\delta = n^T(J_p\dot q - \dot c)

    The row is ``nᵀJ_p q̇ ≥ K_es(d_s − δ) + nᵀċ`` (one-sided; equality with
    ``row_form=equality``), i.e. the distance rate is held at ``δ̇ ≥ K_es(d_s − δ)``: far
    away it allows approach at ``K_es(δ − d_s)``, at ``δ = d_s`` no approach, closer it
    pushes out. Deviations from the thesis, on purpose:

    * The thesis writes ``ḟ = dᵀċ + J_f q̇`` (4.22) and ``b_f = −dᵀċ`` (4.23): the sign
      of ċ is wrong for ``d = p − c`` (the row then *follows* an approaching obstacle),
      and mixing ``K_es·e_s`` (m) with ``dᵀJ q̇`` (m²/s) has no consistent unit. We use
      the unit normal (rows in m/s, like the position rows) and the derived sign
      (``obstacle_velocity="thesis"`` reproduces the printed one).
    * The thesis keeps one row per sphere, for the nearest capsule only (4.19–4.20). When
      two links are close to one sphere the critical point then jumps between them every
      period and the link that is not in the row is pushed into the sphere (seen on the
      planar static-sphere run: −36 mm). A row per pair, with fixed row count, removes that.
    * The weight 4.27 is centred at ``δ_act = d_s + margin + horizon·v_close`` instead of
      ``d_s``, where ``v_close = max(0, −nᵀ(J_p q̇_prev − ċ))`` is the current closing
      speed: with α = 40 the thesis's weight rises from 0.02 to 0.98 between 1.1·d_s and
      0.9·d_s, a 20 mm band that a 60 mm/s obstacle plus the arm's own speed crosses in one
      or two periods, so the row switches on too late to brake within the limits.
    * With ``pad`` (a :class:`~hrc_avoidance.separation.SeparationPad`, margin 0) the
      activation distance also grows by ``t_u·‖J_p q̇_prev‖ + (t_u + ε·t_p)·‖ċ‖`` (the
      ISO/TS 15066-style pad the NMPC uses, ``t_p`` = ``prediction_time_s``). With
      ``lookahead_s`` > 0 the pad is instead added to the looked-ahead rows' ``d_s`` (the
      miss distance kept grows with both speeds) and the present rows get none: with it
      ``elfin5_static_arm`` stalled under the static hand.
    * With ``lookahead_s`` > 0 the block holds the *looked-ahead* rows (the controller keeps
      them beside the present ones): each row is against where its sphere, on its straight
      line, comes closest to the present critical point, ``c + ċτ`` with
      ``τ = clip((p − c)·ċ/‖ċ‖², 0, lookahead_s)``, critical point and normal recomputed for
      that centre; a row with τ = 0 (the sphere moves away) is inactive. Beside a
      looked-ahead row the present row has no closing-speed widening. The present row
      pushes the arm away from where the sphere is, so a sphere faster than the arm is
      outrun along its own path until it catches up; the looked-ahead row's normal is the
      miss direction (at the path's closest point ``nᵀċ = 0``), so the arm steps out of the
      path in time. Both are needed: the looked-ahead row alone let the pose rows pull the arm
      toward where a slow sphere still is (crossings at 0.2-0.4 m/s). A sphere aimed at
      the critical point (closer than ``AHEAD_EPS``) gives the normal ``ċ × axis``: out of
      the path and across the link. ``surface_distance`` is the present distance either way.

    Attributes:
        k: spheres handled (rows = k·m, sphere-major); rows of missing spheres are inactive.
        m: capsules.
        center_distance_m, clearance_m: ``d_s = max(center_distance, r_cap + r_sph + clearance)``.
        gain: K_es (1/s).
        alpha: α of 4.27.
        margin_m, horizon_s: activation widening.
        pad, prediction_time_s: speed-dependent activation widening (None: none).
        weight: ρ, the row weight at full activation.
        velocity_term: how ċ enters ``b``.
    """

    one_sided = True

    def __init__(
        self,
        k: int,
        n_capsules: int,
        *,
        center_distance_m: float,
        clearance_m: float,
        gain: float,
        alpha: float,
        margin_m: float,
        horizon_s: float,
        weight: float,
        velocity_term: ObstacleVelocityTerm,
        one_sided: bool = True,
        pad: SeparationPad | None = None,
        prediction_time_s: float = 0.0,
        lookahead_s: float = 0.0,
        ahead: bool = False,
    ) -> None:
        if k < 0 or n_capsules < 1:
            raise InvalidParameter("k", k, "needs k ≥ 0 spheres and at least one capsule")
        self.k = int(k)
        self.m = int(n_capsules)
        self.size = self.k * self.m
        if ahead and not lookahead_s > 0.0:
            raise InvalidParameter("lookahead_s", lookahead_s, "looked-ahead rows need > 0 s")
        tag = ".ahead" if ahead else ""
        self.names = tuple(
            f"sphere{i}.capsule{j}{tag}" for i in range(k) for j in range(n_capsules)
        )
        self.center_distance_m = center_distance_m
        self.clearance_m = clearance_m
        self.gain = gain
        self.alpha = alpha
        self.margin_m = margin_m
        self.horizon_s = horizon_s
        self.weight = weight
        self.velocity_term = ObstacleVelocityTerm(velocity_term)
        self.one_sided = one_sided
        self.pad = None if pad is None or (pad.is_constant and pad.margin_m == 0) else pad
        self.prediction_time_s = float(prediction_time_s)
        self.lookahead_s = float(lookahead_s)
        self.ahead = bool(ahead)
        # Diagnostics of the last fill (for logs/tests): surface distance per row.
        self.surface_distance = np.full(self.size, np.inf)
        self.far = np.zeros(self.size, dtype=bool)  # looked-ahead rows far ahead (last fill)
        self._links = np.zeros(self.size, dtype=np.int64)

    def fill(
        self, ctx: StepContext, A: FloatArray, b: FloatArray, w: FloatArray, act: FloatArray
    ) -> None:
        """Rows for the first ``k`` spheres of ``ctx`` × every capsule (the rest inactive).

        With more than ``k`` spheres CLIKFR passes the ``k`` nearest (``nearest_spheres_kernel``).
        """
        A[:] = 0.0
        b[:] = 0.0
        w[:] = 0.0
        act[:] = 0.0
        self.surface_distance[:] = np.inf
        self.far[:] = False
        k = min(self.k, ctx.centers.shape[0])
        if k == 0:
            return
        m = self.m
        rs = ctx.sphere_radii[:k]
        cs = capsule_sphere(ctx.seg_a, ctx.seg_b, ctx.cap_radii, ctx.centers[:k], rs)
        now_dist = cs.distance.T.reshape(k * m)  # present surface distance (diagnostics)
        # Row order sphere-major: row i·m + j is sphere i, capsule j.
        n = cs.normal.transpose(1, 0, 2).reshape(k * m, 3)  # from the sphere toward the axis
        pts = cs.point_on_axis.transpose(1, 0, 2).reshape(k * m, 3)
        dist = now_dist.copy()
        R = k * m
        vel = np.repeat(ctx.sphere_vel[:k], m, axis=0)
        tau = self._tau(ctx, k, pts, vel) if self.lookahead_s > 0.0 else np.zeros(R)
        looked = tau > 0.0  # pairs with a looked-ahead row
        if self.ahead:
            self._look_ahead(ctx, k, rs, vel, n, pts, dist, tau)
        r_cap = np.tile(ctx.cap_radii, k)
        r_sph = np.repeat(rs, m)
        links = np.tile(ctx.cap_links, k)
        delta = dist + r_cap + r_sph  # centre line to centre
        Jp = ctx.kin.point_jacobians(links, pts)  # (k·m, 3, n)
        A[:R] = np.einsum("ri,rin->rn", n, Jp)
        n_cdot = np.einsum("ri,ri->r", n, vel)
        d_base = np.maximum(self.center_distance_m, r_cap + r_sph + self.clearance_m)
        speed = np.linalg.norm(vel, axis=1)  # sphere speed per row
        pad = np.zeros(R)
        if self.pad is not None:
            arm_speed = np.linalg.norm(np.einsum("rin,n->ri", Jp, ctx.dq_prev), axis=1)
            pad = self.pad(arm_speed, speed, self.prediction_time_s)
        # looked ahead, the miss distance kept grows with the speeds (protective distance)
        d_s = d_base + pad if self.ahead else d_base
        rate = self.gain * (d_s - delta)
        if self.velocity_term is ObstacleVelocityTerm.CORRECT:
            rate = rate + n_cdot
        elif self.velocity_term is ObstacleVelocityTerm.THESIS:
            rate = rate - n_cdot
        b[:R] = rate
        closing = np.maximum(0.0, -(A[:R] @ ctx.dq_prev - n_cdot))
        activation = d_s + self.margin_m
        if self.ahead:
            activation = activation + self.horizon_s * closing
        elif self.lookahead_s > 0.0:  # beside a looked-ahead row: only the distance now
            activation = activation + np.where(looked, 0.0, self.horizon_s * closing)
        else:
            activation = activation + self.horizon_s * closing + pad
        sig = sigmoid_weight(delta, activation, self.alpha)
        act[:R] = sig
        w[:R] = self.weight * sig
        if self.ahead:  # rows whose sphere moves away: no looked-ahead row
            A[:R][~looked] = 0.0
            b[:R][~looked] = 0.0
            act[:R][~looked] = 0.0
            w[:R][~looked] = 0.0
        self.surface_distance[:R] = now_dist
        if self.ahead:  # far ahead: the centre looked ahead moves by more than the row's d_s
            self.far[:R] = looked & (speed * tau >= d_base)
            self.far[R:] = False

    def _tau(self, ctx: StepContext, k: int, pts: FloatArray, v: FloatArray) -> FloatArray:
        """τ per row: when the sphere's path comes closest to the critical point (s).

        ``v``: (k·m, 3) each row's sphere velocity.
        """
        c = np.repeat(ctx.centers[:k], self.m, axis=0)
        vv = np.einsum("ri,ri->r", v, v)
        tau = np.einsum("ri,ri->r", pts - c, v) / np.where(vv > 1e-12, vv, np.inf)
        return np.clip(tau, 0.0, self.lookahead_s)

    def _look_ahead(
        self,
        ctx: StepContext,
        k: int,
        rs: FloatArray,
        v: FloatArray,
        n: FloatArray,
        pts: FloatArray,
        dist: FloatArray,
        tau: FloatArray,
    ) -> None:
        """Move the rows with ``tau`` > 0 to their sphere's closest path point (in place)."""
        m = self.m
        c = np.repeat(ctx.centers[:k], m, axis=0)
        for r in np.nonzero(tau > 0.0)[0]:
            i, j = divmod(int(r), m)
            one = capsule_sphere(
                ctx.seg_a[j : j + 1], ctx.seg_b[j : j + 1], ctx.cap_radii[j : j + 1],
                (c[r] + v[r] * tau[r])[None], rs[i : i + 1],
            )  # fmt: skip
            n[r], pts[r], dist[r] = one.normal[0, 0], one.point_on_axis[0, 0], one.distance[0, 0]
            cross = np.cross(v[r], ctx.seg_b[j] - ctx.seg_a[j])
            aimed = dist[r] + ctx.cap_radii[j] + rs[i] < AHEAD_EPS
            if aimed and np.linalg.norm(cross) > 1e-12:  # across the path and the link
                n[r] = cross / np.linalg.norm(cross)
