"""The one door every controller offers: ``controller.step(state, obstacles, reference)``.

CLIKFR, NMPC and the plain tracking baseline implement :class:`Controller`; the offline
scenario runner (hrc_sim), the ROS avoidance node and the benchmarks call only this. No ROS
import here or in any controller.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, Protocol

import numpy as np
from hrc_kinematics.obstacles import HumanModel
from hrc_kinematics.trajectory import PoseSample
from numpy.typing import NDArray

__all__ = ["ArmState", "Command", "Controller", "Mode", "PoseSample", "Reference"]

FloatArray = NDArray[np.float64]


class Mode(StrEnum):
    """What the controller is doing (reported in AvoidanceStatus)."""

    FULL_POSE = "full_pose"  # position + orientation rows
    POSITION_ONLY = "position_only"  # orientation dropped by functional redundancy (4.51–4.53)
    STOPPING = "stopping"  # decelerating within limits (stale model, fallback)
    STOPPED = "stopped"


@dataclass(frozen=True)
class ArmState:
    """Measured joint state of the arm at time ``t`` (rad, rad/s, s)."""

    q: FloatArray
    dq: FloatArray
    t: float


class Reference(Protocol):
    """A tool-pose reference that can be sampled at any time (e.g. LSPB along a line)."""

    @property
    def duration(self) -> float:
        """Time (s) at which the reference reaches its goal."""
        ...

    @property
    def goal(self) -> FloatArray:
        """Final tool pose (4×4)."""
        ...

    def sample(self, t: float) -> PoseSample:
        """Pose and twist at time ``t`` (clamped to [0, duration])."""
        ...


@dataclass(frozen=True)
class Command:
    """Joint command for the next period: positions and velocities (rad, rad/s).

    ``info`` carries controller-specific diagnostics (active rows, weights, residuals, solver
    status); it is for logging, never for control.
    """

    q: FloatArray
    dq: FloatArray
    mode: Mode = Mode.FULL_POSE
    min_distance: float = float("inf")
    closest_link: str = ""
    solve_time_s: float = 0.0
    fallbacks: int = 0
    active: tuple[str, ...] = ()
    info: dict[str, Any] = field(default_factory=dict)


class Controller(Protocol):
    """A joint-space avoidance controller stepping at a fixed period."""

    name: str
    period: float

    def reset(self, state: ArmState) -> None:
        """Forget internal state and start from ``state`` (e.g. clear warm starts, delay buffer)."""
        ...

    def step(self, state: ArmState, obstacles: HumanModel, reference: Reference) -> Command:
        """One control period: measured state + obstacles + reference → next joint command."""
        ...
