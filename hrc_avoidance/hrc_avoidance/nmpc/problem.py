r"""The NMPC optimal-control problem (thesis 4.54–4.64), lifted and solved by SQP-RTI.

Symbols (one table, as in mink's derivations):

=========  ==============================================================================
n, N       joints, decision steps: N_p steps of T, then ``coarse_steps`` of ``f·T``
dt_i       length of step i (T or f·T); o_i = Σ_{j≤i} dt_j / T its sample offset
τ_d        delay in samples: the arm reaches command ``u_k`` at sample ``k+1+τ_d`` (3.20)
x_i        predicted actual joint position at sample ``k+τ_d+o_i``, i = 1..N (decision var.)
x_0, x_-1  the last two actual positions already fixed by past commands / measurement
s_i ≥ 0    slack of every distance row at step i (one per step, exact L1 penalty)
m, K, P    capsules, sphere slots, plane slots (fixed; unused slots padded, rows disabled)
=========  ==============================================================================

Decision vector ``w = [x_1 … x_N, s_1 … s_N]`` — joint positions, not single-shooting
increments (the Hessian is block-banded). The commanded positions are the x_i themselves
(``u_{k+i−1} = x_i``), so the delay enters only through which samples are fixed and at
which times the reference and the obstacles are predicted.

Cost (4.54, squared so that it is smooth at zero)::

    Σ_i ‖√Q_p (p_d,i − p(x_i))‖² + ‖vec((R_d,iᵀ R(x_i) − I) D)‖²
        + w_a ‖Δv_i / h_i‖² + w_v ‖(x_i − x_{i−1})/dt_i‖² + ρ₁ s_i + ρ₂/2 s_i²

    Δv_i = (x_i − x_{i−1})/dt_i − (x_{i−1} − x_{i−2})/dt_{i−1},  h_i = (dt_i + dt_{i−1})/2
    (dt_0 = T; on a uniform horizon T·Δv_i = x_i − 2x_{i−1} + x_{i−2}, the thesis's form)

Constraints (4.56, all smooth)::

    lower ≤ x_i ≤ upper                               (C1, simple bounds)
    |x_i − x_{i−1}| ≤ v_max dt_i                      (C2, linear)
    T·|Δv_i| ≤ a_max T h_i                            (C3, linear)
    √(d²_jl(x_i) + ε²) − D_ijl + s_i ≥ 0              (C4, D = r_j + r_l + pad_ijl)
    n_l·e(x_i) + d_l − r_j − d_p + s_i ≥ 0            (C5, e = both capsule endpoints)
    C4 at x_N against c_l(t_N + j·t_tail/L), j = 1..L  (tail rows, step N's pad and slack)

``d²`` is the squared axis-to-centre distance with the segment parameter clamped by
fmin/fmax (C¹); ε = 5 mm keeps C4 smooth on the axis (``sphere_row="squared"`` gives the
earlier ``(d² − D²)/(2D)``, whose slope d/D vanishes exactly where a sphere is predicted
deep inside an arm: see ``NmpcProblem._sphere_row``). ``pad_ijl`` is the speed-dependent
separation of :mod:`hrc_avoidance.separation` (ISO/TS 15066's protective distance as model),
``d_s + t_u·‖v_arm‖ + (t_u + ε·t_i)·‖ĉ_l‖``, a *parameter* of the QP computed by the
controller from the plan the QP is linearized at (the shifted previous plan): ``‖v_arm‖`` is
the speed of capsule j's critical point toward sphere l between steps i−1 and i of that
plan. Why a parameter and not a function of x: the RTI linearizes every row at that plan
anyway, so the pad is consistent with the linearization to first order; the rows stay
exactly as smooth as before (the speed at the critical point depends on the clamped segment
parameter directly, not only through the envelope, so it is C⁰ where the clamp switches, and
a norm needs smoothing at 0); the QP keeps its structure and sparsity, so the solve time does
not change. The cost: the QP does not see that slowing down shrinks the pad until the next
step (the pad then follows the slower plan). The thesis's 0/1 indicator functions (4.60–4.62) have zero gradient almost
everywhere; they are replaced by these inequalities. C4/C5 are soft (L1 slack) because with
a two-sample delay and N = 9 the arm cannot always stop in time (braking from full speed
takes ≈ 10 samples): a hard row would make the QP infeasible exactly when it matters.

Each control step solves one Gauss-Newton QP around the shifted previous plan (real-time
iteration): ``H = J_rᵀJ_r + diag(μ I, ρ₂ I)``, ``g = J_rᵀ r + [0; ρ₁ + ρ₂ s]``, rows
linearized at the same point. The QP data are one CasADi function (C code compiled once
and cached, or the CasADi VM); the QP goes to DAQP.

Deviations from the thesis (each for a reason, measured in ``hrc bench nmpc``):

* 4.54 uses the un-squared norm ``‖Q e‖`` (not differentiable at e = 0); we square it.
* Orientation: ``vec((R_dᵀR − I) D)`` (see ``symbolic.orientation_residual``), equal to
  ``Σ w θ²`` to second order, instead of an RPY/angle difference (RPY wraps at ±π).
* Q units are not stated in the thesis; we apply Q to the error in m and rad.
* C4/C5 are soft (exact L1 penalty) and we add no terminal braking constraint: with
  a hard zero-velocity terminal row the horizon (0.3 s) limits the tracking speed to
  ``a_max·N·T``, and with moving obstacles it guarantees nothing anyway (a stopped
  arm is still hit by an obstacle that keeps coming). The fallback chain (shifted plan,
  CLIKFR, braking; see ``controller.py`` and ``README.md``) and the final clamp keep
  commands bounded.
* The surface margin ``d_s`` defaults to 20 mm (thesis: centre-line distance r1 + r2,
  zero surface margin) because the rows hold only at the samples, plus the speed-dependent
  pad above (thesis: none), because a margin ridden at 20 mm has no budget for servo lag,
  unknown delay or velocity error (``hrc bench robustness``: −42 mm at 300 mm/s combined).
* One SQP iteration per step instead of a full NLP solve (thesis: 1.9 s per step).
* A non-uniform horizon (``coarse_steps`` = 4 steps of 3T after the thesis's N_p = 9): the
  plan reaches 0.7 s instead of 0.3 s for 13 instead of 9 steps. The sphere rows hold at
  the knots; the plan is linear between them (it is re-solved every period, and only its
  N_p fine samples are ever followed as a fallback).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from hrc_avoidance.nmpc.codegen import compiled_function
from hrc_avoidance.nmpc.errors import InvalidNmpcParameter
from hrc_avoidance.nmpc.params import NmpcParams
from hrc_avoidance.nmpc.symbolic import (
    Chain,
    capsule_endpoints,
    capsule_plane_rows,
    fk_all,
    orientation_residual,
    rotation_weights,
    segment_sphere_sq_distance,
)

FloatArray = NDArray[np.float64]

__all__ = ["NmpcProblem", "ProblemData", "QpResult"]

_INF = np.inf
# DAQP exit flags (daqp.dev/api): what the numbers in the QP stats mean.
DAQP_STATUS = {
    1: "optimal",
    2: "soft optimal",
    -1: "infeasible",
    -2: "cycling",
    -3: "unbounded",
    -4: "iteration limit",
    -5: "nonconvex",
    -6: "initial working set overdetermined",
}
# smoothing of the capsule–sphere distance row at the axis (m): √(d² + ε²) overstates d by
# at most ε there and by ε²/2d ≈ 0.06 mm at the 0.2 m where rows start to matter
SPHERE_ROW_EPS_M = 0.005
DUMMY_DISTANCE_M = 50.0  # padded sphere slots sit this far away (and their rows are disabled)


@dataclass(frozen=True)
class ProblemData:
    """Numeric parameters of one control step (everything that is not a decision variable).

    Attributes:
        x_prev: (2, n) actual positions x_{−1}, x_0 fixed before the horizon.
        ref_pos: (N, 3) reference tool positions at the horizon samples.
        ref_rot: (N, 3, 3) reference tool orientations.
        centers: (N, K, 3) predicted sphere centres at the horizon samples.
        radii: (K,) sphere radii.
        sphere_active: (K,) False for padded slots.
        plane_normals: (P, 3) unit normals toward the robot.
        plane_offsets: (P,) offsets (n·p + d = signed distance).
        plane_active: (P,) False for padded slots.
        sphere_pads: (N, m, K) separation beyond the radii per step, capsule and sphere
            (m); None = the constant ``sphere_margin_m`` everywhere.
        tail_centers: (L, K, 3) sphere centres at the tail times after the horizon
            (``NmpcParams.tail_points``); None = far away (tail rows inactive).
    """

    x_prev: FloatArray
    ref_pos: FloatArray
    ref_rot: FloatArray
    centers: FloatArray
    radii: FloatArray
    sphere_active: NDArray[np.bool_]
    plane_normals: FloatArray
    plane_offsets: FloatArray
    plane_active: NDArray[np.bool_]
    sphere_pads: FloatArray | None = None
    tail_centers: FloatArray | None = None


@dataclass(frozen=True)
class QpResult:
    """Outcome of one SQP iteration (Gauss-Newton QP)."""

    w: FloatArray  # new iterate (decision vector)
    success: bool
    status: str
    solve_time_s: float  # wall clock (perf_counter)
    iterations: int
    cpu_time_s: float = 0.0  # CPU time of this thread (thread_time), for offline budgets


class NmpcProblem:
    """The NLP built once for a robot and :class:`NmpcParams`; solved by SQP-RTI each step."""

    def __init__(
        self,
        chain: Chain,
        lower: FloatArray,
        upper: FloatArray,
        velocity: FloatArray,
        acceleration: FloatArray,
        task_space: tuple[int, ...],
        params: NmpcParams,
    ) -> None:
        self.chain = chain
        self.params = params
        self.n = chain.n
        # decision steps and their lengths (s): N_p periods, then the coarse steps
        self.steps = np.asarray(params.step_samples, dtype=np.int64)
        self.N = len(self.steps)
        self.offsets = np.cumsum(self.steps)  # sample of each step after x_0 (1 … S)
        self.samples = int(self.offsets[-1])  # S: samples the plan spans
        self.dts = self.steps * params.period_s
        self.m, self.K, self.P = chain.m, params.max_spheres, params.max_planes
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.v_max = np.asarray(velocity, dtype=float)
        self.a_max = np.asarray(acceleration, dtype=float)
        self.w_pos, self.w_rot = _pose_weights(task_space, params.pose_weights)
        self.nw = self.N * (self.n + 1)
        self._build()
        self._qp = ca.conic(
            "nmpc_qp",
            params.qp_solver,
            {"h": self.H_sparsity, "a": self.A_sparsity},
            _qp_options(params),
        )
        n_q = self.N * self.n
        self.lbx_const = np.concatenate([np.tile(self.lower, self.N), np.zeros(self.N)])
        self.ubx_const = np.concatenate([np.tile(self.upper, self.N), np.full(self.N, _INF)])
        self._n_q = n_q

    # ------------------------------------------------------------------ construction

    def _build(self) -> None:
        n, N, m, K, P = self.n, self.N, self.m, self.K, self.P
        prm, T = self.params, self.params.period_s
        w = ca.SX.sym("w", self.nw)
        x_prev = ca.SX.sym("x_prev", 2 * n)
        ref = ca.SX.sym("ref", 12 * N)  # per step: p (3), vec(R) column-major (9)
        cen = ca.SX.sym("centers", 3 * K * N)  # per step, per sphere
        rad = ca.SX.sym("radii", K)
        pln = ca.SX.sym("planes", 4 * P)  # per plane: n (3), d
        pad = ca.SX.sym("pads", N * m * K)  # per step, capsule, sphere: D − r_cap − r_sph
        L = prm.tail_points
        tail = ca.SX.sym("tail", 3 * K * L)  # sphere centres after the horizon (tail rows)
        p_all = ca.vertcat(x_prev, ref, cen, rad, pln, pad, tail)
        xs = [x_prev[:n], x_prev[n:]] + [w[i * n : (i + 1) * n] for i in range(N)]
        slack = w[N * n :]
        sc = np.sqrt(prm.cost_scale)
        D_rot = rotation_weights(self.w_rot)
        r_cap = ca.DM(self.chain.capsule_radii)

        res, vel, acc, sph, pla = [], [], [], [], []
        for i in range(N):
            x, x1, x2 = xs[i + 2], xs[i + 1], xs[i]
            dt, dt1 = float(self.dts[i]), float(self.dts[i - 1]) if i else T
            # velocity change over the step (× T: x − 2x₁ + x₂ on a uniform horizon)
            if dt == dt1 == T:  # the uniform rows exactly as before (same code, same numbers)
                dv = x - 2 * x1 + x2
            else:
                dv = T * ((x - x1) / dt - (x1 - x2) / dt1)
            frames = fk_all(self.chain, x)
            tool = frames[-1]
            pd = ref[12 * i : 12 * i + 3]
            Rd = ca.reshape(ref[12 * i + 3 : 12 * i + 12], 3, 3)
            res.append(sc * np.sqrt(self.w_pos) * (tool[:3, 3] - pd))
            res.append(sc * orientation_residual(tool[:3, :3], Rd, D_rot))
            if dt == dt1 == T:
                res.append(sc * np.sqrt(prm.accel_weight) * dv / T**2)
            else:
                res.append(sc * np.sqrt(prm.accel_weight) * dv / (T * 0.5 * (dt + dt1)))
            res.append(sc * np.sqrt(prm.velocity_weight) * (x - x1) / dt)
            vel.append(x - x1)
            acc.append(dv)
            ends = capsule_endpoints(self.chain, frames)
            for j, (a, b) in enumerate(ends):
                for k in range(K):
                    c = cen[3 * (K * i + k) : 3 * (K * i + k) + 3]
                    D = r_cap[j] + rad[k] + pad[(i * m + j) * K + k]
                    sph.append(self._sphere_row(segment_sphere_sq_distance(a, b, c), D) + slack[i])
                for l in range(P):
                    nrm, off = pln[4 * l : 4 * l + 3], pln[4 * l + 3]
                    rows = capsule_plane_rows(a, b, nrm, off)
                    pla.append(rows - r_cap[j] - prm.plane_margin_m + slack[i])
        # Tail rows: x_N against the spheres' positions up to tail_s after the horizon (the
        # arm would be clear there if it stopped at x_N), with step N's pad and slack.
        ends = capsule_endpoints(self.chain, fk_all(self.chain, xs[N + 1]))
        for l in range(L):
            for j, (a, b) in enumerate(ends):
                for k in range(K):
                    c = tail[3 * (K * l + k) : 3 * (K * l + k) + 3]
                    D = r_cap[j] + rad[k] + pad[((N - 1) * m + j) * K + k]
                    sph.append(
                        self._sphere_row(segment_sphere_sq_distance(a, b, c), D) + slack[N - 1]
                    )
        r = ca.vertcat(*res)
        G = ca.vertcat(*vel, *acc, *sph, *pla)
        Jr = ca.jacobian(r, w)
        JG = ca.jacobian(G, w)
        diag = np.concatenate([np.full(N * n, prm.damping), np.full(N, prm.slack_l2)])
        H = ca.mtimes(Jr.T, Jr) + ca.diag(ca.DM(diag))
        g = ca.mtimes(Jr.T, r) + ca.vertcat(
            ca.DM.zeros(N * n, 1), prm.slack_l1 + prm.slack_l2 * slack
        )
        cost = (
            0.5 * ca.dot(r, r)
            + prm.slack_l1 * ca.sum1(slack)
            + 0.5 * prm.slack_l2 * ca.dot(slack, slack)
        )
        self.n_rows_lin = 2 * N * n
        self.n_rows_sph = (N + L) * m * K
        self.n_rows_pla = N * m * P * 2
        self.n_rows = self.n_rows_lin + self.n_rows_sph + self.n_rows_pla
        fn = ca.Function(
            "nmpc_qp_data",
            [w, p_all],
            [H, g, JG, G, cost],
            ["w", "p"],
            ["H", "g", "A", "G", "cost"],
        )
        self.H_sparsity = fn.sparsity_out(0)
        self.A_sparsity = fn.sparsity_out(2)
        self._fn_sx = fn
        self.qp_data = compiled_function(fn, self.params) if prm.codegen else fn
        self.rows_fn = ca.Function("nmpc_rows", [w, p_all], [G])
        self.codegen_used = self.qp_data is not fn
        # Row bounds on G(w): linear rows from the limits (|Δx| ≤ v_max·dt_i,
        # T·|Δv| ≤ a_max·T·(dt_i + dt_{i−1})/2), distance rows ≥ 0.
        v_rows = np.concatenate([self.v_max * dt for dt in self.dts])
        mid = 0.5 * (self.dts + np.concatenate([[T], self.dts[:-1]]))
        a_rows = np.concatenate([self.a_max * (T * h) for h in mid])
        self.lbg_const = np.concatenate(
            [-v_rows, -a_rows, np.zeros(self.n_rows_sph + self.n_rows_pla)]
        )
        self.ubg_const = np.concatenate(
            [v_rows, a_rows, np.full(self.n_rows_sph + self.n_rows_pla, _INF)]
        )
        # Row masks: which sphere / plane slot each distance row belongs to.
        self._sph_slot = np.tile(np.arange(K), (N + L) * m)
        self._pla_slot = np.tile(np.repeat(np.arange(P), 2), N * m)
        self._sph_step = np.concatenate(
            [np.repeat(np.arange(N), m * K), np.full(L * m * K, N - 1)]
        )
        self._pla_step = np.repeat(np.arange(N), m * P * 2)

    def _sphere_row(self, d2: ca.SX, D: ca.SX) -> ca.SX:
        """Capsule–sphere row ≥ 0 (≈ d − D, m) from the squared axis distance ``d2``.

        ``"distance"``: ``√(d² + ε²) − D`` — its gradient has length ≈ 1 at any depth, so
        one linearization asks for the motion a predicted penetration needs.
        ``"squared"`` (before 2026-12-24): ``(d² − D²)/(2D)`` — equal to first order at
        d = D, but flat as the predicted centre nears the axis (gradient d/D, value → −D/2):
        at d = 0.05, D = 0.5 m one QP asked for 2.5 m of motion instead of 0.45 m, the
        slack took it, and a fast sphere came through (random crossings, docs/benchmarks.md).
        """
        if self.params.sphere_row == "squared":
            return (d2 - D**2) / (2 * D)
        return ca.sqrt(d2 + SPHERE_ROW_EPS_M**2) - D

    # ------------------------------------------------------------------ per step

    def pack(self, data: ProblemData) -> FloatArray:
        """Flatten :class:`ProblemData` into the parameter vector of the CasADi functions."""
        ref = np.concatenate(
            [
                np.concatenate([data.ref_pos[i], data.ref_rot[i].reshape(-1, order="F")])
                for i in range(self.N)
            ]
        )
        planes = np.column_stack([data.plane_normals, data.plane_offsets]).reshape(-1)
        if data.sphere_pads is None:
            pads = np.full(self.N * self.m * self.K, self.params.sphere_margin_m)
        else:
            pads = np.asarray(data.sphere_pads, dtype=float).reshape(-1)
        L = self.params.tail_points
        if data.tail_centers is None:
            tail = np.full(3 * self.K * L, DUMMY_DISTANCE_M)
        else:
            tail = np.asarray(data.tail_centers, dtype=float).reshape(-1)
        return np.concatenate(
            [
                data.x_prev.reshape(-1),
                ref,
                data.centers.reshape(-1),
                data.radii,
                planes,
                pads,
                tail,
            ]
        )

    def row_bounds(self, data: ProblemData) -> tuple[FloatArray, FloatArray]:
        """Lower/upper bounds on G(w) with the rows of padded obstacle slots disabled."""
        lbg = self.lbg_const.copy()
        off = self.n_rows_lin
        lbg[off : off + self.n_rows_sph][~data.sphere_active[self._sph_slot]] = -_INF
        off += self.n_rows_sph
        lbg[off:][~data.plane_active[self._pla_slot]] = -_INF
        return lbg, self.ubg_const

    def sqp_step(
        self, w0: FloatArray, p: FloatArray, lbg: FloatArray, ubg: FloatArray
    ) -> QpResult:
        """One Gauss-Newton QP at ``w0``; returns the full step (no line search: RTI)."""
        t0, c0 = time.perf_counter(), time.thread_time()
        H, g, A, G, _ = self.qp_data(w0, p)
        Gv = np.asarray(G).reshape(-1)
        try:
            sol = self._qp(
                h=H,
                g=g,
                a=A,
                lba=lbg - Gv,
                uba=ubg - Gv,
                lbx=self.lbx_const - w0,
                ubx=self.ubx_const - w0,
            )
            stats = self._qp.stats()
            ok = bool(stats.get("success", False))
            raw = stats.get("return_status", "unknown")
            status = DAQP_STATUS.get(raw, str(raw)) if isinstance(raw, int) else str(raw)
            iters = int(stats.get("iter_count", -1)) if "iter_count" in stats else -1
            dw = np.asarray(sol["x"]).reshape(-1)
        except RuntimeError as exc:  # CasADi raises when the plugin errors out
            ok, status, iters, dw = False, f"error: {exc}", -1, np.zeros_like(w0)
        if not np.all(np.isfinite(dw)):
            ok, status = False, "non-finite step"
        return QpResult(
            w=w0 + dw,
            success=ok,
            status=status,
            solve_time_s=time.perf_counter() - t0,
            iterations=iters,
            cpu_time_s=time.thread_time() - c0,
        )

    def rows(self, w: FloatArray, p: FloatArray) -> FloatArray:
        """Constraint rows G(w) (for checking plans)."""
        return np.asarray(self.rows_fn(w, p)).reshape(-1)

    def distance_rows(self, w: FloatArray, p: FloatArray, data: ProblemData) -> FloatArray:
        """(N,) most violated active distance row per step, without slack (≈ m; ≥ 0 = safe)."""
        G = self.rows(w, p)
        s = w[self.N * self.n :]
        out = np.full(self.N, _INF)
        sph = G[self.n_rows_lin : self.n_rows_lin + self.n_rows_sph] - s[self._sph_step]
        act = data.sphere_active[self._sph_slot]
        if np.any(act):
            np.minimum.at(out, self._sph_step[act], sph[act])
        pla = G[self.n_rows_lin + self.n_rows_sph :] - s[self._pla_step]
        act = data.plane_active[self._pla_slot]
        if np.any(act):
            np.minimum.at(out, self._pla_step[act], pla[act])
        return out

    def pack_w(self, x: FloatArray, slack: FloatArray | None = None) -> FloatArray:
        """Decision vector from a (N, n) plan and optional (N,) slacks."""
        s = np.zeros(self.N) if slack is None else slack
        return np.concatenate([np.asarray(x, dtype=float).reshape(-1), s])

    def unpack_w(self, w: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(N, n) plan and (N,) slacks of a decision vector."""
        return w[: self.N * self.n].reshape(self.N, self.n), w[self.N * self.n :]


def _pose_weights(
    task_space: tuple[int, ...], weights: tuple[float, ...] | None
) -> tuple[FloatArray, FloatArray]:
    """Split Q (given in task-space row order) into position (3,) and rotation (3,) weights."""
    rows = tuple(task_space)
    if weights is None:  # thesis: Elfin diag(1,1,1,50,50,50), planar diag(1,1,100)
        weights = tuple(1.0 if r < 3 else (100.0 if len(rows) < 6 else 50.0) for r in rows)
    if len(weights) == 6 and len(rows) != 6:
        rows = (0, 1, 2, 3, 4, 5)
    if len(weights) != len(rows):
        raise InvalidNmpcParameter(
            "pose_weights", weights, f"need {len(rows)} weights (task-space rows {rows}) or 6"
        )
    w6 = np.zeros(6)
    w6[list(rows)] = weights
    return w6[:3], w6[3:]


def _qp_options(params: NmpcParams) -> dict[str, object]:
    if params.qp_solver == "daqp":
        return {"daqp": {"iter_limit": params.qp_max_iter}, "error_on_fail": False}
    return {
        "printLevel": "none",
        "nWSR": params.qp_max_iter,
        "error_on_fail": False,
        "sparse": True,
    }
