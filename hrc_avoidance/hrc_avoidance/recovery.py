"""Goal recovery after a dodge: re-plan the task when the arm is left off the goal.

Deviation from the thesis (which has no recovery: its torso run is "stopped manually").
After a dodge the reference has run to its end while the arm was held back, and the
Cartesian pose task alone can park the arm with a joint at its limit for ever: a base turn
of −140° to run from a sphere leaves joint 1 at −180° while the goal needs −48°, and the
tool-space error points the "short" way, through the limit (random crossings, issue 9).

:class:`GoalRecovery` wraps any controller. Once the task's reference has ended (plus
``after_s``), while the goal is not reached, the arm is stalled (the goal error — position
plus ``tolerance_m/tolerance_rad`` × orientation — shrank by less than a fifth over the last
``stall_s``, or a joint is within 0.05 rad of its limit with more than 20 mm left) and no
sphere is within ``clear_m`` of the arm
now or ``lookahead_s`` ahead (constant-velocity prediction), it re-plans from the last
command and hands the inner controller a new reference, which that controller tracks with
all its avoidance rows / constraints as any other motion:

1. a straight line (LSPB) to the goal when its IK continuation from the current joints
   stays ``margin_rad`` inside every joint limit with no branch jump;
2. otherwise a joint-space LSPB to the goal-consistent IK branch — the branch plain tracking
   of the original line reaches from the start configuration (IK continued along it), or,
   when that fails, the analytic branch nearest the current joints — given to the
   controller as the tool pose FK(q(t)) and twist J(q(t))·q̇(t).

Durations take ``speed_fraction`` of the joint velocity limits (LSPB peak 1.5× mean) and at
most ``max_speed_m_s`` of tool speed, at least ``min_duration_s``. A plan that has ended
without reaching the goal is re-planned (at most every ``interval_s``).

While the task still runs, the same kind of plan is made (at most every 0.1 s, and
``interval_s`` after the last) once the arm is more than ``lag_m`` behind the reference it
tracks (the same error measure), no sphere comes within ``clear_m`` of it over the next
``lag_lookahead_s`` (every 0.1 s), the plan's own arm, every 0.1 s of it, stays ``clear_m``
from each sphere on its predicted path and no nearer a plane than now, and the plan arrives
before the tracking would: before ``max(task end, now + lag / return_speed_m_s)``. After a
dodge the reference has run on; the pose task alone brings the arm back at its feedback
cap, with the wrist left up to 1–2 rad off by the position-only mode, and finishes after
the task's end. Why each condition (random crossings, issue 9; ``hrc bench thesis``): the
look-ahead is long because CLIKFR's looked-ahead rows push the arm off its path 1.2 s
before a sphere arrives (with 0.5 s the arm was re-planned during its dodge, from rest,
every ``interval_s``: `crossing_s1920_062` 4–5 plans, t/T 1.28 → 2.77); without the path
check a line to the goal ran past the slow sphere of ``elfin5_thesis_dynamic`` (10 mm/s:
91 → 30 mm, t/T 1.44 → 4.22); without the arrival test 2–3 s joint-space plans replaced a
task that was about to end (head-on 750 / 1000 mm/s: t/T 1.03 / 0.98 → 1.25 / 1.23). The
plain defaults keep ``lag_m`` = 0 (after the task's end only); CLIKFR's are
:data:`CLIKFR_RECOVERY`.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from hrc_kinematics._kernels import min_distances_kernel
from hrc_kinematics.ik import continue_ik
from hrc_kinematics.obstacles import HumanModel
from hrc_kinematics.trajectory import LinePoseReference, PoseSample, lspb, pose_error
from numpy.typing import NDArray

from hrc_avoidance._params import check_numbers, switchable
from hrc_avoidance.errors import InvalidParameter
from hrc_avoidance.interface import ArmState, Command, Controller, Reference

__all__ = [
    "CLIKFR_RECOVERY",
    "GoalRecovery",
    "JointPathReference",
    "RecoveryParams",
    "ShiftedReference",
]

FloatArray = NDArray[np.float64]
_TRY_EVERY_S = 0.1  # a re-plan during the task refused (its path not clear) is retried this often
_NO_PLANES = np.zeros((0, 4))


@dataclass(frozen=True)
class RecoveryParams:
    """When and how :class:`GoalRecovery` re-plans (SI units)."""

    enabled: bool = True
    after_s: float = 0.1
    stall_s: float = 0.3
    clear_m: float = 0.12
    lookahead_s: float = 0.5
    interval_s: float = 0.5
    margin_rad: float = 0.15
    speed_fraction: float = 0.8
    max_speed_m_s: float = 0.5
    min_duration_s: float = 0.3
    tolerance_m: float = 1e-3
    tolerance_rad: float = 0.05
    lag_m: float = 0.0
    lag_lookahead_s: float = 1.5
    return_speed_m_s: float = 0.5

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise InvalidParameter("recovery.enabled", self.enabled, "must be true or false")
        check_numbers(
            self,
            (
                "after_s",
                "stall_s",
                "clear_m",
                "lookahead_s",
                "interval_s",
                "margin_rad",
                "speed_fraction",
                "max_speed_m_s",
                "min_duration_s",
                "tolerance_m",
                "tolerance_rad",
                "lag_m",
                "lag_lookahead_s",
                "return_speed_m_s",
            ),
            prefix="recovery.",
            positive=("speed_fraction", "max_speed_m_s", "return_speed_m_s"),
        )

    @classmethod
    def from_mapping(cls, raw: Mapping[str, Any] | bool | None) -> RecoveryParams:
        """From a ``recovery:`` mapping (or true/false); unknown keys are errors."""
        return switchable(cls, raw, "recovery")  # type: ignore[no-any-return]


#: CLIKFR's recovery, under a scenario's ``recovery`` mapping: the re-plan while the task runs
#: (``lag_m``, ``return_speed_m_s`` = its feedback cap near obstacles) and plans at up to
#: 1.0 m/s of tool speed and 0.95 of the joint velocity limits (0.5 m/s / 0.8 were slower than
#: the pose task's own return). 500 crossings of five used seeds: median t/T 1.48 → 1.42 (per
#: seed 1.36–1.58 → 1.32–1.47), goal 98.4 → 100 %, collision-free 97.8 → 98.0 %; the thesis
#: rows' separations unchanged but one (−1.8 mm). The NMPC keeps the plain defaults: with the
#: re-plan its t/T stayed 1.22 on 300 and one goal was lost (docs/benchmarks.md "Stop 27").
CLIKFR_RECOVERY: Mapping[str, Any] = {
    "lag_m": 0.15,
    "max_speed_m_s": 1.0,
    "speed_fraction": 0.95,
    "return_speed_m_s": 0.25,
}


class ShiftedReference:
    """A reference started at time ``t0``: ``sample(t) = inner.sample(t − t0)``."""

    def __init__(self, inner: Any, t0: float) -> None:
        self.inner, self.t0 = inner, float(t0)

    @property
    def duration(self) -> float:
        """End time (s) on the caller's clock."""
        return self.t0 + float(self.inner.duration)

    @property
    def goal(self) -> FloatArray:
        """Final tool pose."""
        return np.asarray(self.inner.goal)

    def sample(self, t: float) -> PoseSample:
        """Pose and twist at ``t`` (clamped to the plan)."""
        return self.inner.sample(float(t) - self.t0)  # type: ignore[no-any-return]


class JointPathReference:
    """Joint-space LSPB from ``q0`` to ``q1`` over ``duration``, as tool pose and twist."""

    def __init__(self, robot: Any, q0: FloatArray, q1: FloatArray, duration: float) -> None:
        self.robot = robot
        self.q0, self.q1 = np.array(q0, dtype=float), np.array(q1, dtype=float)
        self._duration = float(duration)
        self._goal = robot.fk(self.q1)

    @property
    def duration(self) -> float:
        """Time (s) of arrival."""
        return self._duration

    @property
    def goal(self) -> FloatArray:
        """Final tool pose (FK of the target joints)."""
        return np.asarray(self._goal)

    def sample(self, t: float) -> PoseSample:
        """FK(q(t)) and J(q(t))·q̇(t)."""
        s, ds, _ = lspb(0.0, 1.0, self._duration, min(max(float(t), 0.0), self._duration))
        q = self.q0 + float(s) * (self.q1 - self.q0)
        dq = float(ds) * (self.q1 - self.q0)
        st = self.robot.state(q)
        return PoseSample(pose=np.array(st.tool), twist=np.asarray(st.jacobian) @ dq)


def _continue_ik(robot: Any, T: FloatArray, q: FloatArray) -> FloatArray | None:
    """The tracking branch's IK of ``T`` from ``q`` (tolerance 1e-7, 15 Newton steps)."""
    return continue_ik(robot, T, q, tol=1e-7, iterations=15)


class GoalRecovery:
    """Wraps a controller; re-plans the task after a dodge (see the module docstring)."""

    def __init__(
        self, inner: Controller, robot: Any, params: RecoveryParams, joint_limits: Any = None
    ) -> None:
        self.inner = inner
        self.robot = robot
        self.recovery_params = params
        self.name = inner.name
        self.period = inner.period
        lim = joint_limits if joint_limits is not None else robot.limits
        self._lo = np.array(lim.lower, dtype=float)
        self._hi = np.array(lim.upper, dtype=float)
        self._vmax = np.array(lim.velocity, dtype=float)
        self._cap_radii = np.ascontiguousarray(robot.capsule_radii, dtype=np.float64)
        self.plans = 0
        self._q0: FloatArray | None = None
        self._task: Any = None
        self._plan: Any = None
        self._last_plan_t = -math.inf
        self._last_try_t = -math.inf
        self._goal_q: FloatArray | None = None
        self._errors: deque[tuple[float, float]] = deque(
            maxlen=int(params.stall_s / self.period) + 3
        )

    def __getattr__(self, item: str) -> Any:
        if item == "inner" or item.startswith("__"):  # not yet set (copy, pickle)
            raise AttributeError(item)
        return getattr(self.inner, item)

    def reset(self, state: ArmState) -> None:
        """Reset the inner controller and forget any plan."""
        self.inner.reset(state)
        self._q0 = np.array(state.q, dtype=float)
        self._task, self._plan, self._goal_q = None, None, None
        self._last_plan_t = self._last_try_t = -math.inf
        self._errors.clear()
        self.plans = 0

    def step(self, state: ArmState, obstacles: HumanModel, reference: Reference) -> Command:
        """One period of the inner controller on the task or on the current recovery plan."""
        if reference is not self._task:  # a new task: drop plans made for the old one
            self._task, self._plan, self._goal_q = reference, None, None
        active = self._plan if self._plan is not None else reference
        cmd = self.inner.step(state, obstacles, active)
        if self.recovery_params.enabled:
            self._maybe_plan(state.t, cmd, obstacles, reference, active)
        if self._plan is not None:
            cmd.info["recovery_plans"] = self.plans
        return cmd

    # Private methods.

    def _maybe_plan(
        self, t: float, cmd: Command, obstacles: HumanModel, task: Reference, active: Any
    ) -> None:
        p = self.recovery_params
        q = np.asarray(cmd.q, dtype=float)
        if t < float(task.duration) + p.after_s or t < float(active.duration) + p.after_s:
            self._errors.clear()
            # Far behind the running reference after a dodge, and clear: re-plan to the goal.
            if (
                p.lag_m > 0
                and t - self._last_plan_t >= p.interval_s
                and t - self._last_try_t >= _TRY_EVERY_S
            ):
                lag = self._error(np.asarray(active.sample(t).pose), q)
                ahead = np.arange(0.0, p.lag_lookahead_s + 1e-9, 0.1)
                if lag > p.lag_m and self._clear(q, obstacles, t, ahead):
                    self._last_try_t = t
                    got = self._to_goal(q, task, t)
                    # only a plan that arrives before the tracking would
                    t_track = max(float(task.duration), t + lag / p.return_speed_m_s)
                    if (
                        got is not None
                        and t + got[2] < t_track
                        and self._path_clear(*got[1:], obstacles, t)
                    ):
                        self._adopt(got[0], t)
            return
        err = self._error(np.asarray(task.goal), q)
        self._errors.append((t, err))
        if err <= 2 * p.tolerance_m or t - self._last_plan_t < p.interval_s:
            return
        # Stalled: the error shrank by less than a fifth over the last stall_s (or a joint is
        # at its limit with a large error left).
        old = [x for (tt, x) in self._errors if tt <= t - p.stall_s + 1e-9][-1:]
        at_limit = bool(np.any(np.minimum(q - self._lo, self._hi - q) < 0.05)) and err > 0.02
        if not at_limit and (not old or err < 0.8 * old[-1]):
            return
        if not self._clear(q, obstacles, t):
            return
        got = self._to_goal(q, task, t)
        self._adopt(None if got is None else got[0], t)

    def _error(self, pose: FloatArray, q: FloatArray) -> float:
        """Position error plus ``tolerance_m/tolerance_rad`` × orientation error of FK(q)."""
        p = self.recovery_params
        e = pose_error(pose, self.robot.fk(q))
        return float(np.linalg.norm(e[:3])) + p.tolerance_m / p.tolerance_rad * float(
            np.linalg.norm(e[3:])
        )

    def _adopt(self, plan: Any, t: float) -> None:
        if plan is not None:
            self._plan = plan
            self._last_plan_t = t
            self._errors.clear()
            self.plans += 1

    def _clear(self, q: FloatArray, obstacles: HumanModel, t: float, ahead: Any = None) -> bool:
        """No sphere within ``clear_m`` of the arm at ``q`` at each of ``t + ahead``.

        ``ahead`` (s) defaults to now, half ``lookahead_s`` and ``lookahead_s``; spheres on
        constant-velocity paths.
        """
        if not obstacles.n_spheres:
            return True
        seg = np.ascontiguousarray(self.robot.capsule_segments(q))
        L = self.recovery_params.lookahead_s
        for dt in (0.0, 0.5 * L, L) if ahead is None else ahead:
            ds, _ = self._distances(seg, obstacles, t + dt, _NO_PLANES)
            if ds < self.recovery_params.clear_m:
                return False
        return True

    def _distances(
        self, seg: FloatArray, obstacles: HumanModel, t: float, planes: FloatArray
    ) -> tuple[float, float]:
        """(nearest sphere at ``t``, nearest of ``planes``) surface distance of capsules ``seg``."""
        centers = obstacles.predicted_centers(t) if obstacles.n_spheres else np.zeros((0, 3))
        ds, dp = min_distances_kernel(
            seg, self._cap_radii, np.ascontiguousarray(centers, dtype=np.float64),
            np.ascontiguousarray(obstacles.radii, dtype=np.float64), planes,
        )  # fmt: skip
        return float(ds), float(dp)

    def _duration(self, dq_path: FloatArray, length_m: float) -> float:
        p = self.recovery_params
        t_joint = 1.5 * float(np.max(np.abs(dq_path) / (p.speed_fraction * self._vmax)))
        t_tool = 1.5 * length_m / p.max_speed_m_s
        return max(p.min_duration_s, t_joint, t_tool)

    def _to_goal(self, q: FloatArray, task: Reference, t: float) -> Any:
        """The line to the goal, else the joint-space plan; None: neither.

        Returned as (plan, joints at path fraction s, duration).
        """
        return self._line(q, task, t) or self._joint(q, task, t)

    def _path_clear(self, path: Any, dur: float, obstacles: HumanModel, t: float) -> bool:
        """The plan's arm every 0.1 s: ``clear_m`` from each sphere, no nearer a plane than now.

        Spheres on their predicted paths; the plane bound is at most ``clear_m``.
        """
        p = self.recovery_params
        plane_floor = -math.inf
        for k, tk in enumerate(np.append(np.arange(0.0, dur, 0.1), dur)):
            s, _, _ = lspb(0.0, 1.0, dur, float(tk))
            seg = np.ascontiguousarray(self.robot.capsule_segments(path(float(s))))
            ds, dp = self._distances(seg, obstacles, t + float(tk), obstacles.plane_array)
            if k == 0:
                plane_floor = min(dp, p.clear_m) - 0.01
            if ds < p.clear_m or dp < plane_floor:
                return False
        return True

    def _line(self, q: FloatArray, task: Reference, t: float) -> Any:
        goal = np.asarray(task.goal)
        T0 = self.robot.fk(q)
        ref = LinePoseReference(T0, goal, 1.0)
        lo, hi = (
            self._lo + self.recovery_params.margin_rad,
            self._hi - self.recovery_params.margin_rad,
        )
        qs, cur = [q], q
        for s in np.linspace(0.0, 1.0, 21)[1:]:
            nxt = _continue_ik(self.robot, ref.sample(float(s)).pose, cur)
            if nxt is None or np.max(np.abs(nxt - cur)) > 0.3:
                return None
            if np.any(nxt < lo) or np.any(nxt > hi):
                return None
            qs.append(nxt)
            cur = nxt
        path = np.array(qs)
        travel = np.sum(np.abs(np.diff(path, axis=0)), axis=0)
        dur = self._duration(travel, float(np.linalg.norm(goal[:3, 3] - T0[:3, 3])))

        def joints(s: float) -> FloatArray:  # the IK path at path fraction s
            x = min(max(s, 0.0), 1.0) * (len(path) - 1)
            i = min(int(x), len(path) - 2)
            return path[i] + (x - i) * (path[i + 1] - path[i])  # type: ignore[no-any-return]

        return LinePoseReference(T0, goal, dur, t_start=t), joints, dur

    def _goal_branch(self, q: FloatArray, task: Reference) -> FloatArray | None:
        if self._goal_q is None and self._q0 is not None:
            # The branch plain tracking of the task reaches: IK continued along it from q0.
            cur: FloatArray | None = self._q0
            dur = float(task.duration)
            for t in np.linspace(0.0, dur, 31)[1:]:
                cur = _continue_ik(self.robot, task.sample(float(t)).pose, cur)
                if cur is None:
                    break
            if cur is not None and np.all(cur >= self._lo) and np.all(cur <= self._hi):
                self._goal_q = cur
        if self._goal_q is not None:
            return self._goal_q
        res = self.robot.ik(np.asarray(task.goal), q_seed=q)
        return None if not res.success or res.q is None else np.asarray(res.q, dtype=float)

    def _joint(self, q: FloatArray, task: Reference, t: float) -> Any:
        qg = self._goal_branch(q, task)
        if qg is None:
            return None
        qg = np.clip(qg, self._lo, self._hi)
        length = float(np.linalg.norm(self.robot.fk(qg)[:3, 3] - self.robot.fk(q)[:3, 3]))
        dur = self._duration(qg - q, length)
        plan = ShiftedReference(JointPathReference(self.robot, q, qg, dur), t)
        return plan, (lambda s: q + s * (qg - q)), dur
