"""Tool-pose references and pose errors (thesis Algorithm 4.1 step 2, LSPB)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hrc_kinematics.transforms import so3_exp, so3_log

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PoseSample:
    """Reference tool pose (4×4, base frame) and twist ``[v; ω]`` (m/s, rad/s) at one instant."""

    pose: FloatArray
    twist: FloatArray


__all__ = ["DEFAULT_BLEND_FRACTION", "LinePoseReference", "PoseSample", "lspb", "pose_error"]

# MATLAB RTB lspb/mtraj (used by the thesis, 5.4.1) picks V = 1.5 (q1 − q0)/T, i.e. blends of T/3.
DEFAULT_BLEND_FRACTION = 1.0 / 3.0


def lspb(
    q0: ArrayLike,
    q1: ArrayLike,
    duration: float,
    t: ArrayLike,
    blend_fraction: float = DEFAULT_BLEND_FRACTION,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Linear segment with parabolic blends from ``q0`` to ``q1`` in ``duration`` s.

    Args:
        q0: start value(s), scalar or (d,).
        q1: end value(s), same shape as ``q0``.
        duration: total time T > 0 (s).
        t: sample time(s), scalar or (k,); clamped to [0, T] (at rest outside).
        blend_fraction: blend time / T, in (0, 0.5]; 0.5 is a pure bang-bang profile.

    Returns:
        ``(pos, vel, acc)`` with shape ``t.shape + q0.shape``. Peak speed is
        ``|q1 − q0| / (T (1 − blend_fraction))``, reached on the linear segment.
    """
    if not duration > 0.0 or not np.isfinite(duration):
        raise ValueError(f"lspb duration must be positive and finite, got {duration}")
    if not 0.0 < blend_fraction <= 0.5:
        raise ValueError(f"lspb blend_fraction must be in (0, 0.5], got {blend_fraction}")
    a0 = np.asarray(q0, dtype=float)
    a1 = np.asarray(q1, dtype=float)
    if a0.shape != a1.shape:
        raise ValueError(f"lspb endpoints differ in shape: {a0.shape} vs {a1.shape}")
    tt = np.clip(np.asarray(t, dtype=float), 0.0, duration)
    inside = (np.asarray(t, dtype=float) > 0.0) & (np.asarray(t, dtype=float) < duration)
    tb = blend_fraction * duration
    V = (a1 - a0) / (duration - tb)  # cruise velocity
    A = V / tb  # blend acceleration
    tx = tt.reshape(tt.shape + (1,) * a0.ndim)
    ins = inside.reshape(tx.shape)
    first = tx < tb
    last = tx > duration - tb
    pos = np.where(
        first,
        a0 + 0.5 * A * tx**2,
        np.where(last, a1 - 0.5 * A * (duration - tx) ** 2, a0 + V * (tx - 0.5 * tb)),
    )
    vel = np.where(first, A * tx, np.where(last, A * (duration - tx), V))
    acc = np.where(first, A, np.where(last, -A, 0.0))
    vel = np.where(ins, vel, 0.0)
    acc = np.where(ins, acc, 0.0)
    shape = tt.shape + a0.shape
    return pos.reshape(shape), vel.reshape(shape), acc.reshape(shape)


def _lspb_unit(duration: float, t: float, blend_fraction: float) -> tuple[float, float]:
    """Position and speed of ``lspb(0, 1, duration, t)`` for one time, in Python floats.

    The same formulas as :func:`lspb` without arrays: ~1 µs instead of ~35 µs a call (the
    predictive guard samples a warped reference ~45 times per rollout).
    """
    if not t > 0.0:
        return 0.0, 0.0
    if not t < duration:
        return 1.0, 0.0
    tb = blend_fraction * duration
    V = 1.0 / (duration - tb)
    A = V / tb
    if t < tb:
        return 0.5 * A * t**2, A * t
    if t > duration - tb:
        return 1.0 - 0.5 * A * (duration - t) ** 2, A * (duration - t)
    return V * (t - 0.5 * tb), V


def pose_error(T_des: ArrayLike, T: ArrayLike) -> FloatArray:
    """(6,) pose error ``[p_des − p; log(R_des Rᵀ)]`` in the base frame (rotation vector, rad).

    Deviation from RPY differences: the log map is singularity-free and is what a CLIK
    law ``ω = K e_o`` needs (thesis Algorithm 4.1 step 2).
    """
    Td = np.asarray(T_des, dtype=float)
    Ta = np.asarray(T, dtype=float)
    e = np.empty(6)
    e[:3] = Td[:3, 3] - Ta[:3, 3]
    e[3:] = so3_log(Td[:3, :3] @ Ta[:3, :3].T)
    return e


class LinePoseReference:
    """Straight-line tool path with LSPB timing; orientation slerped on the same timing.

    Implements :class:`hrc_avoidance.interface.Reference`: ``duration``, ``goal``,
    ``sample(t) -> PoseSample``. Twist is ``[v; ω]`` in the base frame (m/s, rad/s).
    """

    def __init__(
        self,
        T_start: ArrayLike,
        T_goal: ArrayLike,
        duration: float,
        blend_fraction: float = DEFAULT_BLEND_FRACTION,
        *,
        t_start: float = 0.0,
    ) -> None:
        self._T0 = np.array(T_start, dtype=float).reshape(4, 4)
        self._T1 = np.array(T_goal, dtype=float).reshape(4, 4)
        for name, T in (("T_start", self._T0), ("T_goal", self._T1)):
            R = T[:3, :3]
            if not np.all(np.isfinite(T)) or np.abs(R @ R.T - np.eye(3)).max() > 1e-6:
                raise ValueError(f"{name} is not a finite rigid transform")
        if not duration > 0.0 or not np.isfinite(duration):
            raise ValueError(f"duration must be positive and finite, got {duration}")
        if not np.isfinite(t_start):
            raise ValueError(f"t_start must be finite, got {t_start}")
        self._duration = float(duration)
        self._t0 = float(t_start)
        self._blend = float(blend_fraction)
        self._dp = self._T1[:3, 3] - self._T0[:3, 3]
        self._w = so3_log(self._T0[:3, :3].T @ self._T1[:3, :3])  # body-frame rotation vector
        self._T0.setflags(write=False)
        self._T1.setflags(write=False)
        lspb(0.0, 1.0, self._duration, 0.0, self._blend)  # validates blend_fraction

    @property
    def duration(self) -> float:
        """Time (s) at which the goal is reached (``t_start`` + the motion's duration)."""
        return self._t0 + self._duration

    @property
    def t_start(self) -> float:
        """Time (s) at which the motion starts (the pose is ``start`` before it)."""
        return self._t0

    @property
    def start(self) -> FloatArray:
        """Start tool pose (4×4)."""
        return self._T0

    @property
    def goal(self) -> FloatArray:
        """Goal tool pose (4×4)."""
        return self._T1

    def sample(self, t: float) -> PoseSample:
        """Pose and twist at time ``t`` (clamped to [t_start, duration])."""
        s, ds = _lspb_unit(self._duration, float(t) - self._t0, self._blend)
        T = np.eye(4)
        T[:3, 3] = self._T0[:3, 3] + s * self._dp
        T[:3, :3] = self._T0[:3, :3] @ so3_exp(s * self._w)
        twist = np.concatenate([ds * self._dp, ds * (self._T0[:3, :3] @ self._w)])
        return PoseSample(pose=T, twist=twist)

    def samples(self, period: float) -> list[PoseSample]:
        """Samples at ``t_start, t_start + period, …`` up to and including ``duration``."""
        if not period > 0.0:
            raise ValueError(f"period must be positive, got {period}")
        k = int(np.floor(self._duration / period + 1e-9))
        times = [i * period for i in range(k + 1)]
        if times[-1] < self._duration - 1e-12:
            times.append(self._duration)
        return [self.sample(self._t0 + t) for t in times]
