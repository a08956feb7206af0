"""Pure command guards of the avoidance node (numpy only): final limit clamp and braking.

Whatever the controller returns, the node publishes only commands that respect the position,
velocity and acceleration limits relative to the previous command (thesis 4.57–4.59 applied
once more at the ROS boundary), and it stops along a braking profile when its inputs go stale.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["brake_step", "clamp_command"]

FloatArray = NDArray[np.float64]


def clamp_command(
    q_cmd: FloatArray, q_last: FloatArray, v_last: FloatArray, limits: object, period: float
) -> tuple[FloatArray, FloatArray]:
    """Clamp a position command to the limits, given the previous command (q, v).

    Args:
        q_cmd: (n,) wanted joint positions (rad).
        q_last: the previous published position command (rad).
        v_last: the previous published velocity command (rad/s).
        limits: object with ``lower``, ``upper``, ``velocity``, ``acceleration`` (n,) arrays.
        period: control period T (s).

    Returns:
        The published (q, v): ``|v| ≤ v_max``, ``|v − v_last| ≤ a_max·T``, ``q`` within limits.
    """
    lo, hi = np.asarray(limits.lower), np.asarray(limits.upper)  # type: ignore[attr-defined]
    vmax = np.asarray(limits.velocity)  # type: ignore[attr-defined]
    dv = np.asarray(limits.acceleration) * period  # type: ignore[attr-defined]
    amax = np.asarray(limits.acceleration)  # type: ignore[attr-defined]
    v = (np.clip(q_cmd, lo, hi) - q_last) / period
    # Braking bound: at v a joint can still stop before its position limit (v·T + v²/2a ≤ d),
    # so the position clamp below never has to cut the velocity harder than a_max allows.
    v_up = _braking_speed(hi - q_last, amax, period)
    v_lo = -_braking_speed(q_last - lo, amax, period)
    v = np.clip(v, np.maximum(np.maximum(-vmax, v_lo), v_last - dv),
                np.minimum(np.minimum(vmax, v_up), v_last + dv))  # fmt: skip
    q = np.clip(q_last + v * period, lo, hi)
    return q, (q - q_last) / period


def _braking_speed(d: FloatArray, a: FloatArray, T: float) -> FloatArray:
    """Largest v ≥ 0 with v·T + v²/(2a) ≤ d (stop before a limit ``d`` away)."""
    d = np.maximum(d, 0.0)
    return a * (np.sqrt(T * T + 2.0 * d / a) - T)


def brake_step(
    q_last: FloatArray, v_last: FloatArray, limits: object, period: float
) -> tuple[FloatArray, FloatArray]:
    """One period of braking at the acceleration limit toward zero velocity (each joint)."""
    dv = np.asarray(limits.acceleration) * period  # type: ignore[attr-defined]
    v = np.sign(v_last) * np.maximum(np.abs(v_last) - dv, 0.0)
    lo, hi = np.asarray(limits.lower), np.asarray(limits.upper)  # type: ignore[attr-defined]
    q = np.clip(q_last + v * period, lo, hi)
    return q, (q - q_last) / period
