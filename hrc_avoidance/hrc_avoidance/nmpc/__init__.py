"""Real-time NMPC collision avoidance (thesis 4.5) with CasADi: lifted SQP-RTI + DAQP.

``make_nmpc(robot, params, period, delay)`` is the factory the controller registry uses.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hrc_avoidance.nmpc.controller import NmpcController
from hrc_avoidance.nmpc.errors import InvalidNmpcParameter, NmpcError
from hrc_avoidance.nmpc.params import NmpcParams
from hrc_avoidance.nmpc.problem import NmpcProblem, ProblemData, QpResult
from hrc_avoidance.nmpc.symbolic import Chain

__all__ = [
    "Chain",
    "InvalidNmpcParameter",
    "NmpcController",
    "NmpcError",
    "NmpcParams",
    "NmpcProblem",
    "ProblemData",
    "QpResult",
    "make_nmpc",
]


def make_nmpc(
    robot: Any, params: Mapping[str, Any] | None, period: float, delay: int
) -> NmpcController:
    """Build an :class:`NmpcController` from a parameter mapping (registry factory).

    ``period`` and ``delay`` come from the scenario; a ``horizon`` default depends on the
    robot (thesis: N_p = 9 for the Elfin 5, 4 for the planar arm).
    """
    raw = dict(params or {})
    limits = raw.pop("joint_limits", None)  # the runner passes the scenario's arm limits
    raw.setdefault("period_s", float(period))
    raw.setdefault("delay_steps", int(delay))
    raw.setdefault("horizon", 9 if getattr(robot, "n", 6) >= 6 else 4)
    return NmpcController(robot, NmpcParams.from_mapping(raw), limits=limits)
