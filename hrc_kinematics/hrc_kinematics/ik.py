"""Inverse kinematics: analytic for spherical-wrist 6R arms, damped least squares for any chain.

Analytic (thesis 3.3.1 follows Craig 4.4 for its own D-H table; here the same decoupling is
done on the product-of-exponentials form of *any* chain loaded from YAML/URDF): if joint
axes 1 and 2 intersect (point P12) and axes 4, 5, 6 meet (wrist centre W), then

1. q3 from ``‖e^{ξ3 q3} W0 − P12‖ = ‖W_des − P12‖``            (Paden–Kahan subproblem 3),
2. q1, q2 from ``e^{ξ1 q1} e^{ξ2 q2} W1 = W_des``              (subproblem 2),
3. q4, q5 from a point on axis 6, q6 from a point off it        (subproblems 2 and 1),

giving up to 8 branches (shoulder × elbow × wrist). Each branch is polished with at most
three Newton steps, checked by forward kinematics, and kept only if it is within the
joint limits and the tolerances — failure is reported, never a wrong answer.

Numeric: Levenberg–Marquardt damped least squares (damping ``½‖e‖² + λ_min``,
Sugihara 2011) on the robot's ``task_space`` rows, clamped to the joint limits, with
seeded random restarts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hrc_kinematics.errors import KinematicsError, UnsupportedChain
from hrc_kinematics.trajectory import pose_error
from hrc_kinematics.transforms import rot_axis

if TYPE_CHECKING:
    from hrc_kinematics.robot import Robot

FloatArray = NDArray[np.float64]

__all__ = ["IKResult", "analytic_solver", "continue_ik", "solve", "solve_all", "solve_numeric"]

_AXIS_TOL = 1e-9  # m: axes closer than this count as intersecting


@dataclass(frozen=True)
class IKResult:
    """Outcome of an IK query.

    Attributes:
        q: (n,) joint solution within limits, or None when no solution was found.
        success: True iff ``q`` reaches the pose within the tolerances.
        error_pos: position error ‖p_des − p(q)‖ (m) of the best candidate (inf if none).
        error_rot: rotation error ‖log(R_des R(q)ᵀ)‖ (rad) on the task rows.
        message: human-readable outcome.
        method: ``"analytic"`` or ``"numeric"``.
        iterations: numeric iterations used (0 for analytic).
    """

    q: FloatArray | None
    success: bool
    error_pos: float
    error_rot: float
    message: str
    method: str = ""
    iterations: int = 0


def _errors(
    robot: Robot, T: FloatArray, q: FloatArray, rows: tuple[int, ...]
) -> tuple[float, float]:
    e = pose_error(T, robot.fk(q))
    pos = [r for r in rows if r < 3]
    rot = [r for r in rows if r >= 3]
    return float(np.linalg.norm(e[pos])), float(np.linalg.norm(e[rot]))


def _as_pose(T: ArrayLike) -> FloatArray:
    Ta = np.asarray(T, dtype=float)
    if Ta.shape != (4, 4) or not np.all(np.isfinite(Ta)):
        raise KinematicsError(f"IK target must be a finite 4×4 transform, got shape {Ta.shape}")
    R = Ta[:3, :3]
    if np.abs(R @ R.T - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0:
        raise KinematicsError("IK target rotation is not orthonormal")
    return Ta


# --------------------------------------------------------------------------- subproblems


def _sp1(w: FloatArray, r: FloatArray, p: FloatArray, q: FloatArray) -> float:
    """θ with Rot(w, θ) about point r taking p to q (Paden–Kahan 1)."""
    u = p - r
    v = q - r
    u = u - w * (w @ u)
    v = v - w * (w @ v)
    return float(np.arctan2(w @ np.cross(u, v), u @ v))


def _sp2(
    w1: FloatArray, w2: FloatArray, r: FloatArray, p: FloatArray, q: FloatArray
) -> list[tuple[float, float]]:
    """(θ1, θ2) with e^{ξ1 θ1} e^{ξ2 θ2} p = q, axes meeting at r (Paden–Kahan 2)."""
    u = p - r
    v = q - r
    c = float(w1 @ w2)
    den = c * c - 1.0
    if abs(den) < 1e-12:
        return []
    alpha = (c * (w2 @ u) - (w1 @ v)) / den
    beta = (c * (w1 @ v) - (w2 @ u)) / den
    w12 = np.cross(w1, w2)
    g2 = (u @ u - alpha**2 - beta**2 - 2 * alpha * beta * c) / (w12 @ w12)
    scale = max(float(u @ u), 1e-12)
    if g2 < -1e-9 * scale:
        return []
    g = np.sqrt(max(g2, 0.0))
    out = []
    for s in (1.0, -1.0) if g > 0 else (1.0,):
        z = alpha * w1 + beta * w2 + s * g * w12 + r
        out.append((_sp1(w1, r, z, q), _sp1(w2, r, p, z)))
    return out


def _sp3(w: FloatArray, r: FloatArray, p: FloatArray, q: FloatArray, delta: float) -> list[float]:
    """θ with ‖Rot(w, θ)p − q‖ = δ, rotation about point r (Paden–Kahan 3)."""
    u = p - r
    v = q - r
    up = u - w * (w @ u)
    vp = v - w * (w @ v)
    d2 = delta**2 - float(w @ (p - q)) ** 2
    nu, nv = float(np.linalg.norm(up)), float(np.linalg.norm(vp))
    if nu < 1e-12 or nv < 1e-12:
        return []
    th0 = float(np.arctan2(w @ np.cross(up, vp), up @ vp))
    cphi = (nu**2 + nv**2 - d2) / (2 * nu * nv)
    if abs(cphi) > 1.0 + 1e-9:
        return []
    phi = float(np.arccos(np.clip(cphi, -1.0, 1.0)))
    return [th0 + phi, th0 - phi] if phi > 0 else [th0]


def _screw(w: FloatArray, p: FloatArray, th: float) -> FloatArray:
    R = rot_axis(w, th)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p - R @ p
    return T


def _line_meet(
    p1: FloatArray, w1: FloatArray, p2: FloatArray, w2: FloatArray
) -> FloatArray | None:
    """Intersection point of two non-parallel lines, or None if they miss by > tolerance."""
    n = np.cross(w1, w2)
    nn = float(n @ n)
    if nn < 1e-12:
        return None
    d = p2 - p1
    if abs(d @ n) / np.sqrt(nn) > _AXIS_TOL:
        return None
    t1 = float(np.cross(d, w2) @ n) / nn
    t2 = float(np.cross(d, w1) @ n) / nn
    return 0.5 * ((p1 + t1 * w1) + (p2 + t2 * w2))


class _Analytic:
    """Spherical-wrist 6R solver built from the chain's screw axes at q = 0."""

    def __init__(
        self, robot: Robot, w: FloatArray, p: FloatArray, P12: FloatArray, W0: FloatArray
    ) -> None:
        self.robot = robot
        self.w = w
        self.p = p
        self.P12 = P12
        self.W0 = W0
        self.M = robot.fk(np.zeros(6))
        self.M_inv = np.linalg.inv(self.M)
        self.W_tool = (self.M_inv @ np.append(W0, 1.0))[:3]  # wrist centre in the tool frame
        w6 = w[5]
        self.x6 = W0 + w6  # on axis 6, off axis 5 (axes 5 ⟂ 6)
        perp = np.cross(w6, [1.0, 0, 0])
        if np.linalg.norm(perp) < 0.1:
            perp = np.cross(w6, [0, 1.0, 0])
        self.y6 = W0 + perp / np.linalg.norm(perp)  # off axis 6

    def raw_branches(self, T: FloatArray) -> list[FloatArray]:
        w, p = self.w, self.p
        Wd = T[:3, :3] @ self.W_tool + T[:3, 3]
        delta = float(np.linalg.norm(Wd - self.P12))
        out = []
        for q3 in _sp3(w[2], p[2], self.W0, self.P12, delta):
            E3 = _screw(w[2], p[2], q3)
            W1 = E3[:3, :3] @ self.W0 + E3[:3, 3]
            for q1, q2 in _sp2(w[0], w[1], self.P12, W1, Wd):
                E123 = _screw(w[0], p[0], q1) @ _screw(w[1], p[1], q2) @ E3
                G = np.linalg.inv(E123) @ T @ self.M_inv  # = E4 E5 E6
                gx = G[:3, :3] @ self.x6 + G[:3, 3]
                for q4, q5 in _sp2(w[3], w[4], self.W0, self.x6, gx):
                    E45 = _screw(w[3], p[3], q4) @ _screw(w[4], p[4], q5)
                    H = np.linalg.inv(E45) @ G
                    hy = H[:3, :3] @ self.y6 + H[:3, 3]
                    q6 = _sp1(w[5], self.W0, self.y6, hy)
                    out.append(np.array([q1, q2, q3, q4, q5, q6]))
        return out


def analytic_solver(robot: Robot) -> _Analytic | None:
    """The analytic solver of ``robot`` (cached), or None without a spherical-wrist 6R structure."""
    if robot._analytic is not None:
        return robot._analytic or None
    solver: _Analytic | None = None
    if robot.n == 6:
        st = robot.state(np.zeros(6))
        w, p = np.array(st.joint_axes), np.array(st.joint_origins)
        P12 = _line_meet(p[0], w[0], p[1], w[1])
        W45 = _line_meet(p[3], w[3], p[4], w[4])
        if P12 is not None and W45 is not None:
            d6 = np.linalg.norm(np.cross(W45 - p[5], w[5]))
            if d6 <= _AXIS_TOL and abs(w[4] @ w[5]) < 1 - 1e-6:
                solver = _Analytic(robot, w, p, P12, W45)
    robot._analytic = solver if solver is not None else False  # type: ignore[assignment]
    return solver


def _wrap_into_limits(robot: Robot, q: FloatArray, ref: FloatArray) -> FloatArray | None:
    lo, hi = robot.limits.lower, robot.limits.upper
    out = np.empty_like(q)
    for i, qi in enumerate(q):
        cands = [
            c
            for c in (qi + 2 * np.pi * k for k in range(-2, 3))
            if lo[i] - 1e-12 <= c <= hi[i] + 1e-12
        ]
        if not cands:
            return None
        out[i] = min(cands, key=lambda c: abs(c - ref[i]))
    return np.clip(out, lo, hi)


def _polish(robot: Robot, T: FloatArray, q: FloatArray, steps: int = 3) -> FloatArray:
    for _ in range(steps):
        st = robot.state(q)
        e = pose_error(T, st.tool)
        if np.abs(e).max() < 1e-14:
            break
        dq = np.linalg.lstsq(st.jacobian, e, rcond=1e-10)[0]
        if np.abs(dq).max() > 1e-3:  # not a local correction: leave the branch as it is
            break
        q = q + dq
    return q


def _toward_seed(
    robot: Robot, T: FloatArray, q: FloatArray, seed: FloatArray, tol: float
) -> FloatArray:
    """At a singular pose (infinitely many solutions) slide along the self-motion toward ``seed``.

    Example: wrist singular (q5 = 0), where only q4 + q6 is fixed; the branch solver picks one
    split, this moves to the split nearest the seed. Each move is polished and re-checked.
    """
    for _ in range(5):
        _, sv, Vt = np.linalg.svd(robot.jacobian(q))
        null = Vt[sv < 1e-6]  # (k, n) self-motion directions (linearized)
        if null.shape[0] == 0:
            return q
        step = null.T @ (null @ (seed - q))
        cand = _polish(robot, T, np.clip(q + step, robot.limits.lower, robot.limits.upper), 5)
        ep, er = _errors(robot, T, cand, (0, 1, 2, 3, 4, 5))
        if ep > tol or er > tol or np.linalg.norm(cand - seed) >= np.linalg.norm(q - seed) - 1e-12:
            return q
        q = cand
    return q


def solve_all(
    robot: Robot,
    T: ArrayLike,
    *,
    tol_pos: float = 1e-9,
    tol_rot: float = 1e-9,
    ref: ArrayLike | None = None,
) -> list[FloatArray]:
    """All analytic IK branches of ``T`` within joint limits and tolerances.

    Raises:
        UnsupportedChain: ``robot`` is not a spherical-wrist 6R arm.
    """
    solver = analytic_solver(robot)
    if solver is None:
        raise UnsupportedChain(
            f"{robot.name}: no analytic IK (needs 6R with axes 1–2 meeting and a spherical wrist)"
        )
    Tp = _as_pose(T)
    ref_q = np.zeros(6) if ref is None else np.asarray(ref, dtype=float)
    sols: list[FloatArray] = []
    for q in solver.raw_branches(Tp):
        qw = _wrap_into_limits(robot, q, ref_q)
        if qw is None:
            continue
        qw = _polish(robot, Tp, qw)
        if not robot.limits.within(qw):
            continue
        ep, er = _errors(robot, Tp, qw, (0, 1, 2, 3, 4, 5))
        if ep <= tol_pos and er <= tol_rot and not any(np.abs(qw - s).max() < 1e-7 for s in sols):
            sols.append(qw)
    return sols


def solve_numeric(
    robot: Robot,
    T: ArrayLike,
    q_seed: ArrayLike | None = None,
    *,
    tol_pos: float = 1e-9,
    tol_rot: float = 1e-9,
    max_iter: int = 100,
    restarts: int = 30,
    damping: float = 1e-9,
    seed: int = 0,
) -> IKResult:
    """Damped-least-squares IK on the robot's ``task_space`` rows, clamped to joint limits."""
    Tp = _as_pose(T)
    rows = list(robot.task_space)
    pos_rows = [i for i, r in enumerate(rows) if r < 3]
    rot_rows = [i for i, r in enumerate(rows) if r >= 3]
    lo, hi = robot.limits.lower, robot.limits.upper
    rng = np.random.default_rng(seed)
    q0 = np.zeros(robot.n) if q_seed is None else np.asarray(q_seed, dtype=float).reshape(robot.n)
    best: tuple[float, FloatArray, float, float] | None = None
    total = 0
    eye = np.eye(robot.n)
    for attempt in range(restarts + 1):
        q = np.clip(q0 if attempt == 0 else robot.random_q(rng), lo, hi)
        for _ in range(max_iter):
            total += 1
            st = robot.state(q)
            e = pose_error(Tp, st.tool)[rows]
            ep = float(np.linalg.norm(e[pos_rows]))
            er = float(np.linalg.norm(e[rot_rows]))
            cost = ep + er
            if best is None or cost < best[0]:
                best = (cost, q.copy(), ep, er)
            if ep <= tol_pos and er <= tol_rot:
                return IKResult(q.copy(), True, ep, er, "converged", "numeric", total)
            J = st.jacobian[rows]
            H = J.T @ J + (0.5 * float(e @ e) + damping) * eye
            dq = np.linalg.solve(H, J.T @ e)
            step = np.abs(dq).max()
            if step > 0.5:
                dq *= 0.5 / step
            q_new = np.clip(q + dq, lo, hi)
            if np.abs(q_new - q).max() < 1e-15:
                break  # stuck (at a limit or a local minimum)
            q = q_new
    assert best is not None
    _, _qb, ep, er = best
    return IKResult(
        None,
        False,
        ep,
        er,
        f"no solution within limits after {restarts + 1} starts (best error {ep:.3g} m, {er:.3g} rad)",
        "numeric",
        total,
    )


def solve(
    robot: Robot,
    T: ArrayLike,
    q_seed: ArrayLike | None = None,
    *,
    tol_pos: float = 1e-9,
    tol_rot: float = 1e-9,
    **numeric: float,
) -> IKResult:
    """IK of tool pose ``T``: the analytic branch nearest ``q_seed`` if available, else numeric."""
    if analytic_solver(robot) is None:
        return solve_numeric(robot, T, q_seed, tol_pos=tol_pos, tol_rot=tol_rot, **numeric)  # type: ignore[arg-type]
    ref = np.zeros(robot.n) if q_seed is None else np.asarray(q_seed, dtype=float).reshape(robot.n)
    sols = solve_all(robot, T, tol_pos=tol_pos, tol_rot=tol_rot, ref=ref)
    if not sols:
        return IKResult(
            None,
            False,
            float("inf"),
            float("inf"),
            "unreachable or outside joint limits",
            "analytic",
        )
    q = min(sols, key=lambda s: float(np.linalg.norm(s - ref)))
    if q_seed is not None:
        q = _toward_seed(robot, _as_pose(T), q, ref, min(tol_pos, tol_rot))
    ep, er = _errors(robot, _as_pose(T), q, (0, 1, 2, 3, 4, 5))
    return IKResult(q, True, ep, er, f"{len(sols)} branch(es); nearest to seed", "analytic")


def continue_ik(
    robot: Robot, T: NDArray[np.float64], q: NDArray[np.float64], *, tol: float, iterations: int
) -> NDArray[np.float64] | None:
    """IK continued from ``q`` by Newton steps on the tool Jacobian: the branch tracking follows.

    Returns the configuration whose pose error (rotation vector, m / rad) is below ``tol`` in
    every component, or None after ``iterations`` steps.
    """
    for _ in range(iterations):
        st = robot.state(q)
        e = pose_error(T, st.tool)
        if float(np.abs(e).max()) < tol:
            return q
        q = q + np.linalg.lstsq(st.jacobian, e, rcond=1e-6)[0]
    return None
