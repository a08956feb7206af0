"""The one joint-limits module: the validated :class:`JointLimits` record and its rules.

Every part that limits a joint command uses these (thesis 4.57–4.59): the controllers
(CLIKFR, NMPC), the avoidance loop's final clamp and braking, and the simulated arm.

* :func:`braking_speed` — the largest speed toward a limit ``d`` away from which a joint
  still stops before it at ``a_max``: ``v·T + v²/(2a) ≤ d``, i.e.
  ``v = a·(−T + √(T² + 2d/a))``. The bound is invariant: if ``v`` meets it now, ``v − a·T``
  meets it next period, so the acceleration limit never has to break the position limit.
* :func:`clamp_command` — a wanted position command → the published (q, v) given the last
  published (q, v): ``|v| ≤ v_max``, ``|v − v_last| ≤ a_max·T`` and the braking bound.
  From a state *outside* the position limits (a bad reading, a first joint state past a
  limit) it never jumps back: the braking bound toward that limit is 0, so the joint may
  only move back inside, at most at ``v_max`` and with ``|Δv| ≤ a_max·T`` — velocity and
  acceleration limits hold from any state (issue 13, defect 4: clipping the position alone
  gave −3 rad/s, 2·v_max, on the first command).
* :func:`brake_step` / :func:`braking_trajectory` — decelerate every joint at ``a_max`` to
  rest (the fail-safe trajectory of the shield and the stale-input stop).

``braking_speed_nb`` is the numba twin for compiled kernels (CLIKFR's fused step);
:func:`clamp_kernel` / :func:`clamp_into` are the compiled clamp (``clamp_command`` calls it; the
shield's period kernel clamps the controller's command and every evasive proposal with it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hrc_kinematics._numba_cache import flush_stale_caches
from hrc_kinematics.errors import KinematicsError

__all__ = [
    "InvalidJointLimits",
    "JointLimits",
    "brake_step",
    "braking_speed",
    "braking_speed_nb",
    "braking_trajectory",
    "clamp_command",
    "clamp_into",
    "clamp_kernel",
    "within_limits",
]

FloatArray = NDArray[np.float64]
_KEYS = ("lower", "upper", "velocity", "acceleration")


class InvalidJointLimits(KinematicsError, ValueError):  # noqa: N818 (style guide naming)
    """Joint limits of unequal length, non-finite, lower ≥ upper or non-positive rates."""


def _ro(a: Any) -> FloatArray:
    arr = np.array(a, dtype=float).reshape(-1)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits (n,): position (rad), velocity (rad/s), acceleration (rad/s²), read-only.

    Validated on construction: four equal-length vectors without NaN, ``lower < upper``,
    ``velocity > 0``, ``acceleration > 0`` (thesis 3.21–3.23). Infinite values are allowed
    in the record (a URDF continuous joint, a URDF without accelerations); whatever limits
    commands with them (the simulated arm, the avoidance loop) calls :meth:`require_finite`.
    """

    lower: FloatArray
    upper: FloatArray
    velocity: FloatArray
    acceleration: FloatArray

    def __post_init__(self) -> None:
        try:
            arrs = {k: _ro(getattr(self, k)) for k in _KEYS}
        except (TypeError, ValueError) as exc:
            raise InvalidJointLimits(f"limits must be numeric vectors: {exc}") from None
        sizes = [a.size for a in arrs.values()]
        if len(set(sizes)) != 1 or sizes[0] == 0:
            raise InvalidJointLimits(f"limits must be four equal-length vectors, got {sizes}")
        if any(np.any(np.isnan(a)) for a in arrs.values()):
            raise InvalidJointLimits("limits must not be NaN")
        if np.any(arrs["lower"] >= arrs["upper"]):
            raise InvalidJointLimits(
                f"lower limits must be below upper: {arrs['lower']} vs {arrs['upper']}"
            )
        for k in ("velocity", "acceleration"):
            if np.any(arrs[k] <= 0):
                raise InvalidJointLimits(f"{k} limits must be positive, got {arrs[k]}")
        for k, a in arrs.items():
            object.__setattr__(self, k, a)

    def require_finite(self, what: str = "limits") -> JointLimits:
        """``self`` if every value is finite, else :class:`InvalidJointLimits` naming ``what``."""
        if not all(np.all(np.isfinite(getattr(self, k))) for k in _KEYS):
            raise InvalidJointLimits(f"{what} must be finite (position, velocity, acceleration)")
        return self

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.lower.size)

    def within(self, q: ArrayLike, tol: float = 0.0) -> bool:
        """True when every joint of ``q`` lies within [lower − tol, upper + tol]."""
        return within_limits(q, self, tol)

    def with_overrides(self, **overrides: ArrayLike | float) -> JointLimits:
        """Copy with some of the four vectors replaced (scalars broadcast to every joint)."""
        base = {k: np.array(getattr(self, k)) for k in _KEYS}
        for k, v in overrides.items():
            if k not in base:
                raise InvalidJointLimits(f"unknown limit {k!r} (one of {list(_KEYS)})")
            try:
                base[k] = np.broadcast_to(np.asarray(v, dtype=float), (self.n,)).copy()
            except ValueError:
                raise InvalidJointLimits(
                    f"limit {k} must be a number or {self.n} numbers, got {v!r}"
                ) from None
        return JointLimits(**base)

    @classmethod
    def coerce(cls, limits: object) -> JointLimits:
        """``limits`` itself, or a validated copy of anything with the four attributes."""
        if isinstance(limits, JointLimits):
            return limits
        try:
            return cls(*(getattr(limits, k) for k in _KEYS))
        except AttributeError as exc:
            raise InvalidJointLimits(f"not joint limits: {exc}") from None

    @classmethod
    def from_robot(cls, robot: object) -> JointLimits:
        """The limits of an ``hrc_kinematics`` robot (``robot.limits``)."""
        return cls.coerce(robot.limits)  # type: ignore[attr-defined]


def within_limits(q: ArrayLike, limits: JointLimits, tol: float = 0.0) -> bool:
    """True when every joint of ``q`` lies within [lower − tol, upper + tol]."""
    q = np.asarray(q, dtype=float)
    return bool(np.all(q >= limits.lower - tol) and np.all(q <= limits.upper + tol))


def braking_speed(distance: ArrayLike, a_max: ArrayLike, period: float) -> FloatArray:
    """Largest speed (≥ 0) toward a limit ``distance`` away that still stops before it (rad/s).

    After moving ``v·T`` this period the joint stops within ``v²/(2a)`` (speed falling by
    ``a·T`` per period), so ``v·T + v²/(2a) ≤ distance``; 0 at or past the limit.
    """
    x = np.maximum(np.asarray(distance, dtype=float), 0.0)
    a = np.asarray(a_max, dtype=float)
    T = float(period)
    return a * (-T + np.sqrt(T * T + 2.0 * x / a))


@njit(cache=True, nogil=True)
def braking_speed_nb(distance: float, a_max: float, period: float) -> float:  # pragma: no cover
    """Numba twin of :func:`braking_speed` for one joint (compiled kernels)."""
    x = max(distance, 0.0)
    return a_max * (-period + math.sqrt(period * period + 2.0 * x / a_max))


@njit(cache=True, nogil=True, inline="always")
def _fmax(a, b):  # pragma: no cover - compiled
    """``np.maximum`` of two floats (NaN propagates; ``b`` on a tie)."""
    return a if (a > b or a != a) else b


@njit(cache=True, nogil=True, inline="always")
def _fmin(a, b):  # pragma: no cover - compiled
    """``np.minimum`` of two floats (NaN propagates; ``b`` on a tie)."""
    return a if (a < b or a != a) else b


@njit(cache=True, nogil=True, inline="always")
def _clip(x, lo, hi):  # pragma: no cover - compiled
    """``np.clip`` of a float: ``minimum(maximum(x, lo), hi)``."""
    return _fmin(_fmax(x, lo), hi)


@njit(cache=True, nogil=True)
def clamp_into(q_cmd, q_last, v_last, lower, upper, vmax, amax, period, q_out, v_out):  # pragma: no cover  # fmt: skip
    """:func:`clamp_command` for (n,) float64 arrays, written into ``q_out``, ``v_out``.

    Per joint: a non-finite wanted position holds the joint; the velocity toward the wanted
    position (clipped to the limits) is clipped to the window of allowed velocities: the box
    ``v_last ± a_max·T`` ∩ ``±v_max`` (swapped into order when ``|v_last| > v_max``)
    intersected with the braking bound toward each limit (the box first if they clash);
    then ``q_last + v·T``, clipped to the limits for a joint that starts inside them (rounding
    only; a joint outside moves as ``v`` says).
    """
    for i in range(q_last.shape[0]):
        ql, vl, am, T = q_last[i], v_last[i], amax[i], period
        want = q_cmd[i]
        if not math.isfinite(want):
            want = ql
        v = (_clip(want, lower[i], upper[i]) - ql) / T
        box_lo = _fmax(-vmax[i], vl - am * T)
        box_hi = _fmin(vmax[i], vl + am * T)
        box_lo, box_hi = _fmin(box_lo, box_hi), _fmax(box_lo, box_hi)
        brk_hi = braking_speed_nb(upper[i] - ql, am, T)
        brk_lo = -braking_speed_nb(ql - lower[i], am, T)
        lo = _clip(brk_lo, box_lo, box_hi)
        hi = _fmax(lo, _clip(brk_hi, box_lo, box_hi))
        v = _clip(v, lo, hi)
        q = ql + v * T
        if ql >= lower[i] and ql <= upper[i]:
            q = _clip(q, lower[i], upper[i])
        q_out[i] = q
        v_out[i] = (q - ql) / T


@njit(cache=True, nogil=True)
def clamp_kernel(q_cmd, q_last, v_last, lower, upper, vmax, amax, period):  # pragma: no cover
    """Numba twin of :func:`clamp_command` ((n,) float64 arrays): returns (q, v)."""
    n = q_last.shape[0]
    q = np.empty(n)
    v = np.empty(n)
    clamp_into(q_cmd, q_last, v_last, lower, upper, vmax, amax, period, q, v)
    return q, v


def _advance(q_last: FloatArray, v: FloatArray, limits: JointLimits, period: float) -> FloatArray:
    """``q_last + v·T``, clipped to the limits for joints that start inside them.

    The clip is rounding only (the braking bound keeps those joints inside); a joint outside
    moves as ``v`` says (the velocity/acceleration box wins).
    """
    q = q_last + v * period
    inside = (q_last >= limits.lower) & (q_last <= limits.upper)
    return np.where(inside, np.clip(q, limits.lower, limits.upper), q)


def _vector(x: ArrayLike, n: int) -> FloatArray:
    """``x`` as a C-contiguous (n,) float64 array (scalars broadcast)."""
    a = np.ascontiguousarray(x, dtype=float)
    if a.shape != (n,):
        a = np.ascontiguousarray(np.broadcast_to(a, (n,)))
    return a


def clamp_command(
    q_cmd: ArrayLike, q_last: ArrayLike, v_last: ArrayLike, limits: JointLimits, period: float
) -> tuple[FloatArray, FloatArray]:
    """Clamp a wanted position command to the limits, given the previous command (q, v).

    Args:
        q_cmd: (n,) wanted joint positions (rad); non-finite entries hold the joint.
        q_last: the previous published position command (rad), possibly outside the limits.
        v_last: the previous published velocity command (rad/s).
        limits: the joint limits.
        period: control period T (s).

    Returns:
        The published (q, v): ``|v| ≤ v_max``, ``|v − v_last| ≤ a_max·T`` (whenever
        ``|v_last| ≤ v_max``), inside the position limits or, from outside, moving only
        back toward them. Computed by the compiled :func:`clamp_kernel` (the one
        implementation; also called inside the shield's period kernel).
    """
    n = limits.n
    return clamp_kernel(_vector(q_cmd, n), _vector(q_last, n), _vector(v_last, n), limits.lower,
                        limits.upper, limits.velocity, limits.acceleration, float(period))  # fmt: skip


def brake_step(
    q_last: ArrayLike, v_last: ArrayLike, limits: JointLimits, period: float
) -> tuple[FloatArray, FloatArray]:
    """One period of braking at the acceleration limit toward zero velocity (each joint).

    A joint inside the position limits stays inside (the braking bound of
    :func:`clamp_command` guarantees the stop fits).
    """
    q_last = np.asarray(q_last, dtype=float)
    v_last = np.asarray(v_last, dtype=float)
    dv = limits.acceleration * period
    v = np.sign(v_last) * np.maximum(np.abs(v_last) - dv, 0.0)
    q = _advance(q_last, v, limits, period)
    return q, (q - q_last) / period


def braking_trajectory(
    q_last: ArrayLike, v_last: ArrayLike, limits: JointLimits, period: float, max_steps: int = 1000
) -> FloatArray:
    """Positions (m, n) of :func:`brake_step` repeated until every joint is at rest.

    The last row is the rest position (m ≥ 1: the rest is repeated once when already at rest).
    """
    q, v = np.asarray(q_last, dtype=float), np.asarray(v_last, dtype=float)
    out = []
    for _ in range(max_steps):
        q, v = brake_step(q, v, limits, period)
        out.append(q)
        if not np.any(v):
            break
    return np.array(out)


flush_stale_caches(__name__)  # numba checks only this file (hrc_kinematics._numba_cache)
