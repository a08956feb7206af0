"""Real-time NMPC collision avoidance (thesis 4.5) behind the common ``step()`` door.

Per control period: measured state + the τ_d commands already in flight fix the first
samples (thesis 3.20), corrected by the filtered offset between the measured joints and
the commands the model says the arm has reached (Smith predictor,
:mod:`hrc_avoidance.smith`; zero for an exact arm); the obstacles are predicted at
constant velocity and every sphere row keeps the speed-dependent separation of
:mod:`hrc_avoidance.separation`; one SQP real-time iteration (Gauss-Newton QP, DAQP)
improves the shifted previous plan. The plan is in *actual* joint positions; the command
sent is its first sample minus the offset.

Fallback chain, when the QP fails or the solve overruns its budget (each kind counted in
``fallback_counts``):

1. ``shifted_plan``: the rest of the last *solved* plan, if it still keeps its distance
   rows against the re-predicted obstacles;
2. ``clikfr``: one step of a CLIKFR controller kept beside the NMPC (same robot, limits,
   period and delay; ~13 µs), its command memory synced to the NMPC's last two commands
   first. Braking alone does not avoid an obstacle that keeps coming: on
   ``elfin5_dynamic_headon`` at 750–1000 mm/s, failing solves near the pass gave
   −8 … −83 mm with braking and stay ≥ 5.8 mm with this chain (README.md, test_nmpc.py);
3. ``brake``: decelerate at the acceleration limit.

Each candidate is predicted over the horizon; the first whose distance rows hold is
taken, else the one with the best worst row (:meth:`NmpcController._fallback`).

Every command is finally clamped to acceleration, velocity and position limits
(4.57–4.59): never an unbounded jump.
"""

from __future__ import annotations

import dataclasses
import time
from collections import deque

import numpy as np
from hrc_kinematics.geometry import capsule_plane, capsule_sphere
from hrc_kinematics.limits import braking_speed
from hrc_kinematics.obstacles import HumanModel, Plane
from hrc_kinematics.separation import separation
from hrc_kinematics.trajectory import LinePoseReference
from numpy.typing import NDArray

from hrc_avoidance.controllers import make_controller
from hrc_avoidance.errors import AvoidanceError
from hrc_avoidance.interface import ArmState, Command, Controller, Mode, Reference
from hrc_avoidance.nmpc.errors import InvalidNmpcParameter, NmpcError
from hrc_avoidance.nmpc.params import NmpcParams
from hrc_avoidance.nmpc.problem import DUMMY_DISTANCE_M, NmpcProblem, ProblemData
from hrc_avoidance.nmpc.symbolic import Chain
from hrc_avoidance.separation import SeparationPad
from hrc_avoidance.smith import MeasuredOffset, reference_shift

FloatArray = NDArray[np.float64]

__all__ = ["FALLBACK_KINDS", "NmpcController"]

ROW_TOLERANCE_M = 1e-3  # a shifted plan violating a distance row by more is not followed
FALLBACK_KINDS = ("shifted_plan", "clikfr", "brake")  # the chain, in order
# The clamp keeps commands this much (relative) inside the velocity/acceleration limits, so
# that an arm re-deriving v = Δq/T never sees a limit exceeded by round-off: at the velocity
# limit for 2 s the NMPC's and hrc_sim's command histories drifted 1e-12 rad apart (clamped).
LIMIT_SHRINK = 1.0 - 1e-9
CLIKFR_SPHERE_SLOTS = 16  # CLIKFR's default sphere rows; the nearest spheres fill them


class NmpcController:
    """NMPC avoidance controller (implements :class:`hrc_avoidance.interface.Controller`).

    Attributes:
        name: ``"nmpc"``.
        period: control period (s).
        params: the validated :class:`NmpcParams`.
        problem: the NLP, built once.
        fallbacks: fallbacks since the last :meth:`reset`.
        fallback_counts: the same per kind (:data:`FALLBACK_KINDS`).
        clikfr: the fallback CLIKFR (None with ``fallback="brake"``).
        pad: the separation pad of the sphere rows (``SeparationPad``).
        measured_offset: the Smith-predictor correction (None: off or τ_d = 0).
        budget_s: solve-time budget (s), from the params; measured on ``budget_clock``.
        force_failure: test hook, treat every solve as failed (the real fallback path).
    """

    name = "nmpc"

    def __init__(
        self, robot: object, params: NmpcParams | None = None, *, limits: object | None = None
    ) -> None:
        """Build the NLP once; ``limits`` (e.g. a scenario's) override ``robot.limits``."""
        self.params = params or NmpcParams()
        self.period = self.params.period_s
        self.robot = robot
        lim = limits if limits is not None else robot.limits  # type: ignore[attr-defined]
        model = getattr(robot, "model", robot)
        self.chain = Chain.from_robot(robot)  # the capsules a joint moves (moving_capsules)
        self._caps = np.array(
            getattr(robot, "moving_capsules", range(self.chain.m)), dtype=np.int64
        )
        if self.chain.m == 0:
            raise InvalidNmpcParameter("robot", getattr(robot, "name", robot), "has no capsules")
        self.lower, self.upper = np.asarray(lim.lower, float), np.asarray(lim.upper, float)
        self.v_max, self.a_max = (
            np.asarray(lim.velocity, float),
            np.asarray(lim.acceleration, float),
        )
        self.problem = NmpcProblem(
            self.chain,
            self.lower,
            self.upper,
            self.v_max,
            self.a_max,
            tuple(getattr(model, "task_space", (0, 1, 2, 3, 4, 5))),
            self.params,
        )
        self.n = self.chain.n
        self.fallbacks = 0
        self.fallback_counts = dict.fromkeys(FALLBACK_KINDS, 0)
        self.budget_s = self.params.budget_s
        self._thread_clock = self.params.budget_clock == "thread"
        self._plan: FloatArray = np.zeros((0, self.n))  # future commands not yet sent
        self._slack: FloatArray = np.zeros(0)
        self._knots: NDArray[np.bool_] = np.zeros(0, dtype=bool)  # see info["plan_knots"]
        self._plan_solved = False  # the current plan comes from a solve (may be shifted on)
        # samples left of that plan's N_p fine steps: only these are followed as a fallback
        # (after them the plan is linear between coarse knots, not a per-sample motion)
        self._fine_left = 0
        self._sent: deque[FloatArray] = deque(maxlen=max(self.params.delay_steps, 1))
        self._ready = False  # reset() has run
        self.force_failure = False
        prm = self.params
        self.pad = SeparationPad(prm.sphere_margin_m, prm.pad_time_s, prm.pad_velocity_error)
        self.measured_offset: MeasuredOffset | None = None
        if prm.measured_feedback and prm.delay_steps >= 1:
            self.measured_offset = MeasuredOffset(
                self.n, prm.delay_steps, self.period, prm.feedback_filter_s
            )
        self._offset: FloatArray = np.zeros(self.n)
        self.clikfr: Controller | None = None
        if self.params.fallback == "clikfr":
            self.clikfr = self._make_clikfr(lim)

    # ------------------------------------------------------------------ Controller door

    def reset(self, state: ArmState) -> None:
        """Forget plan, warm start and delay buffer; the arm is taken to hold ``state.q``.

        The τ_d commands in flight are assumed to be ``state.q`` (an arm at rest, as at the
        start of a run or after a stop).
        """
        q = self._check_state(state)
        self.fallbacks = 0
        self.fallback_counts = dict.fromkeys(FALLBACK_KINDS, 0)
        self._plan = np.zeros((0, self.n))
        self._slack = np.zeros(0)
        self._knots = np.zeros(0, dtype=bool)
        self._plan_solved = False
        self._fine_left = 0
        self._sent.clear()
        for _ in range(self.params.delay_steps):
            self._sent.append(q.copy())  # commands in flight = hold position
        if self.measured_offset is not None:
            self.measured_offset.reset(q)
        self._offset = np.zeros(self.n)
        if self.clikfr is not None:
            self.clikfr.reset(state)
        self._ready = True

    def override(self, u: FloatArray) -> None:
        """The command of this step was not sent: ``u`` was (a supervisor's choice).

        The commands in flight are corrected and the rest of the plan is no longer one the
        arm can follow (not a shifted-plan fallback; still the next warm start).

        Raises:
            InvalidNmpcParameter: wrong shape, non-finite, or with a measured offset (its
                filter has recorded the NMPC's own command).
        """
        u = np.array(u, dtype=float).reshape(-1)
        if u.shape != (self.n,) or not np.all(np.isfinite(u)):
            raise InvalidNmpcParameter("override", u, f"must be ({self.n},) and finite")
        if self.measured_offset is not None:
            raise InvalidNmpcParameter("override", u, "not with measured_feedback")
        if self.params.delay_steps > 0 and self._sent:
            self._sent[-1] = u.copy()
        self._plan_solved = False
        self._fine_left = 0

    def step(self, state: ArmState, obstacles: HumanModel, reference: Reference) -> Command:
        """One period: returns the command that the arm reaches τ_d + 1 samples later."""
        t_start = time.perf_counter()
        q = self._check_state(state)
        if not self._ready:
            self.reset(state)
        if self.measured_offset is not None:
            self._offset = self.measured_offset.update(q)
        x_prev = self._fixed_states(state, q)
        w0 = self._warm_start(x_prev)
        data = self._data(state, x_prev, obstacles, reference, w0)
        p = self.problem.pack(data)
        lbg, ubg = self.problem.row_bounds(data)
        status, ok, solve_s, solve_cpu_s, iters = "not run", False, 0.0, 0.0, 0
        w = w0
        for _ in range(self.params.sqp_iterations):
            res = self.problem.sqp_step(w, p, lbg, ubg)
            solve_s += res.solve_time_s
            solve_cpu_s += res.cpu_time_s
            iters += max(res.iterations, 0)
            status, ok = res.status, res.success
            if not ok:
                break
            w = res.w
        budget_time_s = solve_cpu_s if self._thread_clock else solve_s
        over_budget = budget_time_s > self.budget_s
        mode = Mode.FULL_POSE
        fallback, kind = "", ""
        fallback_s = 0.0
        if ok and not over_budget and not self.force_failure:
            plan, slack = self.problem.unpack_w(w)
            self._plan = self._per_sample(plan, x_prev[1])
            self._knots = np.zeros(len(self._plan), dtype=bool)
            self._knots[self.problem.offsets - 1] = True
            self._slack = np.repeat(slack, self.problem.steps)
            self._plan_solved = True
            self._fine_left = self.params.horizon  # samples of the plan from fine steps
        else:
            t_fb = time.perf_counter()
            self.fallbacks += 1
            why = "forced" if self.force_failure else ("over budget" if ok else status)
            plan, kind, mode = self._fallback(state, x_prev, p, data, obstacles, reference)
            self.fallback_counts[kind] += 1
            fallback = f"{kind} ({why})"
            if kind != "shifted_plan":  # a CLIKFR step or a braking plan: real samples
                self._knots = np.ones(len(plan), dtype=bool)
            self._plan, self._slack = plan, np.zeros(len(plan))
            self._plan_solved = kind == "shifted_plan"
            fallback_s = time.perf_counter() - t_fb
        plan_now = self._plan.copy()
        knots_now = self._knots.copy()
        max_slack = float(np.max(self._slack, initial=0.0))
        x1 = self._clamp(self._plan[0], x_prev)  # the actual position this command aims at
        if mode is Mode.STOPPING and np.allclose(x1, x_prev[1], atol=1e-9):
            mode = Mode.STOPPED
        self._plan = self._plan[1:]
        self._knots = self._knots[1:]
        self._slack = self._slack[1:]
        self._fine_left -= 1
        dq = (x1 - x_prev[1]) / self.period
        u = x1
        if np.any(self._offset):  # the command that puts the actual arm at x1 (module doc)
            u = np.clip(x1 - self._offset, self.lower, self.upper)
        if self.params.delay_steps > 0:
            self._sent.append(u.copy())  # in flight; the oldest drops out as the arm reaches it
        if self.measured_offset is not None:
            self.measured_offset.record(u)
        d_min, link = self._min_distance(q, obstacles, state.t)
        info = {
            "qp_status": status,
            "qp_success": ok,
            "qp_iterations": iters,
            "over_budget": over_budget,
            "budget_clock": self.params.budget_clock,
            "budget_time_s": budget_time_s,  # the solve time compared with budget_s
            "solve_cpu_s": solve_cpu_s,
            "fallback": fallback,  # "kind (why)" or ""
            "fallback_kind": kind,
            "fallback_counts": dict(self.fallback_counts),
            "fallback_time_s": fallback_s,
            "max_slack_m": max_slack,
            # predicted actual positions at samples k+τ_d+1 … (rad), one per sample: the N_p
            # fine steps, then linear between the coarse knots
            "plan": plan_now,
            # True where a plan sample is a decision step's knot (or a real sample of a
            # fallback), False where it is linear between two knots
            "plan_knots": knots_now,
            "fixed_states": x_prev,  # x_{−1}, x_0 fixed by the past (rad)
            # (L, k, 3) sphere positions the tail rows keep x_N clear of (active slots)
            "tail_centers": data.tail_centers[:, data.sphere_active]
            if data.tail_centers is not None
            else np.zeros((0, 0, 3)),
            "measured_offset": self._offset.copy(),  # Smith correction d̂ in x_prev (rad)
            "max_pad_m": float(np.max(data.sphere_pads[:, :, data.sphere_active], initial=0.0))
            if data.sphere_pads is not None
            else self.params.sphere_margin_m,
            "codegen": self.problem.codegen_used,
            "step_time_s": time.perf_counter() - t_start,
        }
        return Command(
            q=u,
            dq=dq,
            mode=mode,
            min_distance=d_min,
            closest_link=link,
            solve_time_s=solve_s,
            fallbacks=self.fallbacks,
            info=info,
        )

    # ------------------------------------------------------------------ prediction model

    def _fixed_states(self, state: ArmState, q: FloatArray) -> FloatArray:
        """(2, n) actual positions x_{−1}, x_0 at samples k+τ_d−1, k+τ_d (3.20).

        τ_d = 0: the measured q and q − q̇·T (backward difference, as the encoders give);
        τ_d ≥ 1: the commands in flight (the arm is position controlled, so they *are* the
        coming positions) plus the measured offset d̂ (Smith predictor, zero for an exact
        arm), preceded by the measured q when τ_d = 1.
        """
        if self.params.delay_steps == 0:
            return np.array([q - np.asarray(state.dq, float) * self.period, q])
        xs = np.array([q, *self._sent][-2:])
        if np.any(self._offset):
            xs[2 - min(self.params.delay_steps, 2) :] += self._offset
        return xs

    def _data(
        self,
        state: ArmState,
        x_prev: FloatArray,
        obstacles: HumanModel,
        reference: Reference,
        w0: FloatArray | None = None,
    ) -> ProblemData:
        """Reference, obstacles and sphere pads at the horizon samples k+τ_d+i, i = 1..N.

        The pads use the arm speeds of the plan ``w0`` the QP is linearized at (default:
        the warm start from ``x_prev``).
        """
        N, K, P, T = self.problem.N, self.problem.K, self.problem.P, self.period
        times = state.t + (self.params.delay_steps + self.problem.offsets) * T
        samples = [reference.sample(float(t)) for t in times]
        ref_pos = np.array([np.asarray(s.pose)[:3, 3] for s in samples])
        ref_rot = np.array([np.asarray(s.pose)[:3, :3] for s in samples])
        if np.any(self._offset) and not self.params.feedback_tracking:
            fk = self.robot.fk  # type: ignore[attr-defined]
            dp, dR = reference_shift(fk(x_prev[1]), fk(x_prev[1] - self._offset))
            ref_pos = ref_pos + dp
            ref_rot = np.einsum("ij,njk->nik", dR, ref_rot)
        centers = np.zeros((N, K, 3))
        radii = np.zeros(K)
        active = np.zeros(K, dtype=bool)
        centers[:] = DUMMY_DISTANCE_M  # padded slots: far away, and their rows are disabled
        if obstacles.n_spheres:
            idx = self._closest_spheres(x_prev[1], obstacles, K)
            c = obstacles.centers[idx] + obstacles.velocities[idx] * (state.t - obstacles.stamp)
            v = obstacles.velocities[idx]
            centers[:, : len(idx)] = c[None] + (times - state.t)[:, None, None] * v[None]
            radii[: len(idx)] = obstacles.radii[idx]
            active[: len(idx)] = True
        if obstacles.n_spheres:  # the plan the QP is linearized at
            w0 = self._warm_start(x_prev) if w0 is None else w0
            plan = w0[: N * self.n].reshape(N, self.n)
        L = self.params.tail_points
        tail = np.full((L, K, 3), DUMMY_DISTANCE_M)
        if obstacles.n_spheres and L:
            t_tail = times[-1] + self.params.tail_s * np.arange(1, L + 1) / L - state.t
            tail[:, : len(idx)] = c[None] + t_tail[:, None, None] * v[None]
            if self.params.tail_lookahead_s > self.params.tail_s:
                tau = self._closest_approach(
                    plan[-1], c + (times[-1] - state.t) * v, v, radii[: len(idx)]
                )
                t_last = times[-1] - state.t + np.maximum(tau, self.params.tail_s)
                tail[-1, : len(idx)] = c + t_last[:, None] * v
        pads = None
        want_pads = not self.pad.is_constant
        coarse = N > self.params.horizon
        if obstacles.n_spheres and (want_pads or coarse):
            # capsules at x_0 and every plan step, and each sphere's nearest point on them
            segs = np.array([self._segments(x) for x in (x_prev[1], *plan)])  # (N+1, m, 2, 3)
            a, b = segs[1:, :, 0], segs[1:, :, 1]
            t_axis = _axis_parameter(a, b - a, centers)
            if want_pads:
                speeds = np.zeros(K)
                speeds[: len(idx)] = np.linalg.norm(v, axis=1)
                pads = self._sphere_pads(segs, t_axis, speeds, times - obstacles.stamp)
            if coarse:
                # at the coarse knots a receding sphere's row keeps d_s only, no speed pad:
                # padded against its far-ahead position (≈ 0.9 m at 3 m/s, 0.77 s ahead) it
                # pulled the arm back toward it (head-on 3000 mm/s: −35 mm); with no row
                # at all the plan ran through it between fine re-plans (planar thesis row:
                # knots 4 mm from the sphere, the guard braked 31 periods, t/T 1.00 → 1.31)
                vel = np.zeros((K, 3))
                vel[: len(idx)] = v
                receding = self._receding(segs[1:], t_axis, centers, vel)
                receding[: self.params.horizon] = False
                if pads is None:
                    pads = np.full(receding.shape, self.params.sphere_margin_m)
                pads = np.where(receding, self.params.sphere_margin_m, pads)
        normals = np.tile([0.0, 0.0, 1.0], (P, 1))
        offsets = np.full(P, DUMMY_DISTANCE_M)
        pl_active = np.zeros(P, dtype=bool)
        for i, plane in enumerate(self._closest_planes(x_prev[1], obstacles, P)):
            normals[i], offsets[i], pl_active[i] = plane.normal, plane.offset, True
        return ProblemData(
            x_prev=x_prev,
            ref_pos=ref_pos,
            ref_rot=ref_rot,
            centers=centers,
            radii=radii,
            sphere_active=active,
            plane_normals=normals,
            plane_offsets=offsets,
            plane_active=pl_active,
            sphere_pads=pads,
            tail_centers=tail,
        )

    def _receding(
        self, segs: FloatArray, t_axis: FloatArray, centers: FloatArray, vel: FloatArray
    ) -> NDArray[np.bool_]:
        """(N, m, K) True where sphere k moves away from capsule j's nearest point at step i.

        ``segs`` (N, m, 2, 3): the capsules at the plan steps; ``t_axis`` (N, m, K): the
        nearest point's axis parameter. The sphere's own velocity · the offset from that
        point (on the plan the QP is linearized at) to the centre > 0. The sphere's, not the
        relative velocity: an arm fleeing faster than a sphere that chases it keeps that
        sphere's rows (random crossings, 1200 files: 97.0 % collision-free with this test,
        96.6 % with the relative velocity).
        """
        a, ab = segs[:, :, 0], segs[:, :, 1] - segs[:, :, 0]  # (N, m, 3)
        p = a[:, :, None, :] + t_axis[..., None] * ab[:, :, None, :]
        return np.einsum("nmkx,kx->nmk", centers[:, None] - p, vel) > 0.0

    def _sphere_pads(
        self, segs: FloatArray, t_axis: FloatArray, speeds: FloatArray, t_pred: FloatArray
    ) -> FloatArray:
        """(N, m, K) pads ``d_s + t_u·‖ṗ_ijk‖ + (t_u + ε·t_i)·‖ĉ_k‖`` (problem.py, C4).

        ``segs`` (N+1, m, 2, 3): the capsules at x_0 and the plan steps; ``t_axis``
        (N, m, K): the axis parameter of capsule j's point nearest sphere k at step i.
        ``ṗ_ijk`` is that point's velocity between plan steps i−1 and i (x_0 before the
        first): ``(1−t)·ȧ + t·ḃ``, the end-point velocities by finite difference over each
        step's length.
        """
        dts = self.problem.dts[:, None, None]  # each step's length (s)
        a, b = segs[1:, :, 0], segs[1:, :, 1]  # (N, m, 3)
        va, vb = (a - segs[:-1, :, 0]) / dts, (b - segs[:-1, :, 1]) / dts
        t = t_axis
        vel = (1.0 - t)[..., None] * va[:, :, None, :] + t[..., None] * vb[:, :, None, :]
        arm = np.linalg.norm(vel, axis=-1)
        return self.pad(arm, speeds[None, None, :], np.asarray(t_pred)[:, None, None])

    def _closest_approach(
        self, q: FloatArray, c: FloatArray, v: FloatArray, r: FloatArray
    ) -> FloatArray:
        """(k,) time in [0, tail_lookahead_s] of each sphere's nearest approach to the arm.

        Each straight path (from ``c`` at velocity ``v``) is sampled every 0.05 s against the
        capsules at ``q``.
        """
        taus = np.arange(0.0, self.params.tail_lookahead_s + 1e-9, 0.05)
        pts = c[:, None, :] + taus[None, :, None] * v[:, None, :]  # (k, S, 3)
        d = self._surface_distances(q, pts.reshape(-1, 3), np.repeat(r, len(taus)))
        return taus[np.argmin(d.min(axis=0).reshape(len(c), len(taus)), axis=1)]

    def _closest_spheres(self, q: FloatArray, obstacles: HumanModel, K: int) -> NDArray[np.int64]:
        """Indices of the (at most K) spheres nearest to the arm's capsules at ``q``."""
        k = obstacles.n_spheres
        if k <= K:
            return np.arange(k)
        d = self._surface_distances(q, obstacles.centers, obstacles.radii).min(axis=0)
        return np.sort(np.argsort(d)[:K])

    def _closest_planes(self, q: FloatArray, obstacles: HumanModel, P: int) -> tuple[Plane, ...]:
        """The (at most P) planes nearest to the arm's capsules at ``q``."""
        planes = obstacles.planes
        if len(planes) <= P:
            return planes
        seg = self._segments(q)
        d = [
            capsule_plane(seg[:, 0], seg[:, 1], self.chain.capsule_radii, pl).distance.min()
            for pl in planes
        ]
        return tuple(planes[i] for i in sorted(np.argsort(d)[:P]))

    def _warm_start(self, x_prev: FloatArray) -> FloatArray:
        """Shifted previous plan, extended at constant velocity (clipped); none: from x_0.

        Without a plan (after reset: at rest, i.e. hold; after a CLIKFR fallback step) the
        extension starts from the fixed states at their current velocity.
        """
        S, at = self.problem.samples, self.problem.offsets - 1
        plan = list(self._plan)
        last, prev = (plan[-1], plan[-2]) if len(plan) >= 2 else (x_prev[1], x_prev[0])
        while len(plan) < S:
            nxt = np.clip(last + (last - prev), self.lower, self.upper)
            plan.append(nxt)
            prev, last = last, nxt
        slack = np.zeros(S)
        slack[: len(self._slack)] = np.maximum(self._slack[:S], 0.0)
        return self.problem.pack_w(np.array(plan[:S])[at], slack[at])

    def _per_sample(self, knots: FloatArray, x0: FloatArray) -> FloatArray:
        """(S, n) plan at every sample from the (N, n) plan at the steps' knots (linear)."""
        off = self.problem.offsets
        if off[-1] == len(off):  # uniform horizon: the knots are the samples
            return np.array(knots, dtype=float)
        t = np.concatenate([[0], off])
        vals = np.vstack([x0, knots])
        s = np.arange(1, off[-1] + 1)
        return np.column_stack([np.interp(s, t, vals[:, j]) for j in range(self.n)])

    # ------------------------------------------------------------------ failure handling

    def _fallback(
        self,
        state: ArmState,
        x_prev: FloatArray,
        p: FloatArray,
        data: ProblemData,
        obstacles: HumanModel,
        reference: Reference,
    ) -> tuple[FloatArray, str, Mode]:
        """(plan, kind, mode) of the fallback chain (module doc).

        Each candidate is predicted over the horizon against the re-predicted obstacles and
        scored by its worst distance row (≈ m beyond the margin): the rest of the last
        solved plan with its constant-velocity extension (an RTI plan has no terminal
        condition, its tail may head into the obstacle), a CLIKFR rollout (N steps × ~13 µs,
        clamped), a braking plan. The first candidate in that order whose rows hold is
        taken; if none holds, the one with the best score (the earlier on a tie): a shifted
        plan slightly inside the margin beats a CLIKFR escape that comes too late, and
        braking beats both in front of an obstacle that does not move.
        """
        N, at, fine = self.problem.N, self.problem.offsets - 1, self.params.horizon
        S = self.problem.samples
        candidates: list[tuple[str, FloatArray, Mode, FloatArray]] = []  # kind, sent, mode, w
        if len(self._plan) and self._plan_solved and self._fine_left > 0:
            w = self._warm_start(x_prev)
            w[N * self.n :] = 0.0
            candidates.append(("shifted_plan", self._plan.copy(), Mode.FULL_POSE, w))
        if self.clikfr is not None:
            out = self._clikfr_rollout(state, x_prev, obstacles, reference, fine)
            if out is not None:
                plan, mode = out
                plan = np.vstack([plan, np.repeat(plan[-1:], S - fine, axis=0)])  # unscored
                candidates.append(("clikfr", plan[:1], mode, self.problem.pack_w(plan[at])))
        brake = self._braking_plan(x_prev)
        candidates.append(("brake", brake, Mode.STOPPING, self.problem.pack_w(brake[at])))
        best, best_score = candidates[-1], -np.inf
        for cand in candidates:
            # scored over the N_p fine steps (with the tail rows when there are no coarse
            # steps): the window the fallbacks were built and measured for
            score = float(np.min(self.problem.distance_rows(cand[3], p, data)[:fine]))
            if score >= -ROW_TOLERANCE_M:
                best = cand
                break
            if score > best_score:
                best, best_score = cand, score
        return best[1], best[0], best[2]

    def _make_clikfr(self, limits: object) -> Controller:
        """The fallback CLIKFR with the NMPC's limits, period and delay, warmed up once.

        The warm-up step loads the compiled kernel (~20 ms on first use) here, not on the
        first failing step.
        """
        # The NMPC hands CLIKFR its own (offset-corrected) prediction by ``sync``: CLIKFR's
        # own measured feedback would compare the readings with synced, never-sent commands.
        # No predictive guard either: the fallback is itself one candidate scored over the
        # horizon, and a guard would roll out 45 steps inside each of its N steps. No goal
        # recovery of its own: it tracks the reference the NMPC tracks (the NMPC's recovery,
        # outside, re-plans that); CLIKFR's own would re-plan during the task (stop 27).
        params = {
            "guard": False,
            **(self.params.clikfr_params or {}),
            "joint_limits": limits,
            "measured_feedback": False,
            "recovery": False,
        }
        ctrl = make_controller(
            "clikfr",
            self.robot,
            params,
            period=self.period,
            delay_samples=self.params.delay_steps,
        )
        if not callable(getattr(ctrl, "sync", None)):
            raise NmpcError("the fallback CLIKFR has no sync(q_cmd, dq_cmd) for its memory")
        lo, hi = np.nan_to_num(self.lower, neginf=-1.0), np.nan_to_num(self.upper, posinf=1.0)
        q = 0.5 * (lo + hi)
        pose = np.asarray(self.robot.fk(q))  # type: ignore[attr-defined]
        st = ArmState(q, np.zeros(self.n), 0.0)
        probe = HumanModel(centers=[pose[:3, 3] + 0.5], radii=[0.05])
        ctrl.reset(st)
        ctrl.step(st, probe, LinePoseReference(pose, pose, 1.0))
        return ctrl

    def _clikfr_rollout(
        self,
        state: ArmState,
        x_prev: FloatArray,
        obstacles: HumanModel,
        reference: Reference,
        steps: int,
    ) -> tuple[FloatArray, Mode] | None:
        """(steps, n) clamped CLIKFR commands from the NMPC's history, first mode; None: failed.

        CLIKFR integrates from its last command (``q_e = q_cmd``, ``q̇_prev = q̇_cmd``,
        obstacles at ``t + τ_d T``: the same fixed state x_0 as the NMPC's, see
        :meth:`_fixed_states`), so its memory is set (``CLIKFR.sync``) to x_0 and
        (x_0 − x_{−1})/T first, and to each clamped command of the rollout after it. The
        rollout is in the NMPC's actual-position coordinates (offset included); step()
        subtracts the offset from the one command sent. Only the first command is sent;
        the next fallback step syncs again.
        """
        clik = self.clikfr
        assert clik is not None
        T = self.period
        slots = getattr(getattr(clik, "sphere_rows", None), "k", CLIKFR_SPHERE_SLOTS)
        if obstacles.n_spheres > slots:  # CLIKFR keeps the first spheres: give it the nearest
            idx = self._closest_spheres(x_prev[1], obstacles, slots)
            obstacles = dataclasses.replace(
                obstacles,
                centers=obstacles.centers[idx],
                radii=obstacles.radii[idx],
                velocities=obstacles.velocities[idx],
                ids=obstacles.ids[idx],
            )
        x_1, x0 = x_prev
        plan, mode = [], Mode.FULL_POSE
        for j in range(steps):
            clik.sync(x0, (x0 - x_1) / T)  # type: ignore[attr-defined]
            st = ArmState(state.q, state.dq, state.t + j * T)  # CLIKFR reads only t here
            try:
                cmd = clik.step(st, obstacles, reference)
            except (AvoidanceError, ArithmeticError, np.linalg.LinAlgError, ValueError):
                return None
            if not np.all(np.isfinite(cmd.q)):
                return None
            u = self._clamp(np.asarray(cmd.q, dtype=float), np.array([x_1, x0]))
            plan.append(u)
            mode = cmd.mode if j == 0 else mode
            x_1, x0 = x0, u
        return np.array(plan), mode

    def _braking_plan(self, x_prev: FloatArray) -> FloatArray:
        """Decelerate every joint at its acceleration limit until it stands still."""
        T = self.period
        x0, v = x_prev[1].copy(), (x_prev[1] - x_prev[0]) / T
        plan = []
        for _ in range(self.problem.samples):
            v = np.sign(v) * np.maximum(np.abs(v) - self.a_max * T, 0.0)
            x0 = np.clip(x0 + v * T, self.lower, self.upper)
            plan.append(x0.copy())
        return np.array(plan)

    def _clamp(self, u: FloatArray, x_prev: FloatArray) -> FloatArray:
        """Acceleration, velocity, then position clamp of a command (4.57–4.59).

        The velocity bound also includes the braking bound toward each position limit
        (``v·T + v²/(2a) ≤ distance``, the same rule as hrc_sim's DelayedArm), so that a
        command never needs more than ``a_max`` later to respect 4.57.
        """
        T, a_max = self.period, self.a_max * LIMIT_SHRINK
        x_1, x0 = x_prev
        pred = 2.0 * x0 - x_1
        u = np.clip(u, pred - a_max * T**2, pred + a_max * T**2)
        v_up = np.minimum(self.v_max, braking_speed(self.upper - x0, self.a_max, T))
        v_lo = np.minimum(self.v_max, braking_speed(x0 - self.lower, self.a_max, T))
        u = np.clip(u, x0 - v_lo * LIMIT_SHRINK * T, x0 + v_up * LIMIT_SHRINK * T)
        return np.clip(u, self.lower, self.upper)

    # ------------------------------------------------------------------ helpers

    def _check_state(self, state: ArmState) -> FloatArray:
        q = np.asarray(state.q, dtype=float).reshape(-1)
        dq = np.asarray(state.dq, dtype=float).reshape(-1)
        if q.shape != (self.n,) or dq.shape != (self.n,):
            raise InvalidNmpcParameter(
                "state", (q.shape, dq.shape), f"q and dq must be ({self.n},)"
            )
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq)) and np.isfinite(state.t)):
            raise InvalidNmpcParameter("state", state, "non-finite q, dq or t")
        return q

    def _surface_distances(
        self, q: FloatArray, centers: FloatArray, radii: FloatArray
    ) -> FloatArray:
        """(m, k) capsule–sphere surface distances at ``q`` (m), via hrc_kinematics.geometry."""
        seg = self._segments(q)
        return capsule_sphere(
            seg[:, 0], seg[:, 1], self.chain.capsule_radii, centers, radii
        ).distance

    def _segments(self, q: FloatArray) -> FloatArray:
        """(m, 2, 3) end points of the chain's capsules (those a joint moves) at ``q``."""
        seg = np.asarray(self.robot.capsule_segments(q))  # type: ignore[attr-defined]
        return seg[self._caps]

    def _min_distance(self, q: FloatArray, obstacles: HumanModel, t: float) -> tuple[float, str]:
        """Smallest surface distance of the arm at ``q`` to any sphere or plane, and its capsule."""
        seg = self._segments(q)
        sep = separation((seg, self.chain.capsule_radii), obstacles, t)
        return sep.distance, self.chain.capsule_names[sep.capsule] if sep.capsule >= 0 else ""


def _axis_parameter(a: FloatArray, ab: FloatArray, centers: FloatArray) -> FloatArray:
    """(N, m, K) parameter in [0, 1] of the point on each capsule axis nearest each centre.

    ``a``, ``ab``: (N, m, 3) axis starts and directions per step; ``centers``: (N, K, 3).
    """
    den = np.maximum(np.einsum("nmx,nmx->nm", ab, ab), 1e-12)
    rel = centers[:, None, :, :] - a[:, :, None, :]  # (N, m, K, 3)
    return np.clip(np.einsum("nmkx,nmx->nmk", rel, ab) / den[:, :, None], 0.0, 1.0)
