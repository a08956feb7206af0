"""CLIKFR: closed-loop inverse kinematics exploiting functional redundancy (thesis Alg. 4.1)."""

from __future__ import annotations

from typing import Any

import numpy as np
from hrc_kinematics.obstacles import HumanModel

from hrc_avoidance.clikfr.limits import limit_command, scale_velocity_change
from hrc_avoidance.clikfr.params import CLIKFRParams, RowForm
from hrc_avoidance.clikfr.rows import (
    JointLimitRows,
    PlaneRows,
    PoseTaskRows,
    Rows,
    SphereRows,
    StepContext,
)
from hrc_avoidance.clikfr.solve import solve_weighted_dls
from hrc_avoidance.errors import InvalidParameter
from hrc_avoidance.interface import ArmState, Command, Mode, Reference

__all__ = ["CLIKFR"]


class CLIKFR:
    r"""The CLIKFR controller behind ``step(state, obstacles, reference) -> Command``.

    Each step (Algorithm 4.1 steps 4–7):

    1. Evaluate kinematics at ``q_e`` and obstacles at time ``t_e``. With
       ``delay_compensation`` ``q_e`` is the last command and ``t_e = t + τ_d·T``: the arm
       follows commands exactly ``τ_d`` periods late (3.20), so the last command *is* where
       the arm will be when this one lands. Without it (thesis) ``q_e`` is the measured,
       delayed ``q`` and ``t_e = t``.
    2. Fill the safety rows (spheres, planes, joint limits); if the summed sphere and plane
       activation exceeds ``w_t`` drop the orientation rows (4.51–4.53), else keep the full
       pose (4.50).
    3. Solve the weighted damped least squares with one-sided safety rows.
       With ``limit_mode="box"`` the solve itself keeps q̇ inside this period's velocity and
       acceleration box (4.58–4.59).
    4. Integrate ``q = q_e + q̇·T`` (Euler) and clip per joint (4.57–4.59, with a braking
       bound at the position limits).

    Attributes:
        name: "clikfr".
        period: T (s).
        delay_samples: τ_d the controller compensates (the arm's delay).
        params: the parameters.
    """

    name = "clikfr"

    def __init__(
        self,
        robot: Any,
        params: CLIKFRParams | None = None,
        *,
        period: float = 1.0 / 30.0,
        delay_samples: int = 0,
        max_spheres: int = 16,
        max_planes: int = 2,
        joint_limits: Any = None,
    ) -> None:
        if not (np.isfinite(period) and period > 0):
            raise InvalidParameter("period", period, "must be > 0 s")
        if int(delay_samples) != delay_samples or delay_samples < 0:
            raise InvalidParameter("delay_samples", delay_samples, "must be a whole number ≥ 0")
        p = params or CLIKFRParams()
        self.params = p
        self.robot = robot
        self.period = float(period)
        self.delay_samples = int(delay_samples)
        lim = joint_limits if joint_limits is not None else robot.limits
        self._lower = np.array(lim.lower, dtype=float)
        self._upper = np.array(lim.upper, dtype=float)
        self._vmax = np.array(lim.velocity, dtype=float)
        self._amax = np.array(lim.acceleration, dtype=float)
        n = robot.n
        caps = robot.capsules
        self._cap_links = np.array([c.link for c in caps], dtype=np.int64)
        self._cap_names = tuple(c.name for c in caps)
        one_sided = p.row_form is RowForm.INEQUALITY
        self.pose_rows = PoseTaskRows(
            p.gain_position, p.gain_orientation, p.feedforward, p.dropped_orientation_weight
        )
        self.sphere_rows = SphereRows(
            max_spheres,
            len(caps),
            center_distance_m=p.sphere_center_distance_m,
            clearance_m=p.sphere_clearance_m,
            gain=p.sphere_gain,
            alpha=p.sphere_alpha,
            margin_m=p.activation_margin_m,
            horizon_s=p.activation_horizon_s,
            weight=p.safety_weight,
            velocity_term=p.obstacle_velocity,
            one_sided=one_sided,
        )
        self.plane_rows = PlaneRows(
            max_planes,
            len(caps),
            center_distance_m=p.plane_center_distance_m,
            clearance_m=p.plane_clearance_m,
            gain=p.plane_gain,
            alpha=p.plane_alpha,
            margin_m=p.activation_margin_m,
            weight=p.safety_weight,
            one_sided=one_sided,
        )
        self.joint_rows = JointLimitRows(
            n,
            margin_rad=p.joint_margin_rad,
            gain=p.joint_gain,
            weight=p.safety_weight,
            stop_rad=p.joint_stop_rad,
        )
        self.safety_blocks: tuple[Rows, ...] = (self.sphere_rows, self.plane_rows, self.joint_rows)
        blocks: tuple[Rows, ...] = (self.pose_rows, *self.safety_blocks)
        total = sum(blk.size for blk in blocks)
        # Preallocated problem arrays, fixed row count (inactive rows have w = 0).
        self.A = np.zeros((total, n))
        self.b = np.zeros(total)
        self.w = np.zeros(total)
        self.act = np.zeros(total)
        self.one_sided = np.zeros(total, dtype=bool)
        self._slices: list[slice] = []
        i = 0
        for blk in blocks:
            self._slices.append(slice(i, i + blk.size))
            self.one_sided[i : i + blk.size] = blk.one_sided
            i += blk.size
        self._blocks = blocks
        self._n_task = self.pose_rows.size
        self._n_obstacle_end = self._slices[2].stop  # spheres and planes count for the switch
        self.row_names = tuple(nm for blk in blocks for nm in blk.names)
        self._q_cmd = np.zeros(n)
        self._dq_cmd = np.zeros(n)

    def reset(self, state: ArmState) -> None:
        """Start from the measured state at rest (clears the command memory)."""
        self._q_cmd = np.array(state.q, dtype=float)
        self._dq_cmd = np.zeros_like(self._q_cmd)

    # Private methods.

    def _context(
        self,
        q: np.ndarray,
        t_eval: float,
        obstacles: HumanModel,
        reference: Reference,
        dq_prev: np.ndarray,
    ) -> StepContext:
        st = self.robot.state(q)
        seg = st.capsule_segments
        if obstacles.n_spheres:
            centers = obstacles.predicted_centers(t_eval)
        else:
            centers = obstacles.centers
        ref = reference.sample(t_eval)
        return StepContext(
            q=q,
            kin=st,
            seg_a=seg[:, 0],
            seg_b=seg[:, 1],
            cap_radii=st.capsule_radii,
            cap_links=self._cap_links,
            centers=centers,
            sphere_radii=obstacles.radii,
            sphere_vel=obstacles.velocities,
            planes=obstacles.planes,
            dq_prev=dq_prev,
            lower=self._lower,
            upper=self._upper,
            pose_des=ref.pose,
            twist_des=ref.twist,
        )

    # Public API.

    def step(self, state: ArmState, obstacles: HumanModel, reference: Reference) -> Command:
        """One period: measured state + obstacles + reference → next joint command."""
        p, T = self.params, self.period
        if p.delay_compensation:
            q_e, dq_prev = self._q_cmd, self._dq_cmd
            t_eval = state.t + self.delay_samples * T
        else:
            q_e, dq_prev = np.asarray(state.q, dtype=float), np.asarray(state.dq, dtype=float)
            t_eval = state.t
        ctx = self._context(q_e, t_eval, obstacles, reference, dq_prev)
        A, b, w, act = self.A, self.b, self.w, self.act
        for blk, sl in zip(self._blocks[1:], self._slices[1:], strict=True):
            blk.fill(ctx, A[sl], b[sl], w[sl], act[sl])
        weight_sum = float(act[self._n_task : self._n_obstacle_end].sum())
        drop = p.functional_redundancy and weight_sum > p.switch_threshold
        ctx.drop_orientation = drop
        sl0 = self._slices[0]
        self.pose_rows.fill(ctx, A[sl0], b[sl0], w[sl0], act[sl0])
        if p.limit_mode == "box":
            step = self._amax * T
            lo = np.maximum(dq_prev - step, -self._vmax)
            hi = np.minimum(dq_prev + step, self._vmax)
            sol = solve_weighted_dls(
                A, b, w, self.one_sided, p.damping, lo=lo, hi=hi, max_passes=p.max_passes
            )
        else:
            sol = solve_weighted_dls(A, b, w, self.one_sided, p.damping, max_passes=p.max_passes)
        dq = sol.dq
        if p.limit_mode == "scale":
            dq = scale_velocity_change(dq, dq_prev, self._vmax, self._amax, T)
        q_cmd, dq_cmd = limit_command(
            q_e, dq, dq_prev, self._lower, self._upper, self._vmax, self._amax, T
        )
        self._q_cmd, self._dq_cmd = q_cmd, dq_cmd
        d_sph = self.sphere_rows.surface_distance
        d_pl = self.plane_rows.surface_distance
        i_s = int(np.argmin(d_sph)) if d_sph.size else 0
        i_p = int(np.argmin(d_pl)) if d_pl.size else 0
        ds = d_sph[i_s] if d_sph.size else np.inf
        dp = d_pl[i_p] if d_pl.size else np.inf
        if ds <= dp:
            dmin = float(ds)
            link = self._cap_names[i_s % len(self._cap_names)] if np.isfinite(ds) else ""
        else:
            dmin = float(dp)
            link = self._cap_names[i_p % len(self._cap_names)]
        return Command(
            q=q_cmd.copy(),
            dq=dq_cmd.copy(),
            mode=Mode.POSITION_ONLY if drop else Mode.FULL_POSE,
            min_distance=dmin,
            closest_link=link,
            active=(),
            info={
                "weight_sum": weight_sum,
                "passes": sol.passes,
                "active_rows": int(sol.active.sum()),
            },
        )
