"""CLIKFR collision avoidance (thesis 4.2–4.4, Algorithm 4.1): rows, solver, controller."""

from hrc_avoidance.clikfr.controller import CLIKFR
from hrc_avoidance.clikfr.params import CLIKFRParams, ObstacleVelocityTerm, RowForm
from hrc_avoidance.clikfr.rows import (
    JointLimitRows,
    PlaneRows,
    PoseTaskRows,
    Rows,
    SphereRows,
    StepContext,
    sigmoid_weight,
)
from hrc_avoidance.clikfr.solve import SolveResult, solve_weighted_dls

__all__ = [
    "CLIKFR",
    "CLIKFRParams",
    "JointLimitRows",
    "ObstacleVelocityTerm",
    "PlaneRows",
    "PoseTaskRows",
    "RowForm",
    "Rows",
    "SolveResult",
    "SphereRows",
    "StepContext",
    "sigmoid_weight",
    "solve_weighted_dls",
]
