"""Real-time NMPC collision avoidance (thesis 4.5) behind the common ``step()`` door.

Per control period: measured state + the τ_d commands already in flight fix the first
samples (thesis 3.20); the obstacles are predicted at constant velocity; one SQP
real-time iteration (Gauss-Newton QP, DAQP) improves the shifted previous plan. If the QP
fails or the solve overruns its budget, the controller follows the shifted previous plan
(while it still keeps its distance rows), then brakes at the acceleration limit — never
an unbounded jump. Every command is finally clamped to acceleration, velocity and
position limits (4.57–4.59).
"""

from __future__ import annotations

import time
from collections import deque

import numpy as np
from hrc_kinematics.geometry import capsule_plane, capsule_sphere
from hrc_kinematics.obstacles import HumanModel, Plane
from numpy.typing import NDArray

from hrc_avoidance.interface import ArmState, Command, Mode, Reference
from hrc_avoidance.nmpc.errors import InvalidNmpcParameter
from hrc_avoidance.nmpc.params import NmpcParams
from hrc_avoidance.nmpc.problem import DUMMY_DISTANCE_M, NmpcProblem, ProblemData
from hrc_avoidance.nmpc.symbolic import Chain

FloatArray = NDArray[np.float64]

__all__ = ["NmpcController"]

ROW_TOLERANCE_M = 1e-3  # a shifted plan violating a distance row by more is not followed


class NmpcController:
    """NMPC avoidance controller (implements :class:`hrc_avoidance.interface.Controller`).

    Attributes:
        name: ``"nmpc"``.
        period: control period (s).
        params: the validated :class:`NmpcParams`.
        problem: the NLP, built once.
        fallbacks: fallbacks since the last :meth:`reset`.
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
        self.chain = Chain.from_robot(robot)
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
        self._plan: FloatArray = np.zeros((0, self.n))  # future commands not yet sent
        self._slack: FloatArray = np.zeros(0)
        self._braking = False  # the current plan is a braking plan, not a solution
        self._sent: deque[FloatArray] = deque(maxlen=max(self.params.delay_steps, 1))
        self._ready = False  # reset() has run
        self.force_failure = False  # test hook: treat the next solves as failed (real path)

    # ------------------------------------------------------------------ Controller door

    def reset(self, state: ArmState) -> None:
        """Forget plan, warm start and delay buffer; the arm is taken to hold ``state.q``.

        The τ_d commands in flight are assumed to be ``state.q`` (an arm at rest, as at the
        start of a run or after a stop).
        """
        q = self._check_state(state)
        self.fallbacks = 0
        self._plan = np.zeros((0, self.n))
        self._slack = np.zeros(0)
        self._braking = False
        self._sent.clear()
        for _ in range(self.params.delay_steps):
            self._sent.append(q.copy())  # commands in flight = hold position
        self._ready = True

    def step(self, state: ArmState, obstacles: HumanModel, reference: Reference) -> Command:
        """One period: returns the command that the arm reaches τ_d + 1 samples later."""
        t_start = time.perf_counter()
        q = self._check_state(state)
        if not self._ready:
            self.reset(state)
        x_prev = self._fixed_states(state, q)
        data = self._data(state, x_prev, obstacles, reference)
        p = self.problem.pack(data)
        lbg, ubg = self.problem.row_bounds(data)
        w0 = self._warm_start(x_prev)
        status, ok, solve_s, iters = "not run", False, 0.0, 0
        w = w0
        for _ in range(self.params.sqp_iterations):
            res = self.problem.sqp_step(w, p, lbg, ubg)
            solve_s += res.solve_time_s
            iters += max(res.iterations, 0)
            status, ok = res.status, res.success
            if not ok:
                break
            w = res.w
        over_budget = solve_s > self.params.budget_s
        mode = Mode.FULL_POSE
        fallback = ""
        if ok and not over_budget and not self.force_failure:
            plan, slack = self.problem.unpack_w(w)
            self._plan, self._slack = plan.copy(), slack.copy()
            self._braking = False
        else:
            self.fallbacks += 1
            why = "forced" if self.force_failure else ("over budget" if ok else status)
            plan, fallback = self._fallback_plan(x_prev, p, data)
            fallback = f"{fallback} ({why})"
            self._plan, self._slack = plan, np.zeros(len(plan))
            self._braking = fallback.startswith("brake")
            mode = Mode.STOPPING if self._braking else Mode.FULL_POSE
        plan_now = self._plan.copy()
        max_slack = float(np.max(self._slack, initial=0.0))
        u = self._clamp(self._plan[0], x_prev)
        if mode is Mode.STOPPING and np.allclose(u, x_prev[1], atol=1e-9):
            mode = Mode.STOPPED
        self._plan = self._plan[1:]
        self._slack = self._slack[1:]
        if self.params.delay_steps > 0:
            self._sent.append(u.copy())  # in flight; the oldest drops out as the arm reaches it
        dq = (u - x_prev[1]) / self.period
        d_min, link = self._min_distance(q, obstacles, state.t)
        info = {
            "qp_status": status,
            "qp_success": ok,
            "qp_iterations": iters,
            "over_budget": over_budget,
            "fallback": fallback,
            "max_slack_m": max_slack,
            "plan": plan_now,  # predicted actual positions at samples k+τ_d+1 … (rad)
            "fixed_states": x_prev,  # x_{−1}, x_0 fixed by the past (rad)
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
        coming positions), preceded by the measured q when τ_d = 1.
        """
        if self.params.delay_steps == 0:
            return np.array([q - np.asarray(state.dq, float) * self.period, q])
        return np.array([q, *self._sent][-2:])

    def _data(
        self, state: ArmState, x_prev: FloatArray, obstacles: HumanModel, reference: Reference
    ) -> ProblemData:
        """Reference and obstacles at the horizon samples k+τ_d+i, i = 1..N."""
        N, K, P, T = self.problem.N, self.problem.K, self.problem.P, self.period
        times = state.t + (self.params.delay_steps + np.arange(1, N + 1)) * T
        samples = [reference.sample(float(t)) for t in times]
        ref_pos = np.array([np.asarray(s.pose)[:3, 3] for s in samples])
        ref_rot = np.array([np.asarray(s.pose)[:3, :3] for s in samples])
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
        )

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
        seg = np.asarray(self.robot.capsule_segments(q))  # type: ignore[attr-defined]
        d = [
            capsule_plane(seg[:, 0], seg[:, 1], self.chain.capsule_radii, pl).distance.min()
            for pl in planes
        ]
        return tuple(planes[i] for i in sorted(np.argsort(d)[:P]))

    def _warm_start(self, x_prev: FloatArray) -> FloatArray:
        """Shifted previous plan, extended at constant velocity (clipped), or hold position."""
        N = self.problem.N
        plan = list(self._plan)
        last, prev = (plan[-1], plan[-2]) if len(plan) >= 2 else (x_prev[1], x_prev[0])
        if not plan:
            prev = last  # no plan yet: hold position
        while len(plan) < N:
            nxt = np.clip(last + (last - prev), self.lower, self.upper)
            plan.append(nxt)
            prev, last = last, nxt
        slack = np.zeros(N)
        slack[: len(self._slack)] = np.maximum(self._slack[:N], 0.0)
        return self.problem.pack_w(np.array(plan[:N]), slack)

    # ------------------------------------------------------------------ failure handling

    def _fallback_plan(
        self, x_prev: FloatArray, p: FloatArray, data: ProblemData
    ) -> tuple[FloatArray, str]:
        """Shifted previous plan if it still keeps its distance rows, else a braking plan."""
        if len(self._plan) and not self._braking:
            w = self._warm_start(x_prev)
            w[self.problem.N * self.n :] = 0.0
            rows = self.problem.distance_rows(w, p, data)[: len(self._plan)]
            if np.all(rows >= -ROW_TOLERANCE_M):
                return self._plan.copy(), "shifted plan"
        return self._braking_plan(x_prev), "brake"

    def _braking_plan(self, x_prev: FloatArray) -> FloatArray:
        """Decelerate every joint at its acceleration limit until it stands still."""
        T = self.period
        x0, v = x_prev[1].copy(), (x_prev[1] - x_prev[0]) / T
        plan = []
        for _ in range(self.problem.N):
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
        T = self.period
        x_1, x0 = x_prev
        pred = 2.0 * x0 - x_1
        u = np.clip(u, pred - self.a_max * T**2, pred + self.a_max * T**2)
        v_up = np.minimum(self.v_max, _braking_speed(self.upper - x0, self.a_max, T))
        v_lo = np.minimum(self.v_max, _braking_speed(x0 - self.lower, self.a_max, T))
        u = np.clip(u, x0 - v_lo * T, x0 + v_up * T)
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
        seg = np.asarray(self.robot.capsule_segments(q))  # type: ignore[attr-defined]
        return capsule_sphere(
            seg[:, 0], seg[:, 1], self.chain.capsule_radii, centers, radii
        ).distance

    def _min_distance(self, q: FloatArray, obstacles: HumanModel, t: float) -> tuple[float, str]:
        """Smallest surface distance of the arm at ``q`` to any sphere or plane, and its capsule."""
        best, link = np.inf, ""
        if obstacles.n_spheres:
            d = self._surface_distances(q, obstacles.predicted_centers(t), obstacles.radii)
            j = int(np.argmin(d.min(axis=1)))
            best, link = float(d.min()), self.chain.capsule_names[j]
        if obstacles.planes:
            seg = np.asarray(self.robot.capsule_segments(q))  # type: ignore[attr-defined]
            for plane in obstacles.planes:
                d = capsule_plane(seg[:, 0], seg[:, 1], self.chain.capsule_radii, plane).distance
                j = int(np.argmin(d))
                if d[j] < best:
                    best, link = float(d[j]), self.chain.capsule_names[j]
        return best, link


def _braking_speed(distance: FloatArray, a_max: FloatArray, period: float) -> FloatArray:
    """Largest speed toward a limit ``distance`` away that can still stop before it (rad/s)."""
    x = np.maximum(distance, 0.0)
    return a_max * (-period + np.sqrt(period * period + 2.0 * x / a_max))
