"""Parameters of the NMPC controller, validated once at construction."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hrc_avoidance._params import known_kwargs
from hrc_avoidance.nmpc.errors import InvalidNmpcParameter

__all__ = ["THESIS_PERIOD_S", "NmpcParams"]

THESIS_PERIOD_S = 1.0 / 30.0  # T_s = 33.3 ms, the D415 frame rate (thesis 5.5.1)
QP_SOLVERS = ("daqp", "qpoases")
FALLBACKS = ("clikfr", "brake")
BUDGET_CLOCKS = ("wall", "thread")
SPHERE_ROWS = ("distance", "squared")


@dataclass(frozen=True)
class NmpcParams:
    """Tuning of :class:`~hrc_avoidance.nmpc.controller.NmpcController`.

    Attributes:
        horizon: N_p, number of future joint commands optimized (thesis: 9 Elfin, 4 planar).
        coarse_steps: steps added after the horizon's N_p, each ``coarse_factor`` periods
            long (a non-uniform horizon: prediction long in time, not in steps). The plan
            is linear between their knots; the velocity and acceleration rows use each
            step's length; at these knots a sphere moving away from the arm keeps d_s
            only (no speed pad).
            0 = the thesis's uniform horizon. 4 (× 3T: 0.7 s) with the distance rows:
            random crossings 95.0 → 97.3 % (seeds 41–43), 95.0 → 96.7 % (never used),
            94.2 → 97.0 % (six more), solve p50 1.4 → 3.0 ms (nmpc/README.md).
        coarse_factor: periods per coarse step (int ≥ 1).
        delay_steps: τ_d, samples between sending a position command and the arm reaching it
            (thesis 3.20: ``θ_a(t+1) = θ_c(t+1−τ_d)``).
        period_s: control period T_s (s).
        pose_weights: diagonal of Q on the pose error, in the order of the robot's task-space
            rows (``x y z rx ry rz`` for the Elfin; ``x y rz`` for the planar arm); error in
            m and rad. ``None`` = thesis values (1,1,1,50,50,50) / (1,1,100).
        accel_weight: weight on joint acceleration ``‖q̈‖²`` ((rad/s²)⁻²), smoothing.
        velocity_weight: weight on joint velocity ``‖q̇‖²`` ((rad/s)⁻²), regularization.
        sphere_margin_m: d_s, the constant part of the capsule–sphere separation (m).
        pad_time_s: t_u of the speed-dependent separation (``hrc_avoidance.separation``,
            ISO/TS 15066's protective distance as model): at horizon step i the rows keep
            ``d_s + t_u·‖v_arm‖ + (t_u + ε·t_i)·‖ĉ‖`` between the surfaces, ``‖v_arm‖`` the
            speed of the capsule's critical point in the previous plan, ``‖ĉ‖`` the
            estimated sphere speed, ``t_i`` the prediction time of step i (s). 0.1 s ≈ one
            unmodelled period (33 ms) + a 50 ms servo lag, rounded up.
        pad_velocity_error: ε, relative error of the estimated obstacle velocity (0.2 =
            the perception's p90 of 10–20 %). ``pad_time_s = pad_velocity_error = 0``
            gives the constant margin d_s.
        tail_s: prediction beyond the horizon (s): the last planned state x_N must also
            keep the sphere rows against where each sphere will be ``j·tail_s/tail_points``
            after t_N (j = 1..tail_points), i.e. the arm would still be clear if it stopped
            there. The horizon alone (9 × 33 ms after the 2-sample delay) sees a 1.5 m/s sphere
            ≈ 0.55 m ahead, about when an arm braking from speed can no longer get out of its
            way (random crossings, issue 9): the tail is prediction long in time at the cost of
            L·m·K rows of the last step only, not N more steps.
        tail_points: L, sphere positions sampled over the tail (0 = no tail rows).
        tail_lookahead_s: the last tail point of each sphere is where its straight path
            comes nearest the capsules at x_N (of the plan the QP is linearized at) within
            this time after t_N, if that is later than ``tail_s``: the rows then see a slow
            sphere's whole crossing, as CLIKFR's looked-ahead rows do (the same 1.2 s).
            Random crossings, seeds 41–43: collision-free 91.3 → 95.0 % (0.8 s: 93.7 %,
            1.6 s: 94.3 %), normalized time 1.29 → 1.24 (README.md). ≤ ``tail_s`` = off.
        sphere_row: form of the capsule–sphere rows (problem.py): ``"distance"``
            (``√(d² + ε²) − D``, the default) or ``"squared"`` (``(d² − D²)/(2D)``, flat
            when a sphere is predicted deep inside a capsule; the form before 2026-12-24).
        plane_margin_m: d_p, required surface distance capsule–plane (m).
        measured_feedback: correct the prediction from the commands in flight by the
            filtered offset between the measured joints and the model's delayed commands
            (Smith predictor, :mod:`hrc_avoidance.smith`; τ_d ≥ 1 only, τ_d = 0 already
            starts from the measurement). Zero for an exact arm (identical commands). Off
            by default: it cuts the prediction error 3–4× (combined mismatch, 300 mm/s:
            capsule-point error p90 62 → 15 mm) but the closed loop keeps *less*
            separation at 300–500 mm/s (worst of 5 seeds −17 vs +26 mm; README.md).
        feedback_filter_s: τ_f of the first-order filter on that offset (s); 0 = raw.
        feedback_tracking: let the tracking cost see the offset too (classic Smith
            predictor); False = the reference is shifted by the offset's effect on the tool,
            so only the distance rows see it (``hrc_avoidance.smith``: the classic form
            oscillates near the goal with a lagging servo).
        max_spheres: fixed number of sphere slots (closest spheres kept, rest padded).
        max_planes: fixed number of plane slots (closest planes kept, rest padded).
        slack_l1: exact L1 penalty per metre of violation of the soft distance rows.
        slack_l2: quadratic penalty on the same slack (keeps the QP strictly convex).
        cost_scale: factor on the tracking cost so that 1 cm error ≈ 1 cost unit.
        damping: Levenberg–Marquardt term on the joint step of each SQP iteration.
        qp_solver: CasADi conic plugin, ``daqp`` (measured fastest) or ``qpoases``.
        qp_max_iter: active-set iteration limit of the QP solver.
        sqp_iterations: Gauss-Newton QPs per control step (1 = real-time iteration).
        time_budget_s: a solve slower than this is discarded (fallback), None = period_s.
        budget_clock: how the solve is timed against the budget: ``"wall"`` (elapsed time,
            what a real-time loop needs: the ROS node) or ``"thread"``
            (``time.thread_time()``, CPU time of the solving thread: offline runs and
            benches, so that other processes loading the machine do not change a run's
            outcome while real overruns of the solver itself still count).
        fallback: second tier of the fallback chain when the solve fails or overruns and the
            shifted previous plan no longer keeps its distance rows: ``"clikfr"`` (one CLIKFR
            step, ~13 µs, which keeps avoiding a moving obstacle) or ``"brake"`` (stop at
            the acceleration limit). Braking is the last tier in both cases.
        clikfr_params: parameter mapping of the fallback CLIKFR (``CLIKFRParams``
            fields; None = CLIKFR defaults).
        codegen: compile the QP-data function to C (cached); False = CasADi VM.
        cache_dir: where compiled code is cached (default ``$HRC_CACHE_DIR`` or
            ``~/.cache/hrc/nmpc``).
    """

    horizon: int = 9
    coarse_steps: int = 4
    coarse_factor: int = 3
    delay_steps: int = 0
    period_s: float = THESIS_PERIOD_S
    pose_weights: tuple[float, ...] | None = None
    accel_weight: float = 1e-6
    velocity_weight: float = 1e-6
    sphere_margin_m: float = 0.02
    pad_time_s: float = 0.1
    pad_velocity_error: float = 0.2
    measured_feedback: bool = False
    feedback_filter_s: float = 0.0
    feedback_tracking: bool = False
    plane_margin_m: float = 0.02
    sphere_row: str = "distance"
    tail_s: float = 0.3
    tail_points: int = 3
    tail_lookahead_s: float = 1.2
    max_spheres: int = 8
    max_planes: int = 2
    slack_l1: float = 1e6
    slack_l2: float = 1e6
    cost_scale: float = 1e4
    damping: float = 1e-3
    qp_solver: str = "daqp"
    qp_max_iter: int = 1000
    sqp_iterations: int = 1
    time_budget_s: float | None = None
    budget_clock: str = "wall"
    fallback: str = "clikfr"
    clikfr_params: dict[str, Any] | None = None
    codegen: bool = True
    cache_dir: str | None = None

    def __post_init__(self) -> None:
        def need(name: str, ok: bool, reason: str) -> None:
            if not ok:
                raise InvalidNmpcParameter(name, getattr(self, name), reason)

        for name in ("horizon", "max_spheres", "qp_max_iter", "sqp_iterations"):
            v = getattr(self, name)
            need(name, isinstance(v, int) and not isinstance(v, bool) and v >= 1, "int ≥ 1")
        v = self.delay_steps
        need("delay_steps", isinstance(v, int) and not isinstance(v, bool) and v >= 0, "int ≥ 0")
        for name in ("coarse_steps", "tail_points"):
            v = getattr(self, name)
            need(name, isinstance(v, int) and not isinstance(v, bool) and v >= 0, "int ≥ 0")
        v = self.coarse_factor
        need("coarse_factor", isinstance(v, int) and not isinstance(v, bool) and v >= 1, "int ≥ 1")
        v = self.max_planes
        need("max_planes", isinstance(v, int) and not isinstance(v, bool) and v >= 0, "int ≥ 0")
        for name in ("period_s", "cost_scale", "slack_l1", "slack_l2"):
            v = getattr(self, name)
            need(name, _finite(v) and v > 0.0, "finite and > 0")
        for name in (
            "accel_weight",
            "velocity_weight",
            "sphere_margin_m",
            "pad_time_s",
            "pad_velocity_error",
            "feedback_filter_s",
            "plane_margin_m",
            "tail_s",
            "tail_lookahead_s",
            "damping",
        ):
            v = getattr(self, name)
            need(name, _finite(v) and v >= 0.0, "finite and ≥ 0")
        for name in ("measured_feedback", "feedback_tracking"):
            need(name, isinstance(getattr(self, name), bool), "true or false")
        need("qp_solver", self.qp_solver in QP_SOLVERS, f"one of {QP_SOLVERS}")
        need("sphere_row", self.sphere_row in SPHERE_ROWS, f"one of {SPHERE_ROWS}")
        need("budget_clock", self.budget_clock in BUDGET_CLOCKS, f"one of {BUDGET_CLOCKS}")
        need("fallback", self.fallback in FALLBACKS, f"one of {FALLBACKS}")
        need(
            "clikfr_params",
            self.clikfr_params is None or isinstance(self.clikfr_params, dict),
            "a mapping of CLIKFRParams fields or None",
        )
        if self.time_budget_s is not None:
            need("time_budget_s", _finite(self.time_budget_s) and self.time_budget_s > 0, "> 0")
        if self.pose_weights is not None:
            w = np.asarray(self.pose_weights, dtype=float)
            need(
                "pose_weights",
                w.ndim == 1
                and w.size >= 1
                and bool(np.all(np.isfinite(w)))
                and bool(np.all(w >= 0)),
                "a list of finite weights ≥ 0",
            )
            object.__setattr__(self, "pose_weights", tuple(float(x) for x in w))

    @property
    def step_samples(self) -> tuple[int, ...]:
        """Periods per decision step: N_p ones, then ``coarse_steps`` × ``coarse_factor``."""
        return (1,) * self.horizon + (self.coarse_factor,) * self.coarse_steps

    @property
    def budget_s(self) -> float:
        """Solve-time budget (s)."""
        return self.period_s if self.time_budget_s is None else float(self.time_budget_s)

    @classmethod
    def from_mapping(cls, raw: dict[str, Any] | None) -> NmpcParams:
        """Build from a mapping (scenario YAML / registry params); unknown keys are an error."""
        raw = known_kwargs(cls, raw, "NMPC", error=InvalidNmpcParameter)
        if "pose_weights" in raw and raw["pose_weights"] is not None:
            raw["pose_weights"] = tuple(raw["pose_weights"])
        return cls(**raw)


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and bool(np.isfinite(v))
