"""Command limits inside the controller (thesis 4.57–4.59).

The controller limits its own command so that its internal prediction of the arm (the last
command) is what the arm will do; the braking bound is the one of :mod:`hrc_kinematics.limits`.
"""

from __future__ import annotations

import numpy as np
from hrc_kinematics.limits import braking_speed
from numpy.typing import NDArray

__all__ = ["limit_command", "scale_velocity_change"]

FloatArray = NDArray[np.float64]


def scale_velocity_change(
    dq: FloatArray, dq_prev: FloatArray, v_max: FloatArray, a_max: FloatArray, period: float
) -> FloatArray:
    """Largest ``dq_prev + s·(dq − dq_prev)``, ``s ∈ [0, 1]``, inside the velocity/acceleration box.

    Scaling the change as a whole keeps its direction (a per-joint clip can turn a retreat
    from an obstacle into an approach); the exact per-joint clip follows in
    :func:`limit_command`.
    """
    delta = dq - dq_prev
    s = 1.0
    step = a_max * period
    ad = np.abs(delta)
    big = ad > step
    if big.any():
        s = min(s, float(np.min(step[big] / ad[big])))
    # Velocity box along the ray dq_prev + s·delta (dq_prev inside the box).
    with np.errstate(divide="ignore", invalid="ignore"):
        hi = np.where(delta > 0, (v_max - dq_prev) / delta, np.inf)
        lo = np.where(delta < 0, (-v_max - dq_prev) / delta, np.inf)
    s = min(s, float(np.min(hi)), float(np.min(lo)))
    return dq_prev + max(s, 0.0) * delta


def limit_command(
    q_base: FloatArray,
    dq: FloatArray,
    dq_prev: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    v_max: FloatArray,
    a_max: FloatArray,
    period: float,
) -> tuple[FloatArray, FloatArray]:
    """Per-joint 4.57–4.59 with a braking bound; returns (q_cmd, dq_cmd).

    Same order as the arm: position clip, velocity clip with the speed from which the joint
    can still stop before its limit (``v·T + v²/(2a) ≤ distance``), acceleration clip.
    """
    T = period
    q_c = np.clip(q_base + dq * T, lower, upper)
    v = (q_c - q_base) / T
    v_up = np.minimum(v_max, braking_speed(upper - q_base, a_max, T))
    v_dn = np.minimum(v_max, braking_speed(q_base - lower, a_max, T))
    v = np.clip(v, -v_dn, v_up)
    a = np.clip((v - dq_prev) / T, -a_max, a_max)
    v = dq_prev + a * T
    return q_base + v * T, v
