"""Tool pose tracking rows (thesis 4.41–4.42, 4.47 first block, 4.51–4.53)."""

from __future__ import annotations

import numpy as np
from hrc_kinematics.trajectory import pose_error

from hrc_avoidance.clikfr.rows.base import FloatArray, Rows, StepContext

__all__ = ["PoseTaskRows"]


class PoseTaskRows(Rows):
    r"""Closed-loop pose tracking: ``J q̇ = K e + ẋ_d`` (6 rows, equality).

    .. math:: \begin{bmatrix} J_v \\ J_\omega \end{bmatrix} \dot q
              = \begin{bmatrix} K_p e_p + v_d \\ K_o e_o + \omega_d \end{bmatrix}

    ``e = [p_d − p; log(R_d Rᵀ)]`` (m, rad). With ``ctx.drop_orientation`` the three
    orientation rows get ``dropped_orientation_weight`` (thesis: 0; position-only law 4.51–4.53).

    Attributes:
        gain_position, gain_orientation: K (1/s); ``K·T < 1`` keeps the discrete loop stable.
        feedforward: include ẋ_d.
        feedback_limits: caps on ‖K_p e_p‖ (m/s) and ‖K_o e_o‖ (rad/s), 0 = none.
    """

    size = 6
    one_sided = False
    names = ("vx", "vy", "vz", "wx", "wy", "wz")

    def __init__(
        self,
        gain_position: float,
        gain_orientation: float,
        feedforward: bool = True,
        dropped_orientation_weight: float = 0.0,
        feedback_limits: tuple[float, float] = (0.0, 0.0),
        dropped_orientation_weight_ahead: float | None = None,
        feedback_speed_near: float | None = None,
    ) -> None:
        self.gain = np.array([gain_position] * 3 + [gain_orientation] * 3)
        self.feedback_limits = feedback_limits
        self.feedback_speed_near = (
            feedback_limits[0] if feedback_speed_near is None else feedback_speed_near
        )
        self.feedforward = feedforward
        self.dropped_orientation_weight = dropped_orientation_weight
        self.dropped_orientation_weight_ahead = (
            dropped_orientation_weight
            if dropped_orientation_weight_ahead is None
            else dropped_orientation_weight_ahead
        )

    def fill(
        self, ctx: StepContext, A: FloatArray, b: FloatArray, w: FloatArray, act: FloatArray
    ) -> None:
        """Rows from the tool Jacobian and the pose error at ``ctx.q``."""
        A[:] = ctx.kin.jacobian
        e = pose_error(ctx.pose_des, ctx.kin.tool)
        b[:] = self.gain * e
        caps = (
            self.feedback_speed_near if ctx.obstacles_near else self.feedback_limits[0],
            self.feedback_limits[1],
        )
        for blk, cap in zip((slice(0, 3), slice(3, 6)), caps, strict=True):
            size = float(np.linalg.norm(b[blk]))
            if cap > 0.0 and size > cap:
                b[blk] *= cap / size
        if self.feedforward:
            b += ctx.twist_des
        w[:3] = 1.0
        if not ctx.drop_orientation:
            w[3:] = 1.0
        elif ctx.drop_ahead_only:  # only looked-ahead rows made the switch: keep the wrist
            w[3:] = self.dropped_orientation_weight_ahead
        else:
            w[3:] = self.dropped_orientation_weight
        act[:] = 0.0
