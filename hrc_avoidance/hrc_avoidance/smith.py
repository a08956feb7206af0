r"""Measured-state feedback for controllers that predict the arm from their own commands.

With a τ_d-sample delay (thesis 3.20) CLIKFR and the NMPC take the commands in flight as
the arm's future positions (a Smith predictor's delay-free model). That prediction is exact
for the nominal arm and blind to everything else: after ``reset`` the joint encoders are
never read, so a servo lag or an unknown extra delay is never seen. The classic Smith
predictor closes that gap by feeding back the difference between the measurement and the
*delayed* model output:

.. math:: e_k = q_{m}(k) − u_{k−1−τ_d},\qquad
          \hat d_k = \hat d_{k−1} + β\,(e_k − \hat d_{k−1}),\quad β = 1 − e^{−T/τ_f}

``u_{k−1−τ_d}`` is the command the model says the arm has reached at sample k (the start
configuration before the first ones land). The controller then plans from its prediction
plus the offset, ``x = u_{k−1} + \hat d`` (where the arm will be when the next command
lands), and sends ``x_1 − \hat d`` (an output-disturbance model: the command that puts the
*actual* arm at x_1). Components with ``|e| ≤`` a dead band (1e-9 rad: far below any
encoder, far above round-off) count as 0, so with an exact arm ``\hat d ≡ 0`` and the
controller's commands are bit-identical to running without feedback.

Tracking sees the offset or not (``feedback_tracking``). The classic Smith predictor lets
it: the pose error is then that of the actual arm, and the controller leads its commands
by the lag. Measured on ``elfin5_dynamic_headon`` with a 50 ms lag (300 mm/s) that loop
oscillates near the goal (NMPC: joint 4 reverses 20 times instead of 8, 0.9 s from 5 mm
to 1 mm instead of 0.07 s; normalized time 1.34 → 1.62, separation 85 → 67 mm). By default
the reference is shifted by the offset's effect on the tool (:func:`reference_shift`), so
the safety rows see the actual arm while the tracking loop stays the nominal one.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hrc_avoidance.errors import InvalidParameter

__all__ = ["DEADBAND_RAD", "MeasuredOffset", "reference_shift"]

FloatArray = NDArray[np.float64]

DEADBAND_RAD = 1e-9  # |measured − predicted| at or below this is round-off, not servo error


class MeasuredOffset:
    """Filtered offset between measured joints and the model's delayed commands.

    Attributes:
        delay_samples: τ_d the model assumes.
        period: T (s).
        filter_s: τ_f of the first-order filter on the offset (s); 0 = unfiltered.
        offset: current filtered offset d̂ (rad), zeros after :meth:`reset`.
        error: last raw error e (rad) after the dead band.
    """

    def __init__(self, n: int, delay_samples: int, period: float, filter_s: float = 0.0) -> None:
        if not (math.isfinite(period) and period > 0):
            raise InvalidParameter("period", period, "must be > 0 s")
        if not (math.isfinite(filter_s) and filter_s >= 0):
            raise InvalidParameter("feedback_filter_s", filter_s, "must be finite and ≥ 0 s")
        self.n = int(n)
        self.delay_samples = int(delay_samples)
        self.period = float(period)
        self.filter_s = float(filter_s)
        self.beta = 1.0 if filter_s == 0 else 1.0 - math.exp(-period / filter_s)
        self.offset: FloatArray = np.zeros(self.n)
        self.error: FloatArray = np.zeros(self.n)
        self._history: deque[FloatArray] = deque(maxlen=self.delay_samples + 1)

    def reset(self, q0: ArrayLike) -> None:
        """The arm rests at ``q0``: every command in flight is ``q0``, offset 0."""
        q = np.array(q0, dtype=float).reshape(self.n)
        self._history.clear()
        for _ in range(self.delay_samples + 1):
            self._history.append(q.copy())
        self.offset = np.zeros(self.n)
        self.error = np.zeros(self.n)

    @property
    def predicted(self) -> FloatArray:
        """Where the model says the arm is now: the command of τ_d + 1 steps ago (rad)."""
        return self._history[0].copy()

    def update(self, q_measured: ArrayLike) -> FloatArray:
        """Take this step's joint reading; returns the new filtered offset d̂ (rad)."""
        e = np.asarray(q_measured, dtype=float).reshape(self.n) - self._history[0]
        e[np.abs(e) <= DEADBAND_RAD] = 0.0
        self.error = e
        if np.any(e) or np.any(self.offset):
            self.offset = self.offset + self.beta * (e - self.offset)
        return self.offset

    def record(self, q_command: ArrayLike) -> None:
        """The command sent this step (it reaches the arm τ_d + 1 samples later)."""
        self._history.append(np.array(q_command, dtype=float).reshape(self.n))


def reference_shift(
    pose_actual: ArrayLike, pose_model: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """(Δp (3,), ΔR (3, 3)) that move a reference by the offset's effect on the tool.

    ``p_d + Δp`` and ``ΔR·R_d`` with ``Δp = p_act − p_model``, ``ΔR = R_act R_modelᵀ``: a
    controller that plans the *actual* arm (commands + offset) but tracks this shifted
    reference drives its *commands* to the original one, so the offset reaches the safety
    rows and not the tracking loop (see ``feedback_tracking`` of the controllers).
    """
    Ta = np.asarray(pose_actual, dtype=float)
    Tm = np.asarray(pose_model, dtype=float)
    return Ta[:3, 3] - Tm[:3, 3], Ta[:3, :3] @ Tm[:3, :3].T
