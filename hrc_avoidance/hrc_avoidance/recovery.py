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
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from hrc_kinematics.geometry import capsule_sphere
from hrc_kinematics.ik import continue_ik
from hrc_kinematics.obstacles import HumanModel
from hrc_kinematics.trajectory import LinePoseReference, PoseSample, lspb, pose_error
from numpy.typing import NDArray

from hrc_avoidance._params import check_numbers, switchable
from hrc_avoidance.errors import InvalidParameter
from hrc_avoidance.interface import ArmState, Command, Controller, Reference

__all__ = ["GoalRecovery", "JointPathReference", "RecoveryParams", "ShiftedReference"]

FloatArray = NDArray[np.float64]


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
            ),
            prefix="recovery.",
            positive=("speed_fraction", "max_speed_m_s"),
        )

    @classmethod
    def from_mapping(cls, raw: Mapping[str, Any] | bool | None) -> RecoveryParams:
        """From a ``recovery:`` mapping (or true/false); unknown keys are errors."""
        return switchable(cls, raw, "recovery")  # type: ignore[no-any-return]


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
        self.plans = 0
        self._q0: FloatArray | None = None
        self._task: Any = None
        self._plan: Any = None
        self._last_plan_t = -math.inf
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
        self._last_plan_t = -math.inf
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
        if t < float(task.duration) + p.after_s or t < float(active.duration) + p.after_s:
            self._errors.clear()
            return
        q = np.asarray(cmd.q, dtype=float)
        e = pose_error(np.asarray(task.goal), self.robot.fk(q))
        err = float(
            np.linalg.norm(e[:3])
        ) + self.recovery_params.tolerance_m / p.tolerance_rad * float(np.linalg.norm(e[3:]))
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
        plan = self._line(q, np.asarray(task.goal)) or self._joint(q, task)
        if plan is not None:
            self._plan = ShiftedReference(plan, t)
            self._last_plan_t = t
            self._errors.clear()
            self.plans += 1

    def _clear(self, q: FloatArray, obstacles: HumanModel, t: float) -> bool:
        if not obstacles.n_spheres:
            return True
        st = self.robot.state(q)
        seg = st.capsule_segments
        for dt in (0.0, 0.5 * self.recovery_params.lookahead_s, self.recovery_params.lookahead_s):
            c = obstacles.predicted_centers(t + dt)
            d = capsule_sphere(seg[:, 0], seg[:, 1], st.capsule_radii, c, obstacles.radii)
            if float(np.min(d.distance)) < self.recovery_params.clear_m:
                return False
        return True

    def _duration(self, dq_path: FloatArray, length_m: float) -> float:
        p = self.recovery_params
        t_joint = 1.5 * float(np.max(np.abs(dq_path) / (p.speed_fraction * self._vmax)))
        t_tool = 1.5 * length_m / p.max_speed_m_s
        return max(p.min_duration_s, t_joint, t_tool)

    def _line(self, q: FloatArray, goal: FloatArray) -> Any:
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
        travel = np.sum(np.abs(np.diff(np.array(qs), axis=0)), axis=0)
        dur = self._duration(travel, float(np.linalg.norm(goal[:3, 3] - T0[:3, 3])))
        return LinePoseReference(T0, goal, dur)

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

    def _joint(self, q: FloatArray, task: Reference) -> Any:
        qg = self._goal_branch(q, task)
        if qg is None:
            return None
        qg = np.clip(qg, self._lo, self._hi)
        length = float(np.linalg.norm(self.robot.fk(qg)[:3, 3] - self.robot.fk(q)[:3, 3]))
        return JointPathReference(self.robot, q, qg, self._duration(qg - q, length))
