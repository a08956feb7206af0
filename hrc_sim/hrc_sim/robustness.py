"""Robustness of the controllers to what the nominal simulation makes perfect.

The nominal arm (:class:`~hrc_sim.arm.DelayedArm`) is an exact τ_d-sample delay line and
the scripted obstacles report their exact velocity, so a controller that integrates from
its last command and predicts the obstacles τ_d periods ahead predicts the arm and the
obstacle perfectly (CLIKFR gives identical runs at τ_d = 0 and 2). A real Elfin does not:
its servo lags, the true delay may be 2–3 samples, readings are noisy, and perception
estimates the obstacle velocity with 10–20 % error (p90) and ~0.04 m/s noise on a standing
person (hrc_perception README). A :class:`Mismatch` adds these, unknown to the controller
(it still assumes the scenario's τ_d and gets the velocities as estimated); the metrics are
taken on the actual joints and the true obstacles.

Findings (``hrc bench robustness``, elfin5_dynamic_headon, τ_d = 2 assumed, 5 seeds; mm are
between-sample min separations, worst seed; ``nmpc:ds`` is the NMPC with only its constant
20 mm margin, i.e. the NMPC before the speed-dependent pad):

- Before (``nmpc:ds``): the NMPC rode its 20 mm row with no budget for error and hit the
  wrist_tool capsule with a true delay of 3 from 1000 mm/s (−11), a 50 ms lag from 500 (−4;
  −18 at 1000), velocity error from 300 (−22) and everything combined from 300 (−42; −72 at
  2000). A bigger constant margin (0.08 m) still gave −30 at 1000 combined.
- Now the NMPC's rows keep the ISO/TS 15066-style separation of
  :mod:`hrc_avoidance.separation` (``d_s + t_u·‖v_arm‖ + (t_u + ε·t_i)·‖ĉ‖``, t_u = 0.1 s,
  ε = 0.2): ≥ 0 in every case and seed up to 2000 mm/s (combined: 30.7 at 100, 26.3 at
  300, 97.8 at 2000; delay+1 and velocity error up to 3000). Normalized time 1.20–1.31 at
  100–300 mm/s nominal (was 0.99), 0.99–1.06 from 1000; combined 1.02–1.51.
- 3000 mm/s under servo mismatch is out of reach for both controllers: the sphere reaches
  the wrist 0.33 s after the start while the arm accelerates from rest at its limit (NMPC
  lag −1.2, combined −26.4; CLIKFR −18.6 / −36.0; nominal NMPC 38.0, CLIKFR 14.1). For
  CLIKFR neither the same pad in its activation distance (``clikfr+pad`` then: the sphere rows
  are fully active from the first step anyway, the closing-speed widening is already
  0.5 s × 3 m/s) nor the Smith correction (``clikfr+smith``: the box solve is at the
  acceleration limit, so the evaluation point does not change the command) changes a
  millimetre there.
- Measured-state feedback (Smith predictor, :mod:`hrc_avoidance.smith`, variants
  ``*+smith``) cuts the NMPC's one-period prediction error 3–4× (combined, 300 mm/s:
  capsule-point error p90 62 → 15 mm) but the closed loop keeps less separation at
  100–500 mm/s combined (worst −16.9 at 300 vs +26.3 with the pad alone): the offset is
  τ_d + 1 samples old, and in the hard dodge near the sphere (where the lag error is an
  acceleration transient) it is wrong by up to 14 mrad. For CLIKFR it moves results by
  −14 … +28 mm (worst seeds) and lengthens the normalized time. Both are off by default; the
  variants stay in the bench.
- Why, at a collision (:func:`explain_closest`): delay and lag put the actual wrist 29 mm
  (0.81 m/s × 33 ms) and 38 mm (0.71 m/s × 50 ms) behind the command the controller assumes
  is in place, lost 1:1; velocity error makes an RTI plan that keeps exactly d_s from an
  under-predicted obstacle infeasible once the commands in flight and a_max are committed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from hrc_avoidance.controllers import make_controller
from hrc_avoidance.interface import ArmState, Command, Controller, Reference
from hrc_kinematics.obstacles import HumanModel
from numpy.typing import NDArray

from hrc_sim.arm import ArmLimits, DelayedArm, ServoMismatch
from hrc_sim.errors import SimError
from hrc_sim.runner import (
    OFFLINE_PARAMS,
    Observer,
    RunResult,
    arm_limits,
    between_samples_min_distance,
    run_scenario,
)
from hrc_sim.scenarios import Scenario

__all__ = [
    "CASES",
    "InvalidMismatch",
    "Mismatch",
    "build_controller",
    "case_by_name",
    "explain_closest",
    "run_case",
    "sweep",
    "variant",
    "velocity_error_observer",
]

FloatArray = NDArray[np.float64]
#: ``(scenario, robot) -> controller``: builds a fresh controller for one run.
VariantFactory = Callable[[Scenario, Any], Controller]


class InvalidMismatch(SimError, ValueError):  # noqa: N818 (style guide naming)
    """A mismatch case has an out-of-range field.

    Attributes:
        field: the offending field; value: its value.
    """

    def __init__(self, field: str, value: object, reason: str) -> None:
        self.field = field
        self.value = value
        self.reason = reason
        super().__init__(f"mismatch {field} = {value!r}: {reason}")

    def __reduce__(self) -> tuple[type, tuple[str, object, str]]:  # picklable across processes
        return type(self), (self.field, self.value, self.reason)


@dataclass(frozen=True)
class Mismatch:
    """One mismatch case: servo effects (arm) plus obstacle-velocity estimation error.

    Attributes:
        name: label in reports.
        extra_delay: true delay minus the τ_d the controller assumes (periods).
        lag_s: first-order servo time constant after the delay (s).
        joint_noise_rad: σ of white noise on the measured joint positions (rad).
        late_probability: chance a command arrives one period late (jitter).
        velocity_scale: the controller sees ``velocity_scale·v`` (1 − 0.2: a 20 %
            under-estimate, the unsafe sign: the obstacle is predicted short of where it
            will be).
        velocity_noise_m_s: σ per axis (m/s) of white noise added to every sphere velocity
            the controller sees, fresh each step. 0.04 m/s per axis gives a speed p90 of
            0.10 m/s on a still sphere, the measured p90 for a standing person.
    """

    name: str = "nominal"
    extra_delay: int = 0
    lag_s: float = 0.0
    joint_noise_rad: float = 0.0
    late_probability: float = 0.0
    velocity_scale: float = 1.0
    velocity_noise_m_s: float = 0.0

    def __post_init__(self) -> None:
        if not self.name:
            raise InvalidMismatch("name", self.name, "must be a non-empty string")
        for f in ("lag_s", "joint_noise_rad", "velocity_noise_m_s", "velocity_scale"):
            v = getattr(self, f)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise InvalidMismatch(f, v, "must be a finite number")
            if v < 0:
                raise InvalidMismatch(f, v, "must be ≥ 0")
        if not 0.0 <= self.late_probability < 1.0:
            raise InvalidMismatch("late_probability", self.late_probability, "must be in [0, 1)")
        if isinstance(self.extra_delay, bool) or not isinstance(self.extra_delay, int):
            raise InvalidMismatch("extra_delay", self.extra_delay, "must be a whole number")
        if self.extra_delay < 0:
            raise InvalidMismatch("extra_delay", self.extra_delay, "must be ≥ 0")

    @property
    def random(self) -> bool:
        """True when the case draws random numbers (its runs depend on the seed)."""
        return self.joint_noise_rad > 0 or self.late_probability > 0 or self.velocity_noise_m_s > 0

    def servo(self, seed: int = 0) -> ServoMismatch:
        """The arm-side part as a :class:`~hrc_sim.arm.ServoMismatch`."""
        return ServoMismatch(
            extra_delay=self.extra_delay,
            lag_s=self.lag_s,
            noise_rad=self.joint_noise_rad,
            late_probability=self.late_probability,
            seed=seed,
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping of the fields."""
        return dataclasses.asdict(self)


#: The mismatch cases of ``hrc bench robustness`` (the controllers assume the scenario's τ_d).
CASES: tuple[Mismatch, ...] = (
    Mismatch("nominal"),
    Mismatch("delay+1", extra_delay=1),
    Mismatch("lag50ms", lag_s=0.05),
    Mismatch("velerr", velocity_scale=0.8, velocity_noise_m_s=0.04),
    Mismatch(
        "combined",
        extra_delay=1,
        lag_s=0.05,
        joint_noise_rad=1e-4,
        velocity_scale=0.8,
        velocity_noise_m_s=0.04,
    ),
)


def case_by_name(name: str) -> Mismatch:
    """The shipped case called ``name``."""
    for c in CASES:
        if c.name == name:
            return c
    raise InvalidMismatch("name", name, f"no such case; known: {[c.name for c in CASES]}")


def velocity_error_observer(
    scale: float, noise_m_s: float, rng: np.random.Generator
) -> Callable[[HumanModel, int], HumanModel]:
    """Obstacles as an estimator reports them: velocity ``scale·v + N(0, noise²)`` per axis.

    Centres, radii, planes and stamps stay true; only the velocities the controller uses
    for its prediction (and its ċ term) are wrong.
    """

    def observe(obs: HumanModel, _k: int) -> HumanModel:
        if obs.n_spheres == 0:
            return obs
        v = np.asarray(obs.velocities, dtype=float) * scale
        if noise_m_s > 0:
            v = v + rng.normal(0.0, noise_m_s, v.shape)
        return dataclasses.replace(obs, velocities=v)

    return observe


def run_case(
    scenario: Scenario,
    controller: str | Controller,
    case: Mismatch,
    *,
    seed: int = 0,
    robot: Any = None,
    max_time_s: float | None = None,
    observe: Observer | None = None,
    shield: str = "off",
) -> RunResult:
    """One closed-loop run of ``scenario`` with ``case`` applied (reproducible by ``seed``).

    ``observe`` (optional) is applied to what the controller sees after the velocity error
    (e.g. to test a perception model).
    """
    seeds = np.random.SeedSequence(seed).spawn(2)
    servo = case.servo(int(seeds[0].generate_state(1)[0]))

    def make_arm(q0: FloatArray, limits: ArmLimits, period: float, delay: int) -> DelayedArm:
        return DelayedArm(q0, limits, period=period, delay=delay, mismatch=servo)

    chain: list[Observer] = []
    if case.velocity_scale != 1.0 or case.velocity_noise_m_s > 0:
        rng = np.random.default_rng(seeds[1])
        chain.append(velocity_error_observer(case.velocity_scale, case.velocity_noise_m_s, rng))
    if observe is not None:
        chain.append(observe)

    def seen(obs: HumanModel, k: int) -> HumanModel:
        for f in chain:
            obs = f(obs, k)
        return obs

    return run_scenario(
        scenario,
        controller,
        max_time_s=max_time_s,
        robot=robot,
        arm_factory=make_arm,
        observe=seen if chain else None,
        shield=shield,
    )


def closest_capsule(result: RunResult) -> tuple[str, float]:
    """Name of the capsule nearest an obstacle at the closest sample, and that time (s)."""
    from hrc_kinematics.separation import separation

    i = int(np.argmin(result.distance))
    obs = result.scenario.obstacles_at(float(result.t[i]))
    sep = separation(result.robot.state(result.q[i]), obs)
    return result.robot.capsules[max(sep.capsule, 0)].name, float(result.t[i])


def _summary(
    results: Sequence[RunResult], between: Sequence[float], seeds: Sequence[int]
) -> dict[str, Any]:
    """Median (and worst) over seeds of one (controller, speed, case) cell."""
    ms = [r.metrics for r in results]
    sampled = np.array([m.min_distance_m for m in ms])
    betw = np.array(between)
    nts = [m.normalized_time for m in ms]
    reached = [x for x in nts if x is not None]
    worst = int(np.argmin(betw))
    link, t_min = closest_capsule(results[worst])
    return {
        "runs": len(ms),
        "min_distance_mm": float(np.median(sampled) * 1e3),
        "min_distance_between_samples_mm": float(np.median(betw) * 1e3),
        "worst_min_distance_between_samples_mm": float(betw[worst] * 1e3),
        "worst_seed": int(seeds[worst]),
        "collided_runs": int(np.sum(betw < 0.0)),
        "closest_link": link,
        "closest_time_s": t_min,
        "normalized_time": float(np.median(reached)) if len(reached) == len(nts) else None,
        "reached_runs": len(reached),
        "limit_violations": int(max(m.limit_violations for m in ms)),
        "fallbacks": int(max(m.fallbacks for m in ms)),
        "contact_while_moving_runs": int(sum(m.contact_while_moving > 0 for m in ms)),
        "contact_speed_m_s": float(max(m.contact_speed_m_s for m in ms)),
        "shield_interventions": int(max(m.shield_interventions for m in ms)),
        "time_stopped_s": float(np.median([m.time_stopped_s for m in ms])),
        "step_time_p50_s": float(np.median([m.step_time_p50_s for m in ms])),
        "step_time_p99_s": float(np.median([m.step_time_p99_s for m in ms])),
    }


def sweep(
    scenario: Scenario,
    controllers: Iterable[str],
    speeds_mm_s: Iterable[float],
    cases: Iterable[Mismatch] = CASES,
    *,
    seeds: Sequence[int] = (0, 1, 2, 3, 4),
    robot: Any = None,
    max_time_s: float | None = None,
    substeps: int = 10,
    progress: Callable[[str], None] | None = None,
    variants: dict[str, VariantFactory] | None = None,
    shield: str = "off",
) -> list[dict[str, Any]]:
    """Every (controller, speed, case) cell: medians over ``seeds`` for random cases.

    Deterministic cases run once (seed 0). ``variants`` maps extra labels to factories
    ``(scenario, robot) -> controller`` (e.g. :func:`variant` with other parameters), run
    beside ``controllers``.
    """
    from hrc_kinematics import load_robot

    robot = robot if robot is not None else load_robot(scenario.robot)
    runs: list[tuple[str, str | VariantFactory]] = [(c, c) for c in controllers]
    runs += list((variants or {}).items())
    rows = []
    for v in speeds_mm_s:
        scn = scenario.with_overrides(speed_mm_s=float(v))
        for case in cases:
            for label, ctrl in runs:
                if progress is not None:
                    progress(f"{label} v={v:g} {case.name}")
                used = tuple(seeds) if case.random else (0,)
                res = [
                    run_case(
                        scn,
                        ctrl if isinstance(ctrl, str) else ctrl(scn, robot),
                        case,
                        seed=s,
                        robot=robot,
                        max_time_s=max_time_s,
                        shield=shield,
                    )
                    for s in used
                ]
                betw = [between_samples_min_distance(r, substeps) for r in res]
                row = {
                    "controller": label,
                    "speed_mm_s": float(v),
                    "case": case.name,
                    "shield": shield,
                    "seeds": list(used),
                    **_summary(res, betw, used),
                }
                rows.append(row)
    return rows


def variant(name: str, overrides: dict[str, Any]) -> VariantFactory:
    """A ``sweep`` variant: controller ``name`` with ``overrides`` over the scenario's params."""

    def factory(scenario: Scenario, robot: Any) -> Controller:
        return build_controller(scenario, name, robot, overrides)

    return factory


def build_controller(
    scenario: Scenario,
    name: str,
    robot: Any,
    overrides: dict[str, Any] | None = None,
) -> Controller:
    """The registered controller ``name`` set up exactly as :func:`run_scenario` does.

    ``overrides`` are parameters applied over the scenario's (e.g. a variant of the bench:
    ``{"measured_feedback": True}``).
    """
    params = {
        **OFFLINE_PARAMS.get(name, {}),
        **scenario.controllers.get(name, {}),
        **(overrides or {}),
    }
    params["joint_limits"] = arm_limits(robot, scenario)
    return make_controller(
        name, robot, params, period=scenario.period_s, delay_samples=scenario.delay_samples
    )


class _Recording:
    """A controller that also keeps each command and the obstacles it was given."""

    def __init__(self, inner: Controller) -> None:
        self.inner, self.name, self.period = inner, inner.name, inner.period
        self.commands: list[FloatArray] = []
        self.seen: list[HumanModel] = []

    def reset(self, state: ArmState) -> None:
        self.inner.reset(state)

    def step(self, state: ArmState, obstacles: HumanModel, reference: Reference) -> Command:
        cmd = self.inner.step(state, obstacles, reference)
        self.commands.append(np.array(cmd.q, dtype=float))
        self.seen.append(obstacles)
        return cmd


def explain_closest(
    scenario: Scenario,
    controller: str | Controller,
    case: Mismatch,
    *,
    seed: int = 0,
    robot: Any = None,
) -> dict[str, Any]:
    """Where the separation went at the closest sample: the arm's or the obstacle's error.

    At the closest sample k the controller expected the arm at the command it issued at
    step ``k − 1 − τ_d`` (3.20) and the sphere at its constant-velocity prediction from
    what it saw then. ``planned`` is the surface distance between those two;
    ``lost_to_arm`` = distance(expected arm, true sphere) − actual distance (servo lag,
    extra delay); ``lost_to_obstacle`` = planned − distance(expected arm, true sphere)
    (velocity error). Distances in mm; ``arm_error_mm`` is the largest capsule end-point
    offset between the expected and the actual arm.
    """
    from hrc_kinematics.separation import separation

    from hrc_kinematics import load_robot

    robot = robot if robot is not None else load_robot(scenario.robot)
    inner = (
        build_controller(scenario, controller, robot)
        if isinstance(controller, str)
        else controller
    )
    rec = _Recording(inner)
    res = run_case(scenario, rec, case, seed=seed, robot=robot)
    k = int(np.argmin(res.distance))
    j = k - 1 - scenario.delay_samples
    if j < 0 or not scenario.spheres:
        raise InvalidMismatch("scenario", scenario.name, "closest sample before the first command")
    t = float(res.t[k])
    true = scenario.obstacles_at(t)
    seen = rec.seen[j]
    predicted = seen.centers + seen.velocities * (t - seen.stamp)

    def dist(q: FloatArray, centers: FloatArray) -> float:
        spheres = HumanModel(centers=centers, radii=true.radii)
        return separation(robot.state(q), spheres).distance

    expected_q = rec.commands[j]
    actual = float(res.distance[k])
    planned = dist(expected_q, predicted)
    arm_true = dist(expected_q, true.centers)
    seg_e = robot.capsule_segments(expected_q)
    seg_a = robot.capsule_segments(res.q[k])
    link, _ = closest_capsule(res)
    return {
        "controller": res.metrics.controller,
        "case": case.name,
        "speed_mm_s": scenario.speed_mm_s,
        "seed": seed,
        "time_s": t,
        "closest_link": link,
        "actual_mm": actual * 1e3,
        "planned_mm": planned * 1e3,
        "lost_to_arm_mm": (arm_true - actual) * 1e3,
        "lost_to_obstacle_mm": (planned - arm_true) * 1e3,
        "arm_error_mm": float(np.max(np.linalg.norm(seg_e - seg_a, axis=-1))) * 1e3,
        "obstacle_error_mm": float(np.max(np.linalg.norm(predicted - true.centers, axis=1))) * 1e3,
    }
