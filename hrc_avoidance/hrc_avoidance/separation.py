r"""Speed-dependent separation margin, modelled on ISO/TS 15066's protective distance.

ISO/TS 15066:2016 (5.5.4, after ISO 13855) sizes the protective separation distance as

.. math:: S_p = S_h + S_r + S_s + C + Z_d + Z_r,\qquad
          S_h = v_h (T_r + T_s),\quad S_r = v_r T_r

(human and robot travel during the reaction time T_r and stopping time T_s, the robot's
stopping distance S_s, intrusion distance C and position uncertainties Z_d, Z_r). The
controllers here plan their own braking (the NMPC's horizon, CLIKFR's distance-rate row), so
S_s is not added; what they do *not* model is a time ``t_u`` by which the arm and the
obstacle run ahead of the prediction (unknown extra delay, servo lag, perception latency),
and a relative error ``ε`` of the estimated obstacle velocity that grows with the prediction
time ``t_i``. The pad at horizon step i is therefore

.. math:: D_i = d_s + t_u\,\|v_{arm}\| + (t_u + ε\, t_i)\,\|\hat c\|

with ``d_s`` the constant margin (↔ C + Z_d + Z_r), ``‖v_arm‖`` the speed of the capsule's
critical point (↔ v_r), ``‖ĉ‖`` the estimated obstacle speed (↔ v_h).

Why ``‖v_arm‖`` and not the speed *toward* the obstacle (ISO's v_r): a lagging or late
arm trails its commands by ``≈ t_u·ṗ``, which changes the distance by ``−t_u·(n·ṗ)`` (n
from the obstacle to the arm). That is unsafe when the arm moves *away* (``n·ṗ > 0``: it is
still closer than planned, the case measured in ``hrc bench robustness``, a dodging wrist),
so the toward-component is zero exactly when the error hurts; the magnitude bounds both
signs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hrc_avoidance._params import check_numbers

__all__ = ["SeparationPad"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SeparationPad:
    """``D = margin + t_u·‖v_arm‖ + (t_u + ε·t_i)·‖ĉ‖`` (m); see the module docstring.

    Attributes:
        margin_m: d_s, constant surface margin (m).
        time_s: t_u, unmodelled time by which arm and obstacle may run ahead (s).
        velocity_error: ε, relative error of the estimated obstacle speed (0.2 = 20 %).
    """

    margin_m: float = 0.0
    time_s: float = 0.0
    velocity_error: float = 0.0

    def __post_init__(self) -> None:
        check_numbers(self, ("margin_m", "time_s", "velocity_error"))

    @property
    def is_constant(self) -> bool:
        """True when the pad does not depend on any speed (t_u = ε = 0)."""
        return self.time_s == 0.0 and self.velocity_error == 0.0

    def __call__(
        self, arm_speed: ArrayLike, obstacle_speed: ArrayLike, prediction_time: ArrayLike
    ) -> FloatArray:
        """Pad (m), broadcast over ``arm_speed`` (m/s), ``obstacle_speed`` (m/s), ``t_i`` (s)."""
        va = np.asarray(arm_speed, dtype=float)
        vo = np.asarray(obstacle_speed, dtype=float)
        ti = np.maximum(np.asarray(prediction_time, dtype=float), 0.0)
        return self.margin_m + self.time_s * va + (self.time_s + self.velocity_error * ti) * vo
