"""Is there an escape at all? An offline trajectory search with the obstacles' future known.

A random crossing (:mod:`hrc_sim.crossings`) can send a 1.6 m/s sphere at an arm that has
just started to move. Whether *any* controller could have kept clear is a property of the
scenario, not of a controller: this module answers it by search. With every sphere's and
plane's whole future known from t = 0 (the scripted constant velocities), it looks for a
joint trajectory that the real arm model can execute — samples 0 … τ_d fixed at the start
pose (the commands already in flight), then |Δq| ≤ v_max·T and |Δ²q| ≤ a_max·T² per sample
(the rows of :func:`hrc_kinematics.limits.clamp_command`), joints inside their limits —
and keeps every moving capsule clear of every obstacle at every sample. The goal is
ignored: this is escape only.

The search is one NLP per initial guess (CasADi + IPOPT, the FK of
:mod:`hrc_avoidance.nmpc.symbolic`): maximize the smallest sample margin ``t`` (capped at
``margin_cap_m``: any trajectory that clear is as good as another) with a tiny acceleration
cost, over the window in which some sphere is within ``reach_m`` of the base. Initial
guesses, in order: the arm held at its start, the plain-tracking motion,
``random_starts`` smooth moves to random nearby joint targets (seeded), then the
closed-loop runs of ``controller_starts`` (NMPC, CLIKFR). The first
trajectory that passes **verification** is the answer: its commands are replayed through
:class:`hrc_sim.arm.DelayedArm` (so the arm, with its braking bound, really executes it) and
scored with the benchmark's own metric (:func:`hrc_sim.runner.between_samples_min_distance`
rule, every capsule, 10 points between samples) — so ``escapable`` is a proof by example.
``not found`` is weaker: a local solver from a handful of starts found none (reported as
such, with the best verified separation reached).

Used by ``hrc scenario escape FILE…`` and ``hrc bench crossings --escape`` (the files some
controller collided on). Not on any control path.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hrc_kinematics import separation

from .arm import DelayedArm
from .runner import arm_limits, path_points, run_scenario, start_configuration
from .scenarios import Scenario

FloatArray = NDArray[np.float64]

__all__ = ["Deadline", "EscapeParams", "EscapeResult", "escape_deadline", "find_escape", "verify"]


@dataclass(frozen=True)
class EscapeParams:
    """Search settings (SI units).

    Attributes:
        margin_cap_m: the margin the search stops improving at (sample rows).
        clear_m: a verified trajectory counts as an escape when its between-samples
            separation is ≥ this (0: not touching).
        reach_m: samples are constrained while some sphere centre is within this of the
            base origin (elfin5 reaches ≈ 0.9 m; plus sphere and capsule radii).
        max_window_s: the window never extends beyond this (s).
        random_starts: random initial guesses after the held and plain-tracking ones.
        controller_starts: controllers whose closed-loop runs are the last guesses (a
            trajectory that nearly escapes is a good start for the NLP).
        seed: seed of the random guesses.
        max_iter: IPOPT iterations per start.
        substeps: verification points per sample interval.
    """

    margin_cap_m: float = 0.03
    clear_m: float = 0.0
    reach_m: float = 1.5
    max_window_s: float = 12.0
    random_starts: int = 6
    controller_starts: tuple[str, ...] = ("nmpc", "clikfr")
    seed: int = 0
    max_iter: int = 400
    substeps: int = 10


@dataclass(frozen=True)
class EscapeResult:
    """What the search found for one scenario.

    Attributes:
        escapable: a verified trajectory keeps ≥ ``clear_m`` from every obstacle.
        best_separation_m: the best verified between-samples separation over all starts.
        start: which initial guess gave it (``held``, ``plain``, ``random<i>``), or ``""``.
        starts_tried: how many NLPs were solved.
        window_s: the constrained window (s).
        covers_all: every sphere is out of reach after the window (else it was cut at
            ``max_window_s`` and the answer holds only until then).
        static_separation_m: separation of the capsules no joint moves (link 1) over the
            window: < 0 means nothing could help.
        q: (K+1, n) the verified actual joint trajectory of the best start (rad).
        t: (K+1,) its sample times (s).
        solve_s: wall time of the search (s).
    """

    escapable: bool
    best_separation_m: float
    start: str
    starts_tried: int
    window_s: float
    covers_all: bool
    static_separation_m: float
    q: FloatArray = field(repr=False)
    t: FloatArray = field(repr=False)
    solve_s: float

    def to_dict(self) -> dict[str, Any]:
        """The scalar fields, JSON-ready (non-finite → None; the trajectory is left out)."""
        out: dict[str, Any] = {}
        for k, v in self.__dict__.items():
            if k in ("q", "t"):
                continue
            out[k] = None if isinstance(v, float) and not math.isfinite(v) else v
        return out


def _window(scn: Scenario, reach_m: float, max_s: float) -> float:
    """Last time (s) some sphere centre is within ``reach_m`` of the base origin."""
    ts = np.arange(0.0, max_s + 1e-9, scn.period_s)
    last = 0.0
    for t in ts:
        c = scn.obstacles_at(float(t)).centers
        if c.size and float(np.min(np.linalg.norm(c, axis=1))) <= reach_m:
            last = float(t)
    # Planes are static: once the spheres have gone, a held arm stays where it is.
    return max(last, 2 * scn.period_s)


class _Problem:
    """The NLP for one scenario (built once, solved from several initial guesses)."""

    def __init__(self, scn: Scenario, robot: Any, prefix: FloatArray, window_s: float,
                 params: EscapeParams) -> None:  # fmt: skip
        """``prefix`` (p, n): samples 0..p−1, fixed (at rest before sample 0)."""
        import casadi as ca
        from hrc_avoidance.nmpc.symbolic import (
            Chain,
            capsule_endpoints,
            capsule_plane_rows,
            fk_all,
            segment_sphere_sq_distance,
        )

        T = scn.period_s
        lim = arm_limits(robot, scn)
        chain = Chain.from_robot(robot)
        n = chain.n
        K = math.ceil(window_s / T - 1e-9)  # samples 0..K
        pre = np.asarray(prefix, dtype=float)
        P = len(pre)
        free = K + 1 - P  # samples P..K are decided
        L = len(scn.spheres)
        planes = [p.plane for p in scn.planes]

        q = ca.SX.sym("q", n)
        C = ca.SX.sym("c", 3, max(L, 1))
        ends = capsule_endpoints(chain, fk_all(chain, q))
        rows = []
        for j, (a, b) in enumerate(ends):
            r_cap = float(chain.capsule_radii[j])
            for i in range(L):
                d2 = segment_sphere_sq_distance(a, b, C[:, i])
                r = r_cap + float(scn.spheres[i].radius)
                rows.append(ca.sqrt(d2 + 1e-10) - r)
            for p in planes:
                pr = capsule_plane_rows(a, b, ca.DM(p.normal), float(p.offset))
                rows.append(pr - r_cap)
        f = ca.Function("sep", [q, C], [ca.vertcat(*rows)])
        n_rows = f.size1_out(0)

        X = ca.MX.sym("x", n, free)
        tm = ca.MX.sym("t")
        Q = ca.horzcat(ca.DM(pre[0]), ca.DM(pre.T), X)  # q_{-1} = q_0 (rest), prefix, free
        dQ = Q[:, 1:] - Q[:, :-1]
        ddQ = dQ[:, 1:] - dQ[:, :-1]
        # Sphere centres at the constrained samples.
        ks = np.arange(P, K + 1)
        cent = np.zeros((3, max(L, 1) * len(ks)))
        for s, k in enumerate(ks):
            c = scn.obstacles_at(float(k * T)).centers
            if L:
                cent[:, s * L : (s + 1) * L] = c.T
        fm = f.map(len(ks))
        sep = fm(Q[:, P + 1 :], ca.DM(cent))  # (n_rows, len(ks))
        g = [ca.vec(dQ[:, P:]), ca.vec(ddQ[:, P - 1 :]), ca.vec(sep - tm)]
        a_T2 = lim.acceleration * T * T
        v_T = lim.velocity * T
        lbg = np.concatenate([np.tile(-v_T, free), np.tile(-a_T2, free), np.zeros(n_rows * free)])
        ubg = np.concatenate(
            [np.tile(v_T, free), np.tile(a_T2, free), np.full(n_rows * free, np.inf)]
        )
        w = ca.DM(1.0 / a_T2)
        acc_cost = ca.sumsqr(ca.diag(w) @ ddQ[:, P - 1 :])
        J = -tm + 1e-5 * acc_cost / max(free, 1)
        nlp = {"x": ca.vertcat(ca.vec(X), tm), "f": J, "g": ca.vertcat(*g)}
        opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes",
                "ipopt.max_iter": params.max_iter, "ipopt.tol": 1e-6}  # fmt: skip
        self.solver = ca.nlpsol("escape", "ipopt", nlp, opts)
        self.lbx = np.concatenate([np.tile(lim.lower, free), [-np.inf]])
        self.ubx = np.concatenate([np.tile(lim.upper, free), [params.margin_cap_m]])
        self.lbg, self.ubg = lbg, ubg
        self.n, self.K, self.free, self.prefix, self.T = n, K, free, pre, T

    def solve(self, guess: FloatArray, margin: float) -> FloatArray:
        """Actual joint samples 0..K (K+1, n) from an initial guess of the same shape.

        ``margin``: the guess's smallest sample margin (IPOPT starts ``t`` there: an
        interior-point method does not keep a feasible start feasible otherwise).
        """
        t0 = min(margin, self.ubx[-1]) - 1e-3
        P = len(self.prefix)
        x0 = np.concatenate([guess[P:].reshape(-1), [t0]])
        x0[:-1] = np.clip(x0[:-1], self.lbx[:-1], self.ubx[:-1])
        sol = self.solver(x0=x0, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        X = np.asarray(sol["x"]).reshape(-1)[:-1].reshape(self.free, self.n)
        return np.vstack([self.prefix, X])


def verify(scn: Scenario, robot: Any, q_plan: FloatArray, substeps: int = 10
           ) -> tuple[float, FloatArray]:  # fmt: skip
    """Replay a planned actual trajectory as commands; (between-samples separation, actual q).

    Command k is the planned sample k + τ_d + 1 (the arm's delay line); after the plan the
    last sample is held. Separation is the metric of the benchmark: every capsule, spheres
    and planes, at the samples and ``substeps`` − 1 points between them (linear joints and
    spheres).
    """
    lim = arm_limits(robot, scn)
    d, T = scn.delay_samples, scn.period_s
    arm = DelayedArm(q_plan[0], lim, period=T, delay=d)
    qs = [arm.actual_state.q]
    K = len(q_plan) - 1
    for k in range(K):
        arm.step(q_plan[min(k + d + 1, K)])
        qs.append(arm.actual_state.q)
    q = np.array(qs)
    best = min(
        separation(robot.state(qq), scn.obstacles_at(t)).distance
        for t, qq in path_points(np.arange(K + 1) * T, q, substeps)
    )
    return float(best), q


def _sample_margin(scn: Scenario, robot: Any, q: FloatArray) -> float:
    """Smallest separation at the samples of a joint trajectory (where the NLP's rows are)."""
    T = scn.period_s
    return min(
        separation(robot.state(qk), scn.obstacles_at(k * T)).distance for k, qk in enumerate(q)
    )


def _random_move(
    rng: np.random.Generator, start: FloatArray, steps: int, period: float, lim: Any
) -> FloatArray:
    """(steps, n) a smooth move from ``start`` to a random joint target within ±1.2 rad.

    The target is reached in 1 s; rows are the samples after ``start`` (the first a period
    later).
    """
    target = np.clip(start + rng.uniform(-1.2, 1.2, start.size), lim.lower + 0.2, lim.upper - 0.2)
    s = np.clip(np.arange(1, steps + 1) * period, 0.0, 1.0)
    return start + (3 * s**2 - 2 * s**3)[:, None] * (target - start)


def _static_separation(scn: Scenario, robot: Any, q0: FloatArray, K: int) -> float:
    """Separation of the capsules no joint moves over samples 0..K (inf if there are none)."""
    fixed = [i for i in range(len(robot.capsules)) if i not in robot.moving_capsules]
    if not fixed:
        return math.inf
    st = robot.state(q0)
    segs, radii = st.capsule_segments[fixed], st.capsule_radii[fixed]
    return min(
        separation((segs, radii), scn.obstacles_at(k * scn.period_s)).distance
        for k in range(K + 1)
    )


def _run_q(scn: Scenario, robot: Any, controller: str, K: int) -> FloatArray:
    """Actual joints of a closed-loop run over samples 0..K (held after it ends)."""
    q = run_scenario(scn, controller, max_time_s=K * scn.period_s, robot=robot).q
    if len(q) < K + 1:
        q = np.vstack([q, np.tile(q[-1], (K + 1 - len(q), 1))])
    return q[: K + 1]


def _guesses(scn: Scenario, robot: Any, q0: FloatArray, K: int, params: EscapeParams
             ) -> Iterator[tuple[str, FloatArray]]:  # fmt: skip
    """Initial guesses (K+1, n), cheapest first; built lazily (a run costs ~1 s)."""
    lim = arm_limits(robot, scn)
    yield "held", np.tile(q0, (K + 1, 1))
    yield "plain", _run_q(scn, robot, "none", K)
    rng = np.random.default_rng(params.seed)
    for i in range(params.random_starts):
        yield f"random{i}", np.vstack([q0, _random_move(rng, q0, K, scn.period_s, lim)])
    for name in params.controller_starts:
        yield name, _run_q(scn, robot, name, K)


def find_escape(scn: Scenario, robot: Any, params: EscapeParams | None = None) -> EscapeResult:
    """Search for an escape trajectory (module docstring); stops at the first verified one."""
    import time

    p = params or EscapeParams()
    t0 = time.perf_counter()
    lim = arm_limits(robot, scn)
    q0 = start_configuration(robot, scn, lim)
    window = min(_window(scn, p.reach_m, p.max_window_s), p.max_window_s)
    prob = _Problem(scn, robot, np.tile(q0, (scn.delay_samples + 1, 1)), window, p)
    static = _static_separation(scn, robot, q0, prob.K)
    best = (-math.inf, "", np.tile(q0, (prob.K + 1, 1)))
    tried = 0
    for name, guess in _guesses(scn, robot, q0, prob.K, p):
        tried += 1
        plan = prob.solve(guess, _sample_margin(scn, robot, guess))
        sep, q = verify(scn, robot, plan, p.substeps)
        if sep > best[0]:
            best = (sep, name, q)
        if sep >= p.clear_m:
            break
        if name in ("held", "plain") or name in p.controller_starts:  # executable as it is
            sep, q = verify(scn, robot, guess, p.substeps)
            if sep > best[0]:
                best = (sep, f"{name} (as run)", q)
            if sep >= p.clear_m:
                break
    return EscapeResult(
        escapable=bool(best[0] >= p.clear_m),
        best_separation_m=float(best[0]),
        start=best[1],
        starts_tried=tried,
        window_s=prob.K * prob.T,
        covers_all=bool(window < p.max_window_s),
        static_separation_m=float(static),
        q=best[2],
        t=np.arange(prob.K + 1) * prob.T,
        solve_s=time.perf_counter() - t0,
    )


@dataclass(frozen=True)
class Deadline:
    """How late the escape may start: the arm tracks plainly until ``decide_s``.

    Attributes:
        decide_s: the latest decision time (s) found from which an escape still exists
            (the commands of the τ_d samples after it are plain tracking's, in flight).
        contact_s: the first time plain tracking touches an obstacle (s).
        lead_s: ``contact_s − decide_s``: how long before the contact a controller must
            have started to leave the plain motion.
        separation_m: the verified separation of the escape from ``decide_s``.
    """

    decide_s: float
    contact_s: float
    lead_s: float
    separation_m: float


def escape_deadline(scn: Scenario, robot: Any, params: EscapeParams | None = None
                    ) -> Deadline | None:  # fmt: skip
    """Bisect the latest decision sample with a verified escape (None: none from t = 0).

    Escape from a later decision is the same search with the plain-tracking samples up to
    the decision (and the τ_d after it) fixed; guesses: plain tracking continued, the arm
    held where the prefix ends (the NLP repairs the velocity jump), and two random moves.
    Assumes that what is escapable from a later decision is escapable from an earlier one
    (true of the problem; the local search could miss a case).
    """
    p = params or EscapeParams()
    lim = arm_limits(robot, scn)
    T, d = scn.period_s, scn.delay_samples
    window = min(_window(scn, p.reach_m, p.max_window_s), p.max_window_s)
    K = math.ceil(window / T - 1e-9)
    plain = _run_q(scn, robot, "none", K)
    contact = next(
        (
            t
            for t, q in path_points(np.arange(K + 1) * T, plain, p.substeps)
            if separation(robot.state(q), scn.obstacles_at(t)).distance < 0
        ),
        None,
    )
    if contact is None:
        return None
    rng = np.random.default_rng(p.seed)

    def escapable(j: int) -> float:
        prefix = plain[: min(j + d + 1, K)]
        prob = _Problem(scn, robot, prefix, window, p)
        P = len(prefix)
        held = np.vstack([prefix, np.tile(prefix[-1], (K + 1 - P, 1))])
        guesses = [plain, held]
        for _ in range(2):
            guesses.append(np.vstack([prefix, _random_move(rng, prefix[-1], K + 1 - P, T, lim)]))
        best = -math.inf
        for g in guesses:
            sep, _ = verify(scn, robot, prob.solve(g, _sample_margin(scn, robot, g)), p.substeps)
            best = max(best, sep)
            if best >= p.clear_m:
                break
        return best

    # escapable at lo (checked), not at hi (the sample of the contact)
    lo, hi = 0, math.floor(contact / T + 1e-9)
    sep_lo = escapable(lo)
    if sep_lo < p.clear_m:
        return None
    while hi - lo > 1:
        mid = (lo + hi) // 2
        sep = escapable(mid)
        if sep >= p.clear_m:
            lo, sep_lo = mid, sep
        else:
            hi = mid
    return Deadline(decide_s=lo * T, contact_s=contact, lead_s=contact - lo * T,
                    separation_m=float(sep_lo))  # fmt: skip
