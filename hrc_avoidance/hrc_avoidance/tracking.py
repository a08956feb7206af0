"""Plain closed-loop tracking, no avoidance rows: the ``--controller none`` baseline (4.42).

``q̇ = (JᵀJ + λI)⁻¹ Jᵀ (K e + ẋ_d)``, limited and integrated exactly like CLIKFR (same
delay compensation and command limits), so a scenario that this controller drives into an
obstacle is dangerous because of the obstacle, not because of the tracking.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from hrc_kinematics.obstacles import HumanModel

from hrc_avoidance._params import known_kwargs
from hrc_avoidance.clikfr.limits import limit_command, scale_velocity_change
from hrc_avoidance.clikfr.params import CLIKFRParams
from hrc_avoidance.clikfr.rows.base import StepContext
from hrc_avoidance.clikfr.rows.pose_task import PoseTaskRows
from hrc_avoidance.clikfr.solve import solve_weighted_dls
from hrc_avoidance.interface import ArmState, Command, Mode, Reference

__all__ = ["TrackingController", "TrackingParams"]

_EMPTY = np.zeros((0, 3))


@dataclass(frozen=True)
class TrackingParams:
    """Damping λ, gains K (1/s), feed-forward, delay compensation, limit mode (as CLIKFR)."""

    damping: float = CLIKFRParams.damping
    gain_position: float = CLIKFRParams.gain_position
    gain_orientation: float = CLIKFRParams.gain_orientation
    feedforward: bool = True
    delay_compensation: bool = True
    limit_mode: str = "box"

    def __post_init__(self) -> None:
        # Same ranges as CLIKFR: reuse its validation.
        CLIKFRParams(
            damping=self.damping,
            gain_position=self.gain_position,
            gain_orientation=self.gain_orientation,
            feedforward=self.feedforward,
            delay_compensation=self.delay_compensation,
            limit_mode=self.limit_mode,
        )

    @classmethod
    def from_mapping(cls, raw: Mapping[str, Any]) -> TrackingParams:
        """Build from a scenario's ``controller.none`` mapping (unknown keys are errors)."""
        return cls(**known_kwargs(cls, raw, "tracking"))


class TrackingController:
    """Closed-loop inverse kinematics tracking of the reference, blind to obstacles."""

    name = "none"

    def __init__(
        self,
        robot: Any,
        params: TrackingParams | None = None,
        *,
        period: float = 1.0 / 30.0,
        delay_samples: int = 0,
        joint_limits: Any = None,
    ) -> None:
        self.params = params or TrackingParams()
        self.robot = robot
        self.period = float(period)
        self.delay_samples = int(delay_samples)
        lim = joint_limits if joint_limits is not None else robot.limits
        self._lim = tuple(
            np.array(getattr(lim, k), dtype=float)
            for k in ("lower", "upper", "velocity", "acceleration")
        )
        self._rows = PoseTaskRows(
            self.params.gain_position, self.params.gain_orientation, self.params.feedforward
        )
        self._A = np.zeros((6, robot.n))
        self._b = np.zeros(6)
        self._w = np.zeros(6)
        self._act = np.zeros(6)
        self._eq = np.zeros(6, dtype=bool)
        self._q_cmd = np.zeros(robot.n)
        self._dq_cmd = np.zeros(robot.n)

    def reset(self, state: ArmState) -> None:
        """Start from the measured state at rest."""
        self._q_cmd = np.array(state.q, dtype=float)
        self._dq_cmd = np.zeros_like(self._q_cmd)

    def step(self, state: ArmState, obstacles: HumanModel, reference: Reference) -> Command:
        """Track the reference; ``obstacles`` are ignored."""
        p, T = self.params, self.period
        if p.delay_compensation:
            q_e, dq_prev, t_e = self._q_cmd, self._dq_cmd, state.t + self.delay_samples * T
        else:
            q_e, dq_prev, t_e = np.asarray(state.q, float), np.asarray(state.dq, float), state.t
        ref = reference.sample(t_e)
        lower, upper, vmax, amax = self._lim
        ctx = StepContext(
            q=q_e,
            kin=self.robot.state(q_e),
            seg_a=_EMPTY,
            seg_b=_EMPTY,
            cap_radii=np.zeros(0),
            cap_links=np.zeros(0, dtype=np.int64),
            centers=_EMPTY,
            sphere_radii=np.zeros(0),
            sphere_vel=_EMPTY,
            planes=(),
            dq_prev=dq_prev,
            lower=lower,
            upper=upper,
            pose_des=ref.pose,
            twist_des=ref.twist,
        )
        self._rows.fill(ctx, self._A, self._b, self._w, self._act)
        lo = hi = None
        if p.limit_mode == "box":
            lo = np.maximum(dq_prev - amax * T, -vmax)
            hi = np.minimum(dq_prev + amax * T, vmax)
        dq = solve_weighted_dls(self._A, self._b, self._w, self._eq, p.damping, lo=lo, hi=hi).dq
        if p.limit_mode == "scale":
            dq = scale_velocity_change(dq, dq_prev, vmax, amax, T)
        q_cmd, dq_cmd = limit_command(q_e, dq, dq_prev, lower, upper, vmax, amax, T)
        self._q_cmd, self._dq_cmd = q_cmd, dq_cmd
        return Command(q=q_cmd.copy(), dq=dq_cmd.copy(), mode=Mode.FULL_POSE)
