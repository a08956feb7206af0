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
    "PaddedController",
    "build_controller",
    "case_by_name",
    "run_case",
    "sweep",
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
        super().__init__(f"mismatch {field} = {value!r}: {reason}")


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
    )


def closest_capsule(result: RunResult) -> tuple[str, float]:
    """Name of the capsule nearest an obstacle at the closest sample, and that time (s)."""
    from hrc_kinematics.geometry import capsule_plane, capsule_sphere

    i = int(np.argmin(result.distance))
    st = result.robot.state(result.q[i])
    obs = result.scenario.obstacles_at(float(result.t[i]))
    seg = st.capsule_segments
    best = np.full(seg.shape[0], np.inf)
    if obs.n_spheres:
        d = capsule_sphere(seg[:, 0], seg[:, 1], st.capsule_radii, obs.centers, obs.radii)
        best = np.minimum(best, d.distance.reshape(seg.shape[0], -1).min(axis=1))
    for pl in obs.planes:
        best = np.minimum(best, capsule_plane(seg[:, 0], seg[:, 1], st.capsule_radii, pl).distance)
    names = [c.name for c in result.robot.capsules]
    return names[int(np.argmin(best))], float(result.t[i])


def _summary(results: Sequence[RunResult], between: Sequence[float]) -> dict[str, Any]:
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
        "collided_runs": int(np.sum(betw < 0.0)),
        "closest_link": link,
        "closest_time_s": t_min,
        "normalized_time": float(np.median(reached)) if len(reached) == len(nts) else None,
        "reached_runs": len(reached),
        "limit_violations": int(max(m.limit_violations for m in ms)),
        "fallbacks": int(max(m.fallbacks for m in ms)),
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
) -> list[dict[str, Any]]:
    """Every (controller, speed, case) cell: medians over ``seeds`` for random cases.

    Deterministic cases run once (seed 0). ``variants`` maps extra labels to factories
    ``(scenario, robot) -> controller`` (e.g. a fix prototype), run beside ``controllers``.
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
                    )
                    for s in used
                ]
                betw = [between_samples_min_distance(r, substeps) for r in res]
                row = {
                    "controller": label,
                    "speed_mm_s": float(v),
                    "case": case.name,
                    "seeds": list(used),
                    **_summary(res, betw),
                }
                rows.append(row)
    return rows


def build_controller(scenario: Scenario, name: str, robot: Any) -> Controller:
    """The registered controller ``name`` set up exactly as :func:`run_scenario` does."""
    params = dict(scenario.controllers.get(name, {}))
    params["joint_limits"] = arm_limits(robot, scenario)
    return make_controller(
        name, robot, params, period=scenario.period_s, delay_samples=scenario.delay_samples
    )


class PaddedController:
    """Fix prototype: grow every sphere by what the controller does not model, then delegate.

    Each sphere the wrapped controller sees gets the radius
    ``r + margin + arm_s·v_arm + obstacle_s·‖v̂_i‖``: ``v_arm`` is the fastest capsule
    end-point speed of the last command (the arm trails its commands by the unmodelled
    delay and servo lag, ≈ v_arm·(ΔT + τ_s)), ``‖v̂_i‖`` the sphere's estimated speed (the
    obstacle covers ‖v‖·ΔT more than predicted, plus the velocity error over the
    prediction). The same form as the ISO/TS 15066 separation distance
    ``v_h·(T_r + T_s) + v_r·T_r + C``. Metrics still use the true spheres.

    Attributes:
        name: ``<inner>+pad``; period: the inner controller's period.
        inner: the wrapped controller.
    """

    def __init__(
        self,
        inner: Controller,
        robot: Any,
        *,
        arm_s: float,
        obstacle_s: float,
        margin_m: float = 0.0,
    ) -> None:
        for f, v in (("arm_s", arm_s), ("obstacle_s", obstacle_s), ("margin_m", margin_m)):
            if not (math.isfinite(v) and v >= 0):
                raise InvalidMismatch(f, v, "must be finite and ≥ 0")
        self.inner = inner
        self.robot = robot
        self.name = f"{inner.name}+pad"
        self.period = inner.period
        self.arm_s, self.obstacle_s, self.margin_m = arm_s, obstacle_s, margin_m
        self._q_last: FloatArray = np.zeros(0)
        self._v_arm = 0.0

    def reset(self, state: ArmState) -> None:
        """Reset the inner controller; the arm is taken to be at rest."""
        self.inner.reset(state)
        self._q_last = np.array(state.q, dtype=float)
        self._v_arm = 0.0

    def step(self, state: ArmState, obstacles: HumanModel, reference: Reference) -> Command:
        """Pad the spheres, step the inner controller, remember the arm's command speed."""
        if obstacles.n_spheres:
            speed = np.linalg.norm(np.asarray(obstacles.velocities, dtype=float), axis=1)
            pad = self.margin_m + self.arm_s * self._v_arm + self.obstacle_s * speed
            obstacles = dataclasses.replace(obstacles, radii=obstacles.radii + pad)
        cmd = self.inner.step(state, obstacles, reference)
        a = self.robot.capsule_segments(self._q_last)
        b = self.robot.capsule_segments(cmd.q)
        self._v_arm = float(np.max(np.linalg.norm(b - a, axis=-1))) / self.period
        self._q_last = np.array(cmd.q, dtype=float)
        return cmd
