"""Closed-loop offline run: controller + delayed arm + scripted obstacles (thesis 5.2).

``run_scenario`` builds the robot, the start configuration, the LSPB reference, the arm and
the controller from a :class:`~hrc_sim.scenarios.Scenario` and steps them at the scenario
period until the goal is reached or ``max_time_s`` runs out. The controller is any
:class:`~hrc_avoidance.interface.Controller` from :func:`hrc_avoidance.controllers.make_controller`
(or passed in), called only through ``reset`` and ``step``.

For robustness studies (:mod:`hrc_sim.robustness`) a run can take an ``arm_factory`` (e.g. a
:class:`~hrc_sim.arm.DelayedArm` with a :class:`~hrc_sim.arm.ServoMismatch`) and an
``observe`` function giving the obstacles the controller *sees* (e.g. with velocity
estimation error); the metrics always use the actual joints and the true obstacles — or,
with a ``truth`` function, the true body the obstacles stand for (:mod:`hrc_sim.perceived`:
the perceived person scored against its capsules).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from hrc_avoidance.controllers import make_controller
from hrc_avoidance.gates import GateParams
from hrc_avoidance.interface import Controller, Mode
from hrc_avoidance.loop import AvoidanceLoop, Task
from hrc_avoidance.shield import ShieldParams
from hrc_kinematics.limits import JointLimits
from hrc_kinematics.obstacles import HumanModel
from hrc_kinematics.separation import separation
from hrc_kinematics.trajectory import pose_error
from numpy.typing import NDArray

from hrc_kinematics import KinematicsError, load_robot
from hrc_sim.arm import DelayedArm
from hrc_sim.errors import InvalidScenario
from hrc_sim.metrics import RunMetrics, count_limit_violations, goal_reached
from hrc_sim.scenarios import Scenario

__all__ = [
    "CONTROLLER_ORDER",
    "RunResult",
    "arm_limits",
    "bench_plan",
    "between_samples_min_distance",
    "contacts_while_moving",
    "run_scenario",
    "start_configuration",
    "sweep_points",
]

FloatArray = NDArray[np.float64]

#: Offline defaults per controller, under the scenario's own parameters (NMPC owner's edit):
#: the NMPC times its solve budget on this thread's CPU clock, so that other processes
#: loading the machine do not turn a run's solves into fallbacks (the ROS node keeps the
#: wall clock, the NMPC's default).
OFFLINE_PARAMS: dict[str, dict[str, Any]] = {"nmpc": {"budget_clock": "thread"}}
#: Gates offline: scenario obstacles are ground truth (up to the speeds of the sweeps; a
#: scripted sphere keeps going after it has passed, so no workspace bound).
OFFLINE_GATES = GateParams(max_sphere_speed=10.0, workspace_radius=1e9)

#: ``(q0, limits, period, delay) -> arm``: builds the simulated arm of a run.
ArmFactory = Callable[[FloatArray, JointLimits, float, int], DelayedArm]
#: ``(true obstacles, step index) -> obstacles the controller sees``.
Observer = Callable[[HumanModel, int], HumanModel]
#: ``(robot.state(q), time) -> signed separation (m)`` from the true body (default: the
#: scenario's obstacles).
TruthDistance = Callable[[Any, float], float]


@dataclass(frozen=True)
class RunResult:
    """Metrics plus the recorded traces of one run (for plots).

    Attributes:
        metrics: the run's numbers.
        t: (N,) sample times (s); q, dq, ddq: (N, n) actual joint traces.
        distance: (N,) closest surface distance (m) at each sample.
        mode: (N,) controller mode per step (``Mode`` values; first sample "start").
        step_time_s: (N−1,) controller compute time per step.
        limits: the arm's limits; centers: (N, k, 3) sphere centres per sample.
        q_cmd: (N, n) the last command applied by the arm at each sample (``trace=True``).
    """

    metrics: RunMetrics
    t: FloatArray
    q: FloatArray
    dq: FloatArray
    ddq: FloatArray
    distance: FloatArray
    mode: tuple[str, ...]
    step_time_s: FloatArray
    limits: JointLimits
    centers: FloatArray
    scenario: Scenario
    robot: Any
    q_cmd: FloatArray | None = None
    truth: TruthDistance | None = None
    drops: tuple[tuple[str, int], ...] = ()


def arm_limits(robot: Any, scenario: Scenario) -> JointLimits:
    """The robot's limits with the scenario's overrides (scalars broadcast to every joint)."""
    try:
        return JointLimits.from_robot(robot).with_overrides(**scenario.limits)
    except ValueError as exc:
        raise InvalidScenario(scenario.source, "limits", str(exc)) from None


def start_configuration(robot: Any, scenario: Scenario, limits: JointLimits) -> FloatArray:
    """``task.start.q`` or the IK solution of the start pose nearest the seed."""
    if scenario.start_q is not None:
        q0 = np.asarray(scenario.start_q, dtype=float)
        if q0.size != robot.n:
            raise InvalidScenario(scenario.source, "task.start.q", f"needs {robot.n} angles")
    else:
        if scenario.ik_seed is not None and np.size(scenario.ik_seed) != robot.n:
            raise InvalidScenario(scenario.source, "task.ik_seed",
                                  f"needs {robot.n} angles for {robot.name}, "
                                  f"got {np.size(scenario.ik_seed)}")  # fmt: skip
        res = robot.ik(scenario.start_pose, q_seed=scenario.ik_seed)
        if not res.success or res.q is None:
            raise InvalidScenario(
                scenario.source, "task.start", f"start pose has no IK solution: {res.message}"
            )
        q0 = np.asarray(res.q, dtype=float)
    if np.any(q0 < limits.lower) or np.any(q0 > limits.upper):
        raise InvalidScenario(
            scenario.source, "task.start", f"start configuration {q0} is outside the joint limits"
        )
    return q0


def run_scenario(
    scenario: Scenario,
    controller: str | Controller = "clikfr",
    *,
    max_time_s: float | None = None,
    robot: Any = None,
    arm_factory: ArmFactory | None = None,
    observe: Observer | None = None,
    shield: str | ShieldParams = "off",
    trace: bool = False,
    truth: TruthDistance | None = None,
) -> RunResult:
    """Run one scenario closed-loop through the avoidance loop and measure it (thesis 5.2).

    Each period the arm's measured state and the obstacles the controller sees enter the
    same :class:`~hrc_avoidance.loop.AvoidanceLoop` as in the ROS node (gates, freshness,
    controller, final clamp, shield); its command goes to the arm.

    Args:
        scenario: the scenario.
        controller: a registered controller name or a controller object.
        max_time_s: time-out override (s).
        robot: the robot model (default: load ``scenario.robot``).
        arm_factory: builds the arm from ``(q0, limits, period, delay)``; default the
            nominal :class:`~hrc_sim.arm.DelayedArm` (thesis 3.20–3.23).
        observe: maps the true obstacles (and the step index) to what the controller gets;
            default: the truth.
        shield: ``off`` | ``tracked`` | ``worst_case`` or full :class:`ShieldParams`.
        trace: also keep the commands (``RunResult.q_cmd``) for ``--trace``.
        truth: separation from the true body, for every metric (default: the scenario's
            obstacles).
    """
    if robot is None:
        try:
            robot = load_robot(scenario.robot)
        except KinematicsError as exc:
            raise InvalidScenario(scenario.source, "robot", str(exc)) from None
    limits = arm_limits(robot, scenario)
    q0 = start_configuration(robot, scenario, limits)
    goal_ik = robot.ik(scenario.goal_pose, q_seed=q0)
    if not goal_ik.success:  # e.g. 5 m away: the run could only time out
        raise InvalidScenario(scenario.source, "task.goal",
                              f"goal pose has no IK solution (out of reach?): {goal_ik.message}")  # fmt: skip
    T, delay = scenario.period_s, scenario.delay_samples
    if isinstance(controller, str):
        name = controller
        params = {**OFFLINE_PARAMS.get(name, {}), **scenario.controllers.get(name, {})}
        params["joint_limits"] = limits
        ctrl = make_controller(name, robot, params, period=T, delay_samples=delay)
    else:
        ctrl, name = controller, getattr(controller, "name", type(controller).__name__)
    if arm_factory is None:
        arm = DelayedArm(q0, limits, period=T, delay=delay)
    else:
        arm = arm_factory(q0, limits, T, delay)
    sp = shield if isinstance(shield, ShieldParams) else ShieldParams(mode=shield)
    task = Task(
        goals=(scenario.goal_pose,),
        duration=scenario.duration_s,
        tolerance_position=scenario.tolerance_position_m,
        tolerance_orientation=scenario.tolerance_orientation_rad,
    )
    loop = AvoidanceLoop(robot, ctrl, task, period=T, delay_samples=delay, limits=limits,
                         gates=OFFLINE_GATES, shield=sp)  # fmt: skip
    state = arm.state  # measured (what the controller gets)
    actual = arm.actual_state  # what the metrics use (equal unless readings are noisy)

    t_max = scenario.max_time_s if max_time_s is None else max_time_s
    n_steps = int(np.ceil(t_max / T - 1e-9))
    goal = scenario.goal_pose
    ts, qs, dqs, ddqs, dist, modes, centers, q_cmds = [], [], [], [], [], [], [], []
    step_times = np.empty(n_steps)
    shield_times: list[float] = []
    stopped_s = 0.0

    def record(mode: str) -> None:
        st = robot.state(actual.q)
        obs = scenario.obstacles_at(actual.t)
        ts.append(actual.t)
        qs.append(actual.q)
        dqs.append(actual.dq)
        ddqs.append(arm.ddq)
        dist.append(separation(st, obs).distance if truth is None else truth(st, actual.t))
        modes.append(mode)
        centers.append(obs.centers.copy())
        q_cmds.append(arm.last_command)

    record("start")
    reached_at: float | None = None
    status = None
    clock = time.perf_counter
    k = 0
    for k in range(n_steps):
        now = state.t
        obs = scenario.obstacles_at(now)
        if observe is not None:
            obs = observe(obs, k)
        loop.joint_state(state.q, state.dq, now, now)
        loop.human_model(obs, now)
        t0 = clock()
        out = loop.tick(now)
        step_times[k] = clock() - t0
        assert out is not None  # the loop has had a joint state
        status = out.status
        if status.shield_check_s:
            shield_times.append(status.shield_check_s)
        if status.command.mode == Mode.STOPPED:
            stopped_s += T
        state = arm.step(out.q)
        actual = arm.actual_state
        cmode = status.command.mode
        record(str(cmode.value if isinstance(cmode, Mode) else cmode))
        e = pose_error(goal, robot.fk(actual.q))
        if goal_reached(
            float(np.linalg.norm(e[:3])),
            float(np.linalg.norm(e[3:])),
            scenario.tolerance_position_m,
            scenario.tolerance_orientation_rad,
        ):
            reached_at = actual.t
            break
    step_times = step_times[: k + 1]
    q_arr, dq_arr, ddq_arr = np.array(qs), np.array(dqs), np.array(ddqs)
    d_arr = np.array(dist)
    e = pose_error(goal, robot.fk(actual.q))
    i_min = int(np.argmin(d_arr)) if d_arr.size else 0
    mode_arr = modes[1:]
    contacts = contacts_while_moving(robot, scenario, np.array(ts), q_arr, truth=truth)
    metrics = RunMetrics(
        scenario=scenario.name,
        robot=scenario.robot,
        controller=name,
        speed_mm_s=scenario.speed_mm_s,
        delay_samples=delay,
        reached=reached_at is not None,
        normalized_time=None if reached_at is None else reached_at / scenario.duration_s,
        min_distance_m=float(d_arr[i_min]),
        compute_time_s=float(step_times.sum()),
        step_time_p50_s=float(np.median(step_times)),
        step_time_p99_s=float(np.percentile(step_times, 99)),
        position_error_m=float(np.linalg.norm(e[:3])),
        orientation_error_rad=float(np.linalg.norm(e[3:])),
        limit_violations=count_limit_violations(q_arr, dq_arr, ddq_arr, limits),
        reference=scenario.reference_for(scenario.speed_mm_s, delay),
        duration_s=scenario.duration_s,
        simulated_time_s=float(actual.t),
        steps=len(step_times),
        clamp_events=arm.clamp_events,
        position_only_fraction=float(np.mean([m == Mode.POSITION_ONLY.value for m in mode_arr]))
        if mode_arr
        else 0.0,
        min_distance_time_s=float(ts[i_min]),
        fallbacks=status.fallbacks if status is not None else 0,
        controller_errors=status.controller_errors if status is not None else 0,
        shield=str(sp.mode),
        shield_interventions=status.shield_interventions if status is not None else 0,
        shield_check_p99_s=float(np.percentile(shield_times, 99)) if shield_times else 0.0,
        time_stopped_s=stopped_s,
        contact_while_moving=len(contacts),
        contact_speed_m_s=max((c[1] for c in contacts), default=0.0),
    )
    return RunResult(
        metrics=metrics,
        t=np.array(ts),
        q=q_arr,
        dq=dq_arr,
        ddq=ddq_arr,
        distance=d_arr,
        mode=tuple(modes),
        step_time_s=step_times,
        limits=limits,
        centers=np.array(centers),
        scenario=scenario,
        robot=robot,
        q_cmd=np.array(q_cmds) if trace else None,
        truth=truth,
        drops=status.drops if status is not None else (),
    )


def contacts_while_moving(
    robot: Any,
    scenario: Scenario,
    t: FloatArray,
    q: FloatArray,
    *,
    substeps: int = 10,
    speed_threshold: float = 1e-3,
    truth: TruthDistance | None = None,
) -> list[tuple[float, float]]:
    """(time, arm speed) of every contact with the true obstacles while the arm moves.

    Contact = separation < 0, checked at ``substeps`` points per control interval (joints
    and spheres linear in between, as the arm and the scripted obstacles move). Moving =
    some point of the capsules faster than ``speed_threshold`` (m/s; 1 mm/s), measured as the
    largest capsule end-point displacement over the interval divided by its length.
    ``truth``: separation from the true body instead of the scenario's obstacles.
    """
    out = []
    fr = np.linspace(0.0, 1.0, substeps + 1)
    for k in range(len(t) - 1):
        dt = float(t[k + 1] - t[k])
        if dt <= 0:
            continue
        seg0 = robot.capsule_segments(q[k])
        seg1 = robot.capsule_segments(q[k + 1])
        speed = float(np.max(np.linalg.norm(seg1 - seg0, axis=-1))) / dt
        if speed <= speed_threshold:
            continue
        for s in fr[1:]:
            ts = (1 - s) * t[k] + s * t[k + 1]
            st = robot.state((1 - s) * q[k] + s * q[k + 1])
            d = (
                separation(st, scenario.obstacles_at(float(ts))).distance
                if truth is None
                else truth(st, float(ts))
            )
            if d < 0.0:
                out.append((float(ts), speed))
                break
    return out


def sweep_points(scenario: Scenario) -> list[tuple[float | None, int]]:
    """(speed_mm_s, delay_samples) rows of a scenario: its ``sweep`` or its own values."""
    speeds = scenario.sweep.get("speed_mm_s") or (scenario.speed_mm_s,)
    delays = scenario.sweep.get("delay_samples") or (scenario.delay_samples,)
    return [(v, d) for d in delays for v in speeds]


def between_samples_min_distance(result: RunResult, substeps: int = 10) -> float:
    """Min separation (m) also between the control samples (joints and spheres interpolated).

    ``RunMetrics.min_distance_m`` is taken at the samples only; at 1–3 m/s a sphere moves
    33–100 mm per sample and could pass through a capsule unseen. The actual joints move
    linearly between samples at the commanded velocity (position commands, 3.20), and the
    scripted spheres move linearly, so ``substeps`` points per sample are enough. Against
    ``result.truth`` when the run was scored against a true body.
    """
    sc, robot = result.scenario, result.robot
    best = float(np.min(result.distance))
    for t, q in path_points(result.t, result.q, substeps, samples=False):
        st = robot.state(q)
        d = separation(st, sc.obstacles_at(t)).distance if result.truth is None else None
        best = min(best, d if d is not None else result.truth(st, float(t)))
    return best


def path_points(
    t: FloatArray, q: FloatArray, substeps: int = 10, *, samples: bool = True
) -> Iterator[tuple[float, FloatArray]]:
    """(time, joints) along a run in time order: ``substeps`` − 1 points between samples.

    The rule of :func:`between_samples_min_distance`: joints (and the scripted spheres, at
    that time) move linearly between samples. ``samples``: also yield every sample itself.
    """
    fractions = np.linspace(0.0, 1.0, substeps + 1)[:-1]
    if not samples:
        fractions = fractions[1:]
    for k in range(len(t) - 1):
        for s in fractions:
            yield float((1 - s) * t[k] + s * t[k + 1]), (1 - s) * q[k] + s * q[k + 1]
    if samples and len(t):
        yield float(t[-1]), q[-1]


#: Order of controllers in ``hrc bench thesis`` (baseline, thesis, ours, NMPC).
CONTROLLER_ORDER = ("none", "clikfr_thesis", "clikfr", "nmpc")


def bench_plan(
    names: list[str], controllers: dict[str, tuple[str, ...]] | None = None
) -> list[tuple[Scenario, str]]:
    """Every (scenario at one sweep point, controller) run of ``hrc bench thesis``.

    ``controllers`` maps a scenario name to its controllers; by default each scenario runs
    the controllers its file names under ``controller:`` (in :data:`CONTROLLER_ORDER`),
    or ``clikfr_thesis`` and ``clikfr`` when it names none.
    """
    from hrc_sim.scenarios import load_scenario

    rank = {c: i for i, c in enumerate(CONTROLLER_ORDER)}
    plan = []
    for name in names:
        scn = load_scenario(name)
        named = tuple(sorted(scn.controllers, key=lambda c: (rank.get(c, len(rank)), c)))
        ctrls = (controllers or {}).get(name) or named or ("clikfr_thesis", "clikfr")
        for speed, delay in sweep_points(scn):
            variant = scn.with_overrides(speed_mm_s=speed, delay_samples=delay)
            plan.extend((variant, c) for c in ctrls)
    return plan
