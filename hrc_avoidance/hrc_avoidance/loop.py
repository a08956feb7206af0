"""The avoidance loop: inputs with their own stamps → one guarded joint command per period.

Pure (no rclpy). The ROS ``avoidance_node`` and the offline runner (``hrc_sim.runner``) both
drive this one class, so every scenario and benchmark goes through the path a real arm gets:

1. **gates** on every input (:mod:`hrc_avoidance.gates`): a future or old stamp, an
   implausible model (speed, radius, count, position) or a jumping joint reading is
   dropped and counted by reason;
2. **freshness**: a human model older than ``max_model_age`` by the end of the coming
   period, or joint states older than ``joint_state_timeout`` (or none) → brake;
3. **goal sequencing** and the **controller** call, on one time base: every stamp is on
   the caller's clock (ROS time in the node, simulated time offline); the controller gets
   them all shifted by the same epoch (the start of the current move, moved on while the
   arm brakes so the reference pauses) — never two clocks mixed (the 1.8e9 s bug);
4. a controller exception or a non-finite command → brake, counted in ``controller_errors``;
5. the **final clamp** (:func:`hrc_kinematics.limits.clamp_command`): position, velocity
   and acceleration limits relative to the last command, from any measured state;
6. the **shield** (:mod:`hrc_avoidance.shield`): the command is published only if the arm
   can still brake to rest outside the person's reachable occupancy; if not, the first
   verified evasive command, else the loop follows the last verified fail-safe trajectory
   (braking from the last command). With the shield on, 5 and 6 are one compiled call
   (:meth:`~hrc_avoidance.shield.Shield.decide`).

Commands always continue from the last published command (never from a measured state,
which could jump), and a braking period is always :func:`~hrc_kinematics.limits.brake_step`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
from hrc_kinematics.limits import JointLimits, brake_step, clamp_command
from hrc_kinematics.obstacles import HumanModel
from hrc_kinematics.trajectory import LinePoseReference, pose_error
from numpy.typing import NDArray

from hrc_avoidance.gates import (
    DropReason,
    GateParams,
    check_joint_state,
    check_model,
    check_model_size,
    fresh,
)
from hrc_avoidance.interface import ArmState, Command, Controller, Mode
from hrc_avoidance.shield import (
    Shield,
    ShieldParams,
    ShieldVerdict,
)

__all__ = [
    "AvoidanceLoop",
    "LoopOutput",
    "LoopStatus",
    "ShieldState",
    "StopReason",
    "Task",
    "warm_up",
]

FloatArray = NDArray[np.float64]


class ShieldState(StrEnum):
    """What the shield did this period."""

    OFF = "off"
    VERIFIED = "verified"  # the controller's command was verified and published
    EVADING = "evading"  # it failed; a verified evasive command was published instead
    INTERVENING = "intervening"  # it failed: the verified fail-safe (braking) was published
    IDLE = "idle"  # the loop braked for another reason (stale input, controller error)


class StopReason(StrEnum):
    """Why the loop braked this period ("" when it did not)."""

    NONE = ""
    NO_MODEL = "no_model"
    STALE_MODEL = "stale_model"
    STALE_JOINT_STATE = "stale_joint_state"
    CONTROLLER_ERROR = "controller_error"
    SHIELD = "shield"


@dataclass(frozen=True)
class Task:
    """Goal poses (4×4, base frame) visited in turn, each by an LSPB line of ``duration`` s."""

    goals: tuple[FloatArray, ...]
    duration: float = 4.0
    cycle: bool = False
    tolerance_position: float = 0.005
    tolerance_orientation: float = 0.05


@dataclass(frozen=True)
class LoopStatus:
    """Everything the loop knows about one period (published as AvoidanceStatus)."""

    command: Command
    stop_reason: StopReason
    shield: ShieldState
    shield_clearance: float
    shield_interventions: int
    shield_check_s: float
    controller_errors: int
    fallbacks: int
    drops: tuple[tuple[str, int], ...]
    model_age: float
    position_error: float
    orientation_error: float
    goal_index: int
    goal_reached: bool
    shield_evasions: int = 0


@dataclass(frozen=True)
class LoopOutput:
    """The command to publish (rad, rad/s) and the status of its period."""

    q: FloatArray
    dq: FloatArray
    status: LoopStatus


@dataclass
class _Inputs:
    js: tuple[FloatArray, FloatArray, float] | None = None  # q, dq, stamp
    js_prev: tuple[FloatArray, float] | None = None
    model: HumanModel | None = None
    drops: Counter[str] = field(default_factory=Counter)


class AvoidanceLoop:
    """One guarded control period per :meth:`tick` (see the module docstring).

    Args:
        robot: the kinematic model (``hrc_kinematics.load_robot``).
        controller: any :class:`~hrc_avoidance.interface.Controller`.
        task: the goals.
        period: control period T (s).
        delay_samples: τ_d of the arm (periods between a command and its execution).
        limits: joint limits (default the robot's); must be finite.
        gates: gate bounds.
        shield: shield parameters (mode ``off`` disables it).
    """

    def __init__(
        self,
        robot: Any,
        controller: Controller,
        task: Task,
        *,
        period: float,
        delay_samples: int = 0,
        limits: JointLimits | None = None,
        gates: GateParams | None = None,
        shield: ShieldParams | None = None,
    ) -> None:
        self.robot, self.ctrl, self.task = robot, controller, task
        self.T, self.delay = float(period), int(delay_samples)
        self.limits = JointLimits.coerce(limits or robot.limits).require_finite("joint limits")
        self.gates = gates or GateParams()
        self.shield = Shield(robot, self.limits, self.T, self.delay, shield or ShieldParams())
        self.inputs = _Inputs()
        self.q_cmd: FloatArray | None = None
        self.v_cmd: FloatArray | None = None
        # the last sent_needed commands, oldest first (None: nothing sent yet); see _sent
        self._sent_rows: FloatArray | None = None
        self.reference: LinePoseReference | None = None
        self.epoch = 0.0  # caller time at which the reference time is 0
        self.goal_index, self.goal_reached = 0, False
        self.running = False  # the controller has been reset and steps
        self.resync = False  # the controller's memory differs from the published command
        self.controller_errors = 0
        self.shield_interventions = 0  # periods braked by the shield
        self.shield_evasions = 0  # periods with a verified evasive command instead
        self._fb_base, self._fb_last = 0, 0
        self.last_error = ""

    # ----------------------------------------------------------------- inputs

    def joint_state(self, q: FloatArray, dq: FloatArray, stamp: float, now: float) -> str | None:
        """Offer a joint reading; returns the drop reason, or None when accepted."""
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        if (
            q.shape != (self.robot.n,)
            or dq.shape != q.shape
            or not (np.isfinite(q).all() and np.isfinite(dq).all())
        ):
            return self.drop(DropReason.JOINT_INVALID)
        prev = self.inputs.js_prev
        self.inputs.js_prev = (q, stamp)  # the next jump check is against this reading
        why = check_joint_state(q, stamp, now, prev, self.limits.velocity, self.gates)
        if why is not None:
            return self.drop(why)
        self.inputs.js = (q, dq, stamp)
        if self.q_cmd is None:  # first state: commands start from where the arm is
            self.q_cmd, self.v_cmd = q.copy(), np.zeros_like(q)
            self._start_move(self.task.goals[0], now)
        return None

    def model_size(self, n_spheres: int, n_planes: int) -> str | None:
        """The count gate, before decoding a message; returns the drop reason or None."""
        why = check_model_size(n_spheres, n_planes, self.gates)
        return None if why is None else self.drop(why)

    def human_model(self, model: HumanModel, now: float) -> str | None:
        """Offer a decoded human model; returns the drop reason, or None when accepted."""
        why = check_model(model, now, self.gates)
        if why is not None:
            return self.drop(why)
        self.inputs.model = model
        return None

    def drop(self, reason: DropReason | str) -> str:
        """Count a dropped input (also for messages the caller could not decode)."""
        self.inputs.drops[str(reason)] += 1
        return str(reason)

    def set_goal(self, goal: FloatArray, now: float) -> None:
        """Replace the task's goals by ``goal`` (a new move from the last command)."""
        self.task = dataclasses.replace(self.task, goals=(np.asarray(goal, dtype=float),))
        self.goal_index = 0
        if self.q_cmd is not None:
            self._start_move(self.task.goals[0], now)

    # ----------------------------------------------------------------- the period

    def tick(self, now: float) -> LoopOutput | None:
        """One period at caller time ``now``; None before the first joint state."""
        if self.q_cmd is None or self.v_cmd is None:
            return None
        ins, g = self.inputs, self.gates
        model = ins.model
        age = now - model.stamp if model is not None else math.inf
        stop = StopReason.NONE
        if model is None:
            stop = StopReason.NO_MODEL
        elif not fresh(model.stamp, now, g.max_model_age, g.future_skew, ahead=self.T):
            stop = StopReason.STALE_MODEL
        elif ins.js is None or not fresh(ins.js[2], now, g.joint_state_timeout, g.future_skew):
            stop = StopReason.STALE_JOINT_STATE
        cmd: Command | None = None
        if stop == StopReason.NONE:
            cmd = self._control(now, model)  # type: ignore[arg-type]
            if cmd is None:
                stop = StopReason.CONTROLLER_ERROR
        shield_state, verdict = ShieldState.IDLE, None
        if cmd is not None:
            if self.shield.enabled:  # clamp, check and (failing) evade: one compiled call
                res = self.shield.decide(now, cmd.q, self.q_cmd, self.v_cmd, self._sent(), model)
                q, v, verdict = res.q, res.v, res.verdict
                shield_state = ShieldState.VERIFIED
                if res.evaded:
                    shield_state = ShieldState.EVADING
                    self.shield_evasions += 1
                    self.resync = True
                if not verdict.verified:
                    shield_state = ShieldState.INTERVENING
                    self.shield_interventions += 1
                    stop = StopReason.SHIELD
            else:
                q, v = clamp_command(cmd.q, self.q_cmd, self.v_cmd, self.limits, self.T)
                shield_state = ShieldState.OFF
        if stop != StopReason.NONE:
            q, v = brake_step(self.q_cmd, self.v_cmd, self.limits, self.T)
            mode = Mode.STOPPING if np.any(v != 0) else Mode.STOPPED
            base = cmd if cmd is not None else Command(q=q, dq=v, min_distance=float("nan"))
            cmd = dataclasses.replace(base, q=q, dq=v, mode=mode)
            self.epoch += self.T  # the reference pauses while the arm brakes
            if stop == StopReason.SHIELD:
                self.resync = True
            else:
                self.running = False
        assert cmd is not None
        self.q_cmd, self.v_cmd = q, v
        self._push_sent(q)
        return LoopOutput(q, v, self._status(now, cmd, stop, shield_state, verdict, age))

    # ----------------------------------------------------------------- helpers

    def _sent(self) -> FloatArray:
        """(sent_needed, n): the last commands sent, oldest first (padded with the oldest).

        Before the first command: the last command (the arm's first state) in every row.
        """
        if self._sent_rows is None:
            return np.tile(self.q_cmd, (self.shield.sent_needed, 1))
        return self._sent_rows

    def _push_sent(self, q: FloatArray) -> None:
        """Append a sent command to the rows of :meth:`_sent` (a shift register)."""
        rows = self._sent_rows
        if rows is None:
            self._sent_rows = np.tile(q, (self.shield.sent_needed, 1))
        else:
            rows[:-1] = rows[1:]
            rows[-1] = q

    def _start_move(self, goal: FloatArray, now: float) -> None:
        assert self.q_cmd is not None
        self.reference = LinePoseReference(self.robot.fk(self.q_cmd), goal, self.task.duration)
        self.epoch, self.goal_reached = now, False

    def _control(self, now: float, model: HumanModel) -> Command | None:
        """One controller step on fresh inputs (one time base: caller time − epoch)."""
        assert self.inputs.js is not None and self.reference is not None
        q, dq, _ = self.inputs.js
        t = now - self.epoch
        try:
            if not self.running:
                self._fb_base += self._fb_last
                self._fb_last = 0
                self.ctrl.reset(ArmState(q=q, dq=dq, t=t))
                self.running, self.resync = True, False
            elif self.resync:
                self._resync(t)
            seen = dataclasses.replace(model, stamp=model.stamp - self.epoch)
            t0 = time.perf_counter()
            cmd = self.ctrl.step(ArmState(q=q, dq=dq, t=t), seen, self.reference)
            solve = time.perf_counter() - t0
            if np.shape(cmd.q) != (self.robot.n,) or not np.isfinite(cmd.q).all():
                raise ValueError(f"non-finite or mis-shaped command q={cmd.q!r}")
        except Exception as exc:  # any controller failure: brake this period, keep running
            self.controller_errors += 1
            self.last_error = f"{type(exc).__name__}: {exc}"
            self.running = False
            return None
        self._fb_last = int(cmd.fallbacks)
        return dataclasses.replace(cmd, solve_time_s=cmd.solve_time_s or solve)

    def _resync(self, t: float) -> None:
        """After a shield intervention: the controller continues from the published command."""
        assert self.q_cmd is not None and self.v_cmd is not None
        sync = getattr(self.ctrl, "sync", None)
        if callable(sync):
            sync(self.q_cmd, self.v_cmd)
        else:
            self._fb_base += self._fb_last
            self._fb_last = 0
            self.ctrl.reset(ArmState(q=self.q_cmd, dq=np.zeros_like(self.q_cmd), t=t))
        self.resync = False

    def _status(
        self,
        now: float,
        cmd: Command,
        stop: StopReason,
        shield: ShieldState,
        verdict: ShieldVerdict | None,
        age: float,
    ) -> LoopStatus:
        ep, er = math.nan, math.nan
        js = self.inputs.js
        if js is not None and self.reference is not None:
            e = pose_error(self.reference.goal, self.robot.fk(js[0]))
            ep, er = float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))
            tk = self.task
            if (
                not self.goal_reached
                and ep < tk.tolerance_position
                and er < tk.tolerance_orientation
            ):
                self._next_goal(now)
        return LoopStatus(
            command=cmd,
            stop_reason=stop,
            shield=shield,
            shield_clearance=verdict.clearance if verdict is not None else math.nan,
            shield_interventions=self.shield_interventions,
            shield_evasions=self.shield_evasions,
            shield_check_s=verdict.check_time_s if verdict is not None else 0.0,
            controller_errors=self.controller_errors,
            fallbacks=self._fb_base + self._fb_last,
            drops=tuple(sorted(self.inputs.drops.items())),
            model_age=age,
            position_error=ep,
            orientation_error=er,
            goal_index=self.goal_index,
            goal_reached=self.goal_reached,
        )

    def _next_goal(self, now: float) -> None:
        n = len(self.task.goals)
        if self.goal_index + 1 < n or self.task.cycle:
            self.goal_index = (self.goal_index + 1) % n
            self._start_move(self.task.goals[self.goal_index], now)
        else:
            self.goal_reached = True


def task_from_poses(poses: Sequence[FloatArray], **kw: Any) -> Task:
    """A :class:`Task` from 4×4 goal poses."""
    return Task(goals=tuple(np.asarray(p, dtype=float) for p in poses), **kw)


def warm_up(
    robot: Any,
    controller: Controller,
    task: Task,
    *,
    period: float,
    delay_samples: int = 0,
    steps: int = 6,
) -> float:
    """Run a throwaway loop a few periods so every compiled kernel is built; returns seconds.

    A node calls this before it subscribes: on a fresh install the controller, limit and shield
    kernels otherwise compile inside the first control periods (irregular commands, a late first
    stop). The tracked shield and a moving sphere near the tool make every path run. The
    controller is reset by the real loop before its first step.
    """
    t0 = time.perf_counter()
    lim = JointLimits.coerce(robot.limits)
    mid = 0.5 * (lim.lower + lim.upper)
    q = mid + 0.3 * (lim.upper - mid)  # bent, inside the limits, away from the q = 0 singularity
    clamp_command(q, q, np.zeros_like(q), lim, period)  # the clamp alone (shield off)
    loop = AvoidanceLoop(robot, controller, task, period=period, delay_samples=delay_samples,
                         shield=ShieldParams(mode="tracked"))  # fmt: skip
    tool = robot.fk(q)[:3, 3]
    now = 1.0
    for k in range(steps):
        loop.joint_state(q, np.zeros_like(q), now, now)
        model = HumanModel(centers=[tool + np.array([0.25, 0.0, 0.0])], radii=[0.05],
                           velocities=[[-0.5, 0.0, 0.0]], stamp=now)  # fmt: skip
        loop.human_model(model, now)
        loop.tick(now)
        now += period if k else 0.0
    return time.perf_counter() - t0
