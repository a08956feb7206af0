"""Predictive guard: choose among a few closed-loop behaviours by rolling each out.

Deviation from the thesis (CLIKFR decides from the geometry of one instant). CLIKFR's rows
are local: the dodge direction is the row normals' now, and on random crossings it can run
the arm into a sphere's later path or fold the elbow into its limit where the sphere then
finds it (``crossing_s14142_006``: a 0.5 m/s head-size sphere; CLIKFR turns joint 1 +67°
away from the goal, joint 3 parks at its 150° limit and the sphere hits it 3.4 s in, −89 mm;
the NMPC, which sees 0.7 s ahead, ducks toward the goal at +94 mm).

:class:`PredictiveGuard` wraps CLIKFR instances that differ only in parameters (the
``behaviours``) and a time warp of the reference (``rate`` 1 = on time, 0 = the task
paused, −1 = back along it). While a sphere can reach the arm within the horizon it
predicts, each period, where the current behaviour takes the arm over ``horizon_s``:
every behaviour is a closed-loop policy, stepped on the constant-velocity obstacle
prediction from the command memory (the same prediction CLIKFR itself uses; the arm is
taken to follow its commands, as the delay model does). Each rollout is scored by its
smallest surface distance (spheres and planes, every sphere of the model) at the times the
commands land, as a margin: the distance less ``safe_m`` (spheres) or ``plane_safe_m``
(planes). The behaviour in use is kept while its margin is ≥ 0;
otherwise the best-scoring one is taken (a braking plan is always a candidate), and it is
left again only for one better by ``hysteresis_m``, or for the default once that one is
safe. A primary (below) within ``hysteresis_m`` of the best is taken over it: the NMPC
re-plans every period and its plan, with no candidate safe, is a pessimistic prediction
(head-on 3040–3100 mm/s: held on a CLIKFR behaviour 8 periods, 4.6–24.6 mm; the NMPC
alone 43–45 mm; with this rule 35.7–39.9 mm). Its first command is what is sent, so a
command is still one CLIKFR step (with its limits) or one braking step.

With a ``primary`` controller (the NMPC: ``nmpc``; ``guard: false`` for the NMPC alone) the primary is
stepped every period and is the preferred behaviour; it is not rolled out but scored by its
own plan (``Command.info["plan"]``, 0.7 s) continued by the plain CLIKFR behaviour to the end
of the horizon, and when another behaviour's command is sent it is told so
(``NmpcController.override``), so its next step starts from what the arm was sent.

Cost: a rollout is ``horizon_s/T`` CLIKFR steps plus a separation per step, in one compiled
call (:mod:`hrc_avoidance._guard_kernel`; a Python loop of the same steps for a reference
that is not a line, or CLIKFR on its numpy backend); when no
sphere's predicted path over the horizon (a capsule from where it is to where it will be)
and no plane comes within ``gate_m`` of the arm, nothing is rolled out and the step is the
plain CLIKFR step. A rollout that falls below the best margin
found so far is cut short (it cannot be picked).

The prediction is the one every controller here uses: spheres on straight lines at their
estimated velocity. 1.5 s of it is long for a person; the guard only changes what is sent
when that prediction says the plain behaviour comes within ``safe_m``, and every command is
still a CLIKFR step inside the limits or a braking step, checked by the loop's shield.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from hrc_kinematics._kernels import capsule_capsule_kernel, min_distances_kernel
from hrc_kinematics.obstacles import HumanModel
from hrc_kinematics.trajectory import PoseSample
from numpy.typing import NDArray

from hrc_avoidance._guard_kernel import brake_into, brake_rollout_kernel, clikfr_rollout_kernel
from hrc_avoidance._params import check_numbers, switchable
from hrc_avoidance.errors import InvalidParameter
from hrc_avoidance.interface import ArmState, Command, Mode, Reference

__all__ = ["Behaviour", "GuardParams", "PredictiveGuard", "WarpedReference"]

FloatArray = NDArray[np.float64]

PRIMARY = -2  # candidate index of the primary controller (``primary``), if any
BRAKE = -1


@dataclass(frozen=True)
class Behaviour:
    """One candidate: CLIKFR parameter overrides and the reference's time rate."""

    name: str
    overrides: Mapping[str, Any] = field(default_factory=dict)
    rate: float = 1.0


#: The candidates, in order of preference (the first is the plain controller).
DEFAULT_BEHAVIOURS: tuple[Behaviour, ...] = (
    Behaviour("track"),
    Behaviour("pause", rate=0.0),
    Behaviour("present", {"lookahead_s": 0.0}),
    Behaviour("back", rate=-1.0),
    # the task paused, sphere rows active 1.5 s before contact (not 0.5 s) and kept 150 mm
    # clear (not 30 mm): a sphere sweeping across the upper arm near the base
    # (crossing_s1920_092: every other behaviour predicted −132 mm, ran −112 mm; this +26)
    Behaviour("evade", {"activation_horizon_s": 1.5, "sphere_clearance_m": 0.15}, rate=0.0),
)


@dataclass(frozen=True)
class GuardParams:
    """When and how far :class:`PredictiveGuard` looks (SI units).

    ``plan_knot_tolerance_m`` / ``plan_chord_tolerance_m``: what a primary's plan may come
    nearer than ``safe_m`` at its knots and on the linear chords between them
    (:meth:`PredictiveGuard._plan_margin`).
    """

    enabled: bool = True
    horizon_s: float = 1.5
    safe_m: float = 0.02
    plane_safe_m: float = 0.005
    hysteresis_m: float = 0.01
    gate_m: float = 0.5
    plan_knot_tolerance_m: float = 0.001
    plan_chord_tolerance_m: float = 0.005
    brake: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool) or not isinstance(self.brake, bool):
            raise InvalidParameter(
                "guard.enabled/brake", (self.enabled, self.brake), "must be true or false"
            )
        check_numbers(
            self,
            (
                "horizon_s",
                "safe_m",
                "plane_safe_m",
                "hysteresis_m",
                "gate_m",
                "plan_knot_tolerance_m",
                "plan_chord_tolerance_m",
            ),
            prefix="guard.",
            positive=("horizon_s",),
        )

    @classmethod
    def from_mapping(cls, raw: Mapping[str, Any] | bool | None) -> GuardParams:
        """``None`` → defaults, ``true``/``false`` → enabled or not, or a mapping."""
        return switchable(cls, raw, "guard")  # type: ignore[no-any-return]


class WarpedReference:
    """``inner`` on a warped clock: ``τ(t) = t − delay + (rate − 1)(t − t_anchor)``.

    The twist is scaled by ``rate`` (a paused task has zero reference velocity).
    """

    def __init__(self, inner: Reference, t_anchor: float, delay: float, rate: float) -> None:
        self.inner, self.t_anchor, self.delay, self.rate = inner, t_anchor, delay, rate

    @property
    def duration(self) -> float:
        """End time on the caller's clock (as if the rate stayed 1 from the anchor)."""
        return float(self.inner.duration) + self.delay

    @property
    def goal(self) -> FloatArray:
        """Final tool pose."""
        return np.asarray(self.inner.goal)

    def sample(self, t: float) -> PoseSample:
        """Pose at the warped time, twist × rate (zero past either end)."""
        tau = t - self.delay + (self.rate - 1.0) * (t - self.t_anchor)
        s = self.inner.sample(tau)
        if tau <= 0.0 or tau >= float(self.inner.duration):
            return PoseSample(pose=s.pose, twist=np.zeros(6))
        return PoseSample(pose=s.pose, twist=self.rate * np.asarray(s.twist))


def _axes(seg: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Contiguous (m, 3) end points of the capsule axes, as the compiled kernels take them."""
    return np.ascontiguousarray(seg[:, 0]), np.ascontiguousarray(seg[:, 1])


class PredictiveGuard:
    """CLIKFR behaviours built by ``make`` (and a ``primary``, if any); see the module doc."""

    def __init__(
        self,
        make: Callable[[Mapping[str, Any]], Any],
        robot: Any,
        params: GuardParams,
        *,
        joint_limits: Any,
        delay_samples: int,
        behaviours: Sequence[Behaviour] = DEFAULT_BEHAVIOURS,
        primary: Any = None,
    ) -> None:
        self.guard_params = params
        self.primary = primary  # e.g. the NMPC: scored by its own plan, never rolled out
        self.behaviours = tuple(behaviours)
        self.inners = [make(b.overrides) for b in self.behaviours]
        for c in self.inners:
            if not callable(getattr(c, "sync", None)) or getattr(c, "measured_offset", None):
                raise InvalidParameter(
                    "guard",
                    True,
                    "needs CLIKFR without measured_feedback (a rollout would advance its filter)",
                )
        if primary is not None and not callable(getattr(primary, "override", None)):
            raise InvalidParameter("guard", True, "the primary controller has no override()")
        self.inner = self.inners[0] if primary is None else primary
        self._default = 0 if primary is None else PRIMARY
        self.name, self.period = self.inner.name, self.inner.period
        self.robot = robot
        self.delay = int(delay_samples)
        lim = joint_limits if joint_limits is not None else robot.limits
        self._lo = np.array(lim.lower, dtype=float)
        self._hi = np.array(lim.upper, dtype=float)
        self._amax = np.array(lim.acceleration, dtype=float)
        self._steps = max(1, round(params.horizon_s / self.period))
        self._radii = np.ascontiguousarray(
            robot.state(0.5 * (self._lo + self._hi)).capsule_radii, dtype=np.float64
        )
        # the arm's capsules for the compiled rollouts (None: a robot without packed arrays)
        packed = ("_mats", "_axes", "_cap_frames", "_cap_offsets")
        self._arm = (
            tuple(np.ascontiguousarray(getattr(robot, a)) for a in packed)
            if all(hasattr(robot, a) for a in packed)
            else None
        )
        self.compiled = True  # False: every rollout in Python (tests compare the two)
        self.switches = 0
        self.rollouts = 0
        self.picks: dict[str, int] = {}
        self._reset_memory(np.zeros(len(self._lo)))

    def __getattr__(self, item: str) -> Any:
        if item == "inner" or item.startswith("__"):  # not yet set (copy, pickle)
            raise AttributeError(item)
        if item == "sync" and self.primary is None:
            return self._sync
        return getattr(self.inner, item)  # with a primary: its sync, if it has one

    def _reset_memory(self, q: FloatArray) -> None:
        self._q, self._dq = np.array(q, dtype=float), np.zeros_like(q, dtype=float)
        self._using = self._default  # index into behaviours; -1 braking, -2 the primary
        self._delay_s = 0.0  # how far the warped reference runs behind the task
        self._task: Any = None

    def reset(self, state: ArmState) -> None:
        """Reset every inner controller and the guard's memory."""
        for c in self.inners:
            c.reset(state)
        if self.primary is not None:
            self.primary.reset(state)
        self._reset_memory(np.asarray(state.q, dtype=float))
        self.switches = self.rollouts = 0
        self.picks = {}

    def _sync(self, q_cmd: FloatArray, dq_cmd: FloatArray) -> None:
        """``sync``: set the command memory the next step starts from (as ``CLIKFR.sync``).

        Offered only without a primary (the NMPC has no sync: the loop resets it instead).
        """
        self.inner.sync(q_cmd, dq_cmd)  # validates
        self._q = np.array(q_cmd, dtype=float).reshape(-1)
        self._dq = np.array(dq_cmd, dtype=float).reshape(-1)

    # ------------------------------------------------------------------ stepping

    def step(self, state: ArmState, obstacles: HumanModel, reference: Reference) -> Command:
        """One period: the behaviour in use, or a better one when its rollout is unsafe."""
        if reference is not self._task:  # a new task or recovery plan: on time again
            self._task, self._delay_s, self._using = reference, 0.0, self._default
        d = self._default
        primary = None
        if self.primary is not None:  # stepped every period: it keeps its own memory
            primary = self._step(PRIMARY, state, obstacles, reference, 0, None)
        if not self.guard_params.enabled or not self._near(state.t, obstacles):
            # nothing can reach the arm within the horizon: the plain behaviour, on the
            # task's clock as far as it has been held back
            if primary is not None:
                return self._commit(PRIMARY, primary)
            return self._commit(0, self._step(0, state, obstacles, reference, 0, None))
        scores: dict[int, tuple[float, Command]] = {}
        cands = list(range(len(self.behaviours))) + ([BRAKE] if self.guard_params.brake else [])
        if primary is not None:
            cands = [PRIMARY, *cands]
        order = [d] + [i for i in [self._using, *cands] if i != d]
        order = list(dict.fromkeys(order))
        safe = 0.0  # scores are margins over safe_m / plane_safe_m
        best = -math.inf
        for i in order:
            # a rollout that falls below the best so far cannot be picked: cut short
            bound = best if i not in (d, self._using) else -math.inf
            if i == PRIMARY:
                assert primary is not None
                scores[i] = (self._plan_margin(primary, state, obstacles, reference), primary)
            else:
                self.rollouts += 1
                margin, first = self._rollout(i, state, obstacles, reference, bound)
                assert first is not None
                scores[i] = (margin, first)
            best = max(best, scores[i][0])
            if i == d and scores[i][0] >= safe:
                break  # the plain behaviour is safe: back to it
            if i == self._using and scores[i][0] >= safe and d in scores:
                break
        if scores[d][0] >= safe:
            pick = d
        elif self._using in scores and scores[self._using][0] >= safe:
            pick = self._using
        else:
            pick = max(scores, key=lambda i: scores[i][0])
            cur = scores.get(self._using)
            h = self.guard_params.hysteresis_m
            if d == PRIMARY and scores[d][0] + h >= scores[pick][0]:
                pick = d  # the primary re-plans each period: overridden only for a clear gain
            elif cur is not None and cur[0] + h >= scores[pick][0]:
                pick = self._using
        if pick != self._using:
            self.switches += 1
        self.picks[self._name(pick)] = self.picks.get(self._name(pick), 0) + 1
        cmd = scores[pick][1]
        cmd.info["guard"] = self._name(pick)
        cmd.info["guard_score_m"] = scores[pick][0]
        return self._commit(pick, cmd)

    def _name(self, i: int) -> str:
        if i == PRIMARY:
            return str(self.primary.name)
        return "brake" if i == BRAKE else self.behaviours[i].name

    def _rate(self, i: int) -> float:
        """The reference's time rate under candidate ``i`` (braking holds the task)."""
        if i == BRAKE:
            return 0.0
        return 1.0 if i == PRIMARY else self.behaviours[i].rate

    def _commit(self, i: int, cmd: Command) -> Command:
        self._delay_s += (1.0 - self._rate(i)) * self.period
        if self.primary is not None and i != PRIMARY:
            self.primary.override(np.asarray(cmd.q, dtype=float))  # what was sent instead
        self._using = i
        self._q, self._dq = np.array(cmd.q, dtype=float), np.array(cmd.dq, dtype=float)
        return cmd

    def _near(self, t: float, obstacles: HumanModel) -> bool:
        """A sphere's predicted path over the horizon, or a plane, within ``gate_m`` of the arm.

        The path from now to the horizon's end is a capsule of the sphere's radius (a fast
        sphere can cross the arm between any few sampled instants), against the arm's
        capsules at the last command.
        """
        if obstacles.n_spheres == 0 and not obstacles.planes:
            return False
        seg = np.asarray(self.robot.capsule_segments(self._q))
        gate = self.guard_params.gate_m
        if obstacles.n_spheres:
            a, b = _axes(seg)
            c0 = np.ascontiguousarray(obstacles.predicted_centers(t), dtype=np.float64)
            c1 = np.ascontiguousarray(
                obstacles.predicted_centers(t + self._steps * self.period), dtype=np.float64
            )
            r = np.ascontiguousarray(obstacles.radii, dtype=np.float64)
            if float(capsule_capsule_kernel(a, b, self._radii, c0, c1, r)[0].min()) < gate:
                return True
        if not obstacles.planes:
            return False
        _, dp = min_distances_kernel(
            np.ascontiguousarray(seg), self._radii, np.zeros((0, 3)), np.zeros(0),
            obstacles.plane_array,
        )  # fmt: skip
        return bool(dp < gate)

    def _reference(self, i: int, reference: Reference, t_anchor: float) -> Reference:
        rate = self._rate(i)
        if rate == 1.0 and self._delay_s == 0.0:
            return reference
        return WarpedReference(reference, t_anchor, self._delay_s, rate)

    def _step(
        self,
        i: int,
        state: ArmState,
        obstacles: HumanModel,
        reference: Reference,
        j: int,
        ref: Reference | None,
        memory: tuple[FloatArray, FloatArray] | None = None,
    ) -> Command:
        q, dq = memory if memory is not None else (self._q, self._dq)
        t = state.t + j * self.period
        if i == BRAKE:
            return self._brake_step(q, dq)
        if i == PRIMARY:
            ref = self._reference(i, reference, state.t + self.delay * self.period)
            return self.primary.step(state, obstacles, ref)  # type: ignore[no-any-return]
        c = self.inners[i]
        c.sync(q, dq)
        if ref is None:
            ref = self._reference(i, reference, state.t + self.delay * self.period)
        return c.step(ArmState(state.q, state.dq, t), obstacles, ref)  # type: ignore[no-any-return]

    def _brake_step(self, q: FloatArray, dq: FloatArray) -> Command:
        u, v = np.empty_like(self._lo), np.empty_like(self._lo)
        brake_into(np.ascontiguousarray(q, dtype=np.float64),
                   np.ascontiguousarray(dq, dtype=np.float64),
                   self._lo, self._hi, self._amax, self.period, u, v)  # fmt: skip
        return Command(q=u, dq=v, mode=Mode.STOPPING)

    def _landed_margin(
        self, q: FloatArray, obstacles: HumanModel, state: ArmState, j: int
    ) -> float:
        """Margin of the arm at ``q``, the command of step ``j``, where it lands.

        Smallest distance over ``safe_m`` (spheres at ``t + (j + τ_d + 1)·T``) or
        ``plane_safe_m`` (planes): the compiled distances the rollout kernels use
        (``min_distances_kernel``).
        """
        seg = self.robot.capsule_segments(q)
        t = state.t + (j + self.delay + 1) * self.period
        c = np.ascontiguousarray(obstacles.predicted_centers(t), dtype=np.float64)
        r = np.ascontiguousarray(obstacles.radii, dtype=np.float64)
        ds, dp = min_distances_kernel(
            np.ascontiguousarray(seg), self._radii, c, r, obstacles.plane_array
        )
        return min(ds - self.guard_params.safe_m, dp - self.guard_params.plane_safe_m)

    def _plan_margin(
        self, cmd: Command, state: ArmState, obstacles: HumanModel, reference: Reference
    ) -> float:
        """Margin of the primary's own plan, continued by plain CLIKFR to the horizon's end.

        ``info["plan"]``: the arm positions from this command on (the NMPC's 0.7 s);
        ``info["plan_knots"]``: which of them are the plan's own states. The NMPC keeps
        d_s = ``safe_m`` at its knots with soft rows (``plan_knot_tolerance_m`` = 1 mm
        counted in its favour there, as its own row tolerance); between two knots the plan
        is linear in joint space, a chord that cuts toward a sphere the arm curves around
        (``plan_chord_tolerance_m`` = 5 mm). Planar NMPC thesis row: knots at −0.1 mm,
        chords at −3 mm; with neither counted the guard overrode the NMPC 14 periods
        (t/T 1.17; 1.01 with them). 300 crossings: 287 bit-identical, aggregates the same.
        """
        plan = np.asarray(cmd.info.get("plan", np.zeros((0, len(self._lo)))), dtype=float)
        if plan.ndim != 2 or len(plan) == 0:
            plan = np.asarray(cmd.q, dtype=float)[None]
        knots = np.asarray(cmd.info.get("plan_knots", np.ones(len(plan), dtype=bool)), bool)
        knot_tol = self.guard_params.plan_knot_tolerance_m
        chord_tol = self.guard_params.plan_chord_tolerance_m
        T = self.period
        worst = math.inf
        for j, q in enumerate(plan[: self._steps]):
            m = self._landed_margin(q, obstacles, state, j)
            chord = j < len(knots) and not knots[j]
            worst = min(worst, m + (chord_tol if chord else knot_tol))
        if len(plan) < self._steps:
            prev = plan[-2] if len(plan) > 1 else self._q
            mem = (plan[-1], (plan[-1] - prev) / T)
            tail, _ = self._rollout(0, state, obstacles, reference, start=len(plan), memory=mem)
            worst = min(worst, tail)
        return worst

    def _rollout(
        self,
        i: int,
        state: ArmState,
        obstacles: HumanModel,
        reference: Reference,
        bound: float = -math.inf,
        *,
        start: int = 0,
        memory: tuple[FloatArray, FloatArray] | None = None,
    ) -> tuple[float, Command | None]:
        """(smallest predicted margin, first command) of behaviour ``i``.

        Steps ``start`` … horizon from ``memory`` (default: the last command sent); stops
        as soon as the margin is below ``bound`` (then it is only an upper bound). One
        compiled call when it can (:mod:`hrc_avoidance._guard_kernel`), else
        :meth:`_rollout_python`, the same steps.
        """
        if self.compiled and self._arm is not None and start < self._steps:
            got = self._rollout_compiled(i, state, obstacles, reference, bound, start, memory)
            if got is not None:
                return got
        return self._rollout_python(i, state, obstacles, reference, bound, start, memory)

    def _rollout_compiled(
        self,
        i: int,
        state: ArmState,
        obstacles: HumanModel,
        reference: Reference,
        bound: float,
        start: int,
        memory: tuple[FloatArray, FloatArray] | None,
    ) -> tuple[float, Command | None] | None:
        """:meth:`_rollout` in one compiled call; None when CLIKFR cannot run compiled."""
        q0, dq0 = memory if memory is not None else (self._q, self._dq)
        q0 = np.ascontiguousarray(q0, dtype=np.float64)
        dq0 = np.ascontiguousarray(dq0, dtype=np.float64)
        mats, axes, s_frames, s_offsets = self._arm  # type: ignore[misc]
        T = self.period
        n_steps = self._steps - start
        traj = np.empty((n_steps, 2, len(q0)))
        planes = obstacles.plane_array
        gp = self.guard_params
        if i == BRAKE:  # (CLIKFR's rollouts get the spheres from its compiled_step)
            if obstacles.n_spheres:
                c = np.ascontiguousarray(obstacles.centers, dtype=np.float64)
                r = np.ascontiguousarray(obstacles.radii, dtype=np.float64)
                v = np.ascontiguousarray(obstacles.velocities, dtype=np.float64)
            else:
                c, r, v = np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3))
            worst, _ = brake_rollout_kernel(
                q0, dq0, float(state.t), start, self._steps, self.delay, T, self._lo,
                self._hi, self._amax, mats, axes, s_frames, s_offsets, self._radii, c, r, v,
                float(obstacles.stamp), planes, gp.safe_m, gp.plane_safe_m, float(bound), traj,
            )  # fmt: skip
            return float(worst), Command(q=traj[0, 0].copy(), dq=traj[0, 1].copy(),
                                         mode=Mode.STOPPING)  # fmt: skip
        inner = self.inners[i]
        if getattr(inner, "delay_samples", None) != self.delay:
            return None
        compiled_step = getattr(inner, "compiled_step", None)
        args = compiled_step(obstacles, reference) if compiled_step is not None else None
        if args is None:
            return None
        rate = self._rate(i)
        on = not (rate == 1.0 and self._delay_s == 0.0)  # else the task's own clock
        warp = np.array([state.t + self.delay * T, self._delay_s, rate, 1.0 if on else 0.0])
        info0 = np.zeros_like(args[-1])
        worst, _ = clikfr_rollout_kernel(
            q0, dq0, float(state.t), start, self._steps, self.delay, warp,
            float(obstacles.stamp), *args, s_frames, s_offsets, self._radii, planes, gp.safe_m,
            gp.plane_safe_m, float(bound), traj, info0,
        )  # fmt: skip
        return float(worst), inner.command(traj[0, 0], traj[0, 1], info0)

    def _rollout_python(
        self,
        i: int,
        state: ArmState,
        obstacles: HumanModel,
        reference: Reference,
        bound: float = -math.inf,
        start: int = 0,
        memory: tuple[FloatArray, FloatArray] | None = None,
    ) -> tuple[float, Command | None]:
        """:meth:`_rollout` one controller step at a time."""
        T = self.period
        ref = None if i == BRAKE else self._reference(i, reference, state.t + self.delay * T)
        mem = memory if memory is not None else (self._q, self._dq)
        first: Command | None = None
        worst = math.inf
        for j in range(start, self._steps):
            cmd = self._step(i, state, obstacles, reference, j, ref, mem)
            if first is None:
                first = cmd
            q = np.asarray(cmd.q, dtype=float)
            mem = (q, np.asarray(cmd.dq, dtype=float))
            worst = min(worst, self._landed_margin(q, obstacles, state, j))
            if worst < bound:
                break
        return worst, first
