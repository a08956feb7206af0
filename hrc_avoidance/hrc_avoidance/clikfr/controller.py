"""CLIKFR: closed-loop inverse kinematics exploiting functional redundancy (thesis Alg. 4.1)."""

from __future__ import annotations

import dataclasses
import time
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
from hrc_avoidance.separation import SeparationPad
from hrc_avoidance.smith import MeasuredOffset, reference_shift

__all__ = ["CLIKFR"]


class CLIKFR:
    r"""The CLIKFR controller behind ``step(state, obstacles, reference) -> Command``.

    Each step (Algorithm 4.1 steps 4–7):

    1. Evaluate kinematics at ``q_e`` and obstacles at time ``t_e``. With
       ``delay_compensation`` ``q_e`` is the last command and ``t_e = t + τ_d·T``: the arm
       follows commands exactly ``τ_d`` periods late (3.20), so the last command *is* where
       the arm will be when this one lands. Without it (thesis) ``q_e`` is the measured,
       delayed ``q`` and ``t_e = t``. With ``measured_feedback`` (and delay compensation)
       ``q_e`` is the last command plus the filtered offset between the measured joints
       and the command the model says the arm has reached (Smith predictor,
       :mod:`hrc_avoidance.smith`): a servo lag or an unknown extra delay is seen; zero
       for an exact arm.
    2. Fill the safety rows (spheres, planes, joint limits); if the summed sphere and plane
       activation exceeds ``w_t`` drop the orientation rows (4.51–4.53), else keep the full
       pose (4.50).
    3. Solve the weighted damped least squares with one-sided safety rows.
       With ``limit_mode="box"`` the solve itself keeps q̇ inside this period's velocity and
       acceleration box (4.58–4.59).
    4. Integrate ``q = q_e + q̇·T`` (Euler) and clip per joint (4.57–4.59, with a braking
       bound at the position limits); with a measured offset d̂ the command sent is
       ``q − d̂`` (what puts the actual arm at q).

    ``backend="numba"`` (default) runs steps 1–4 in one compiled call
    (:mod:`~hrc_avoidance.clikfr._step_kernel`, ~20 µs on elfin5 with 8 spheres + a plane);
    ``"numpy"`` is the reference implementation (the row classes, the numpy solve), also used
    for λ = 0. Both give the same numbers (tested at random states).

    Attributes:
        name: "clikfr".
        backend: "numba" or "numpy" (what actually runs).
        period: T (s).
        delay_samples: τ_d the controller compensates (the arm's delay).
        params: the parameters.
        measured_offset: the Smith-predictor correction (None when off).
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
        backend: str = "numba",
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
        # Rows only for capsules a joint moves (a link-0 capsule has a zero Jacobian row).
        self._caps = np.array(
            getattr(robot, "moving_capsules", range(len(robot.capsules))), dtype=np.int64
        )
        caps = tuple(robot.capsules[i] for i in self._caps)
        self._cap_links = np.array([c.link for c in caps], dtype=np.int64)
        self._cap_names = tuple(c.name for c in caps)
        one_sided = p.row_form is RowForm.INEQUALITY
        self.pose_rows = PoseTaskRows(
            p.gain_position,
            p.gain_orientation,
            p.feedforward,
            p.dropped_orientation_weight,
            (p.feedback_speed_m_s, p.feedback_rate_rad_s),
            p.dropped_orientation_weight_ahead,
            p.feedback_speed_near_m_s,
        )
        sphere_kw = dict(
            center_distance_m=p.sphere_center_distance_m,
            clearance_m=p.sphere_clearance_m,
            gain=p.sphere_gain,
            alpha=p.sphere_alpha,
            margin_m=p.activation_margin_m,
            horizon_s=p.activation_horizon_s,
            weight=p.safety_weight,
            velocity_term=p.obstacle_velocity,
            one_sided=one_sided,
            pad=SeparationPad(0.0, p.pad_time_s, p.pad_velocity_error),
            prediction_time_s=(self.delay_samples + 1) * self.period,
        )
        # Where a looked-ahead row exists, the present one only guards the distance now (no
        # closing-speed or pad widening: anticipating is the looked-ahead row's job).
        self.sphere_rows = SphereRows(
            max_spheres, len(caps), lookahead_s=p.lookahead_s, **sphere_kw
        )
        # The looked-ahead rows beside the present ones (SphereRows, lookahead_s > 0 only).
        ahead: tuple[Rows, ...] = ()
        if p.lookahead_s > 0.0:
            ahead = (
                SphereRows(
                    max_spheres, len(caps), lookahead_s=p.lookahead_s, ahead=True, **sphere_kw
                ),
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
        self.safety_blocks: tuple[Rows, ...] = (
            self.sphere_rows, *ahead, self.plane_rows, self.joint_rows
        )  # fmt: skip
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
        self._n_obstacle_end = self._slices[-2].stop  # spheres and planes count for the switch
        self.row_names = tuple(nm for blk in blocks for nm in blk.names)
        self._q_cmd = np.zeros(n)
        self._dq_cmd = np.zeros(n)
        self.measured_offset: MeasuredOffset | None = None
        self._shift: tuple[np.ndarray, np.ndarray] | None = None  # reference shift (smith)
        if p.measured_feedback and p.delay_compensation:
            self.measured_offset = MeasuredOffset(
                n, self.delay_samples, self.period, p.feedback_filter_s
            )
        if backend not in ("numba", "numpy"):
            raise InvalidParameter("backend", backend, "must be 'numba' or 'numpy'")
        self._t0 = 0.0
        # More spheres than max_spheres: the nearest get rows, by surface distance less
        # speed × this (a fast one farther away ranks with a slow near one).
        self._rank_horizon_s = max(p.activation_horizon_s, p.lookahead_s)
        self.fused = backend == "numba" and self._fused_setup(robot)
        self.backend = "numba" if self.fused else "numpy"

    def reset(self, state: ArmState) -> None:
        """Start from the measured state at rest (clears the command memory)."""
        self._q_cmd = np.array(state.q, dtype=float)
        self._dq_cmd = np.zeros_like(self._q_cmd)
        if self.measured_offset is not None:
            self.measured_offset.reset(self._q_cmd)

    def sync(self, q_cmd: np.ndarray, dq_cmd: np.ndarray) -> None:
        """Set the command memory: the next step integrates from ``q_cmd`` at ``dq_cmd``.

        For a caller that owns the prediction (the NMPC's fallback rollout): the next step
        evaluates at ``q_cmd`` (plus the measured offset, if that is on; the offset's
        command history is not changed) with ``dq_cmd`` as the previous velocity for the
        acceleration limit.

        Raises:
            InvalidParameter: wrong shape or non-finite values.
        """
        q = np.array(q_cmd, dtype=np.float64).reshape(-1)
        dq = np.array(dq_cmd, dtype=np.float64).reshape(-1)
        n = self._q_cmd.shape[0]
        if q.shape != (n,) or dq.shape != (n,):
            raise InvalidParameter("sync", (q.shape, dq.shape), f"q_cmd and dq_cmd must be ({n},)")
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
            raise InvalidParameter("sync", (q, dq), "non-finite command memory")
        self._q_cmd, self._dq_cmd = q, dq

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
        seg = st.capsule_segments[self._caps]
        radii, vel = obstacles.radii, obstacles.velocities
        if obstacles.n_spheres:
            centers = obstacles.predicted_centers(t_eval)
        else:
            centers = obstacles.centers
        if obstacles.n_spheres > self.sphere_rows.k:  # the k nearest get rows (as the kernel)
            from hrc_avoidance.clikfr._step_kernel import nearest_spheres_kernel

            sel = nearest_spheres_kernel(
                np.ascontiguousarray(seg),
                np.ascontiguousarray(st.capsule_radii[self._caps], dtype=np.float64),
                np.ascontiguousarray(obstacles.centers, dtype=np.float64),
                np.ascontiguousarray(vel, dtype=np.float64),
                np.ascontiguousarray(radii, dtype=np.float64),
                float(t_eval - obstacles.stamp),
                self._rank_horizon_s,
                self.sphere_rows.k,
            )
            centers, radii, vel = centers[sel], radii[sel], vel[sel]
        ref = reference.sample(t_eval)
        return StepContext(
            q=q,
            kin=st,
            seg_a=seg[:, 0],
            seg_b=seg[:, 1],
            cap_radii=st.capsule_radii[self._caps],
            cap_links=self._cap_links,
            centers=centers,
            sphere_radii=radii,
            sphere_vel=vel,
            planes=obstacles.planes,
            dq_prev=dq_prev,
            lower=self._lower,
            upper=self._upper,
            pose_des=ref.pose,
            twist_des=ref.twist,
        )

    def _fused_setup(self, robot: Any) -> bool:
        """Pack what the compiled step needs once; False when it cannot run (numpy path)."""
        from hrc_avoidance.clikfr import _step_kernel as sk

        p = self.params
        needed = ("_mats", "_axes", "_cap_frames", "_cap_offsets")
        if p.damping <= 0.0 or not all(hasattr(robot, a) for a in needed):
            return False  # λ = 0: the normal matrix may be singular (Cholesky does not apply)
        self._sk = sk
        sel = self._caps
        self._rob = (
            np.ascontiguousarray(robot._mats),
            np.ascontiguousarray(robot._axes),
            np.ascontiguousarray(robot._cap_frames[sel]),
            np.ascontiguousarray(robot._cap_offsets[sel]),
            np.ascontiguousarray(robot.capsule_radii[sel], dtype=np.float64),
            np.ascontiguousarray(self._cap_links, dtype=np.int64),
        )
        self._lim = np.ascontiguousarray(
            np.stack([self._lower, self._upper, self._vmax, self._amax])
        )
        fp = np.zeros(sk.F_SIZE)
        fp[sk.F_DAMPING] = p.damping
        fp[sk.F_GAIN_POS] = p.gain_position
        fp[sk.F_GAIN_ORI] = p.gain_orientation
        fp[sk.F_FEEDFORWARD] = float(p.feedforward)
        fp[sk.F_SPH_CENTER] = p.sphere_center_distance_m
        fp[sk.F_SPH_CLEAR] = p.sphere_clearance_m
        fp[sk.F_SPH_GAIN] = p.sphere_gain
        fp[sk.F_SPH_ALPHA] = p.sphere_alpha
        fp[sk.F_MARGIN] = p.activation_margin_m
        fp[sk.F_HORIZON] = p.activation_horizon_s
        fp[sk.F_WEIGHT] = p.safety_weight
        fp[sk.F_PL_CENTER] = p.plane_center_distance_m
        fp[sk.F_PL_CLEAR] = p.plane_clearance_m
        fp[sk.F_PL_GAIN] = p.plane_gain
        fp[sk.F_PL_ALPHA] = p.plane_alpha
        fp[sk.F_J_MARGIN] = p.joint_margin_rad
        fp[sk.F_J_GAIN] = p.joint_gain
        fp[sk.F_J_STOP] = p.joint_stop_rad
        fp[sk.F_SWITCH] = p.switch_threshold
        fp[sk.F_DROPPED_W] = p.dropped_orientation_weight
        fp[sk.F_DROPPED_W_AHEAD] = p.dropped_orientation_weight_ahead
        fp[sk.F_FR] = float(p.functional_redundancy)
        fp[sk.F_PERIOD] = self.period
        fp[sk.F_TOL] = 1e-9
        fp[sk.F_FB_SPEED] = p.feedback_speed_m_s
        fp[sk.F_FB_SPEED_NEAR] = p.feedback_speed_near_m_s
        fp[sk.F_FB_RATE] = p.feedback_rate_rad_s
        fp[sk.F_PAD_TIME] = p.pad_time_s
        fp[sk.F_PAD_EPS] = p.pad_velocity_error
        fp[sk.F_PAD_TPRED] = (self.delay_samples + 1) * self.period
        fp[sk.F_LOOKAHEAD] = p.lookahead_s
        fp[sk.F_RANK_H] = self._rank_horizon_s
        fp[sk.F_REF_RATE] = 1.0
        self._fp = fp
        ip = np.zeros(sk.I_SIZE, dtype=np.int64)
        ip[sk.I_VEL_TERM] = ("correct", "thesis", "ignore").index(p.obstacle_velocity.value)
        ip[sk.I_LIMIT_MODE] = ("box", "scale", "clip").index(p.limit_mode)
        ip[sk.I_MAX_PASSES] = p.max_passes
        self._ip = ip
        n = robot.n
        self._k_max = self.sphere_rows.k
        self._p_max = self.plane_rows.n_planes
        self._dist = np.full(self.sphere_rows.size + self.plane_rows.size, np.inf)
        self._active = np.zeros(self.A.shape[0], dtype=np.bool_)
        self._fixed = np.zeros(n, dtype=np.bool_)
        self._out = np.zeros((2, n))
        self._info = np.zeros(sk.INFO_SIZE)
        self._planes_buf = np.zeros((max(self._p_max, 1), 4))
        self._planes_src: tuple[Any, ...] | None = None
        self._refp = np.zeros(25)
        self._ref_src: Reference | None = None
        self._line_src: Reference | None = None  # compiled_step's reference and its refp
        self._line_refp: np.ndarray | None = None
        self._no_spheres = (np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)))
        return True

    def _line_params(self, reference: Reference) -> np.ndarray | None:
        """``refp`` of a line reference (mode 1) if it samples like one, else None.

        A reference with ``start``, ``goal`` and ``duration`` (LinePoseReference) is packed
        and checked against its own ``sample`` at five times; any mismatch (another timing
        law) means None (its ``sample`` must be called every step instead).
        """
        from hrc_kinematics.trajectory import DEFAULT_BLEND_FRACTION
        from hrc_kinematics.transforms import so3_log

        sk = self._sk
        try:
            T0 = np.asarray(reference.start, dtype=float)  # type: ignore[attr-defined]
            T1 = np.asarray(reference.goal, dtype=float)
            t0 = float(getattr(reference, "t_start", 0.0))
            dur = float(reference.duration) - t0
        except (AttributeError, TypeError, ValueError):
            return None
        if T0.shape != (4, 4) or T1.shape != (4, 4) or not dur > 0:
            return None
        refp = np.zeros(25)
        refp[:16] = T0.ravel()
        refp[16:19] = T1[:3, 3] - T0[:3, 3]
        refp[19:22] = so3_log(T0[:3, :3].T @ T1[:3, :3])
        refp[22] = dur
        refp[23] = float(getattr(reference, "_blend", DEFAULT_BLEND_FRACTION))
        refp[24] = t0
        pose, twist = np.empty((4, 4)), np.empty(6)
        for t in t0 + np.array([-0.1, 0.0, 0.13, 0.5, 0.91, 1.2]) * dur:
            sk.reference_sample_kernel(refp, t, pose, twist)
            smp = reference.sample(t)
            if not (np.allclose(pose, smp.pose, atol=1e-12) and np.allclose(twist, smp.twist)):
                return None
        return refp

    def _use_reference(self, reference: Reference) -> None:
        """Compile a line reference into ``refp`` (mode 1), else mode 0 (sampled each step)."""
        sk = self._sk
        self._ref_src = reference
        refp = self._line_params(reference)
        self._ip[sk.I_REF_MODE] = 0 if refp is None else 1
        if refp is not None:
            self._refp[:] = refp

    def _pack_model(self, obstacles: HumanModel) -> tuple[np.ndarray, ...]:
        """The model's spheres (centres, radii, velocities) and planes into the kernel's inputs."""
        sk = self._sk
        planes = obstacles.planes
        if planes is not self._planes_src:
            self._planes_src = planes
            n_pl = min(len(planes), self._p_max)
            for i in range(n_pl):
                self._planes_buf[i, :3] = planes[i].normal
                self._planes_buf[i, 3] = planes[i].offset
            self._ip[sk.I_N_PLANES] = n_pl
        if obstacles.n_spheres:
            return obstacles.centers, obstacles.radii, obstacles.velocities
        return self._no_spheres

    def compiled_step(self, obstacles: HumanModel, reference: Reference) -> tuple[Any, ...] | None:
        """``step_kernel``'s arguments ``lim`` … ``info`` for this model and line reference.

        For a caller that runs CLIKFR steps in its own compiled loop (the guard's rollouts,
        :mod:`hrc_avoidance._guard_kernel`), which sets the per-step entries of ``fp``
        (``F_T_REF``, ``F_REF_RATE``, ``F_DT_PRED``) on its copy. None unless the compiled
        step runs, with delay compensation and without measured feedback, and ``reference``
        samples as a line. The arrays are this controller's buffers: valid until its next
        step.
        """
        p = self.params
        if not self.fused or self.measured_offset is not None or not p.delay_compensation:
            return None
        if reference is not self._line_src:
            self._line_src, self._line_refp = reference, self._line_params(reference)
        if self._line_refp is None:
            return None
        c, r, v = self._pack_model(obstacles)
        ip = self._ip.copy()
        ip[self._sk.I_REF_MODE] = 1
        return (
            self._lim, *self._rob, c, r, v, self._planes_buf, self._line_refp, self._fp, ip,
            self._k_max, self._p_max, self.A, self.b, self.w, self.act, self.one_sided,
            self._dist, self._active, self._fixed, self._out, self._info,
        )  # fmt: skip

    def command(self, q: np.ndarray, dq: np.ndarray, info: np.ndarray) -> Command:
        """The :class:`Command` of a compiled step's output (q, q̇ and its ``info``)."""
        sk = self._sk
        drop = info[sk.INFO_DROP] > 0.5
        cap = int(info[sk.INFO_MIN_CAPSULE])
        return Command(
            q=np.array(q, dtype=float),
            dq=np.array(dq, dtype=float),
            mode=Mode.POSITION_ONLY if drop else Mode.FULL_POSE,
            min_distance=float(info[sk.INFO_MIN_DIST]),
            closest_link=self._cap_names[cap] if cap >= 0 else "",
            active=(),
            solve_time_s=time.perf_counter() - self._t0,
            info={
                "weight_sum": float(info[sk.INFO_WEIGHT_SUM]),
                "passes": int(info[sk.INFO_PASSES]),
                "active_rows": int(info[sk.INFO_ACTIVE]),
            },
        )

    def _step_fused(
        self,
        q_e: np.ndarray,
        dq_prev: np.ndarray,
        t_eval: float,
        obstacles: HumanModel,
        reference: Reference,
    ) -> Command:
        sk = self._sk
        fp, ip = self._fp, self._ip
        if reference is not self._ref_src:
            self._use_reference(reference)
        if self._shift is None:
            fp[sk.F_SHIFT_ON] = 0.0
        else:
            fp[sk.F_SHIFT_ON] = 1.0
            fp[sk.F_SHIFT_P : sk.F_SHIFT_P + 3] = self._shift[0]
            fp[sk.F_SHIFT_R : sk.F_SHIFT_R + 9] = self._shift[1].ravel()
        if ip[sk.I_REF_MODE] == 1:
            fp[sk.F_T_REF] = t_eval
        else:
            smp = reference.sample(t_eval)
            self._refp[:16] = smp.pose.ravel()
            self._refp[16:22] = smp.twist
        c, r, v = self._pack_model(obstacles)
        if obstacles.n_spheres:
            fp[sk.F_DT_PRED] = t_eval - obstacles.stamp
        out, info = self._out, self._info
        sk.step_kernel(
            q_e,
            dq_prev,
            self._lim,
            *self._rob,
            c,
            r,
            v,
            self._planes_buf,
            self._refp,
            fp,
            ip,
            self._k_max,
            self._p_max,
            self.A,
            self.b,
            self.w,
            self.act,
            self.one_sided,
            self._dist,
            self._active,
            self._fixed,
            out,
            info,
        )
        self._q_cmd = out[0].copy()
        self._dq_cmd = out[1].copy()
        return self.command(out[0], out[1], info)

    # Public API.

    def step(self, state: ArmState, obstacles: HumanModel, reference: Reference) -> Command:
        """One period: measured state + obstacles + reference → next joint command."""
        p, T = self.params, self.period
        offset = None
        if p.delay_compensation:
            q_e, dq_prev = self._q_cmd, self._dq_cmd
            t_eval = state.t + self.delay_samples * T
            if self.measured_offset is not None:
                d = self.measured_offset.update(state.q)
                if np.any(d):
                    offset, q_e = d, np.ascontiguousarray(q_e + d)
                    if not p.feedback_tracking:
                        fk = self.robot.fk
                        self._shift = reference_shift(fk(q_e), fk(self._q_cmd))
        else:
            q_e = np.ascontiguousarray(state.q, dtype=np.float64)
            dq_prev = np.ascontiguousarray(state.dq, dtype=np.float64)
            t_eval = state.t
        q_last = self._q_cmd
        self._t0 = time.perf_counter()  # Command.solve_time_s: the solve, not the bookkeeping
        if self.fused:
            cmd = self._step_fused(q_e, dq_prev, t_eval, obstacles, reference)
        else:
            cmd = self._step_numpy(q_e, dq_prev, t_eval, obstacles, reference)
        self._shift = None
        if offset is not None:  # the command that puts the actual arm at q_e + q̇·T
            u = np.clip(self._q_cmd - offset, self._lower, self._upper)
            self._q_cmd = u
            self._dq_cmd = (u - q_last) / T
            cmd = dataclasses.replace(
                cmd,
                q=u.copy(),
                dq=self._dq_cmd.copy(),
                info={**cmd.info, "measured_offset": offset.copy()},
            )
        if self.measured_offset is not None:
            self.measured_offset.record(self._q_cmd)
        return cmd

    def _step_numpy(
        self,
        q_e: np.ndarray,
        dq_prev: np.ndarray,
        t_eval: float,
        obstacles: HumanModel,
        reference: Reference,
    ) -> Command:
        """The reference implementation: row classes + numpy solve + numpy limits."""
        p, T = self.params, self.period
        ctx = self._context(q_e, t_eval, obstacles, reference, dq_prev)
        if self._shift is not None:
            pose = np.array(ctx.pose_des, dtype=float)
            pose[:3, 3] += self._shift[0]
            pose[:3, :3] = self._shift[1] @ pose[:3, :3]
            ctx.pose_des = pose
        A, b, w, act = self.A, self.b, self.w, self.act
        for blk, sl in zip(self._blocks[1:], self._slices[1:], strict=True):
            blk.fill(ctx, A[sl], b[sl], w[sl], act[sl])
        weight_sum = float(act[self._n_task : self._n_obstacle_end].sum())
        ahead_sum = sum(  # far looked-ahead rows (SphereRows.far)
            float(act[sl][blk.far].sum())
            for blk, sl in zip(self._blocks, self._slices, strict=True)
            if getattr(blk, "ahead", False)
        )
        ctx.obstacles_near = weight_sum > p.switch_threshold
        drop = p.functional_redundancy and ctx.obstacles_near
        ctx.drop_orientation = drop
        ctx.drop_ahead_only = drop and weight_sum - ahead_sum <= p.switch_threshold
        sl0 = self._slices[0]
        self.pose_rows.fill(ctx, A[sl0], b[sl0], w[sl0], act[sl0])
        if p.limit_mode == "box":
            step = self._amax * T
            lo = np.maximum(dq_prev - step, -self._vmax)
            hi = np.minimum(dq_prev + step, self._vmax)
            sol = solve_weighted_dls(
                A,
                b,
                w,
                self.one_sided,
                p.damping,
                lo=lo,
                hi=hi,
                max_passes=p.max_passes,
                compiled=False,
            )
        else:
            sol = solve_weighted_dls(
                A, b, w, self.one_sided, p.damping, max_passes=p.max_passes, compiled=False
            )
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
            solve_time_s=time.perf_counter() - self._t0,
            info={
                "weight_sum": weight_sum,
                "passes": sol.passes,
                "active_rows": int(sol.active.sum()),
            },
        )
