"""Per-run metrics (thesis 5.2): distances, normalized time, compute time, errors, limits."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from hrc_kinematics.obstacles import HumanModel
from hrc_kinematics.separation import separation
from numpy.typing import NDArray

__all__ = ["RunMetrics", "count_limit_violations", "goal_reached", "surface_distance"]

FloatArray = NDArray[np.float64]


def surface_distance(segments: FloatArray, radii: FloatArray, obstacles: HumanModel) -> float:
    """Closest signed surface distance (m) between the robot capsules and every obstacle.

    This is the thesis's d_min (5.2): negative means the capsules penetrate an obstacle
    (:func:`hrc_kinematics.separation.separation`, spheres where they are).
    """
    return separation((segments, radii), obstacles).distance


def goal_reached(e_pos: float, e_rot: float, tol_pos: float, tol_rot: float) -> bool:
    """Thesis Algorithm 4.1 step 8–9: ``‖[e_p/tol_p, e_r/tol_r]‖ ≤ 1``.

    The thesis stops when ``‖x_goal − x‖ < e_t = 0.1`` with positions in mm and angles in
    rad, i.e. ``tol_p = 0.1 mm``, ``tol_r = 0.1 rad``; its reported final errors (≤ 0.01 mm,
    5.7° = 0.0995 rad) fit exactly that reading.
    """
    return float(np.hypot(e_pos / tol_pos, e_rot / tol_rot)) <= 1.0


def count_limit_violations(
    q: FloatArray, dq: FloatArray, ddq: FloatArray, limits: Any, *, tol: float = 1e-6
) -> int:
    """Number of (sample, joint) entries outside the position/velocity/acceleration limits."""
    n = int(np.sum((q < limits.lower - tol) | (q > limits.upper + tol)))
    n += int(np.sum(np.abs(dq) > limits.velocity * (1 + tol) + tol))
    n += int(np.sum(np.abs(ddq) > limits.acceleration * (1 + tol) + tol))
    return n


@dataclass(frozen=True)
class RunMetrics:
    """The numbers of one run (SI units; the JSON keys of ``hrc scenario run --json``).

    ``min_distance_m`` is sampled at the control instants; at high obstacle speed use
    :func:`hrc_sim.runner.between_samples_min_distance` as well (a sphere moves 100 mm per
    sample at 3 m/s).
    """

    scenario: str
    robot: str
    controller: str
    speed_mm_s: float | None
    delay_samples: int
    reached: bool
    normalized_time: float | None
    min_distance_m: float
    compute_time_s: float
    step_time_p50_s: float
    step_time_p99_s: float
    position_error_m: float
    orientation_error_rad: float
    limit_violations: int
    reference: dict[str, Any]
    duration_s: float
    simulated_time_s: float
    steps: int
    clamp_events: int
    position_only_fraction: float
    min_distance_time_s: float
    fallbacks: int = 0  # controller fallbacks (Command.fallbacks: NMPC failed/late solves)
    controller_errors: int = 0  # controller exceptions / non-finite commands (braked)
    shield: str = "off"  # shield mode of the run
    shield_interventions: int = 0  # periods the shield replaced the command by braking
    shield_check_p99_s: float = 0.0
    time_stopped_s: float = 0.0  # time the loop commanded a standing arm (mode stopped)
    contact_while_moving: int = 0  # intervals with separation < 0 while the arm moved > 1 mm/s
    contact_speed_m_s: float = 0.0  # the fastest arm speed at such a contact

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (floats, ints, bools, None)."""
        out: dict[str, Any] = {}
        for k, v in self.__dict__.items():
            if isinstance(v, float) and not np.isfinite(v):
                out[k] = None if np.isnan(v) else (1e9 if v > 0 else -1e9)
            else:
                out[k] = v
        return out
