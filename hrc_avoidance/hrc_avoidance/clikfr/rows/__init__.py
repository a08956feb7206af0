"""CLIKFR row blocks: one class per row type (see :class:`Rows` for the sign convention)."""

from hrc_avoidance.clikfr.rows.base import Rows, StepContext, sigmoid_weight
from hrc_avoidance.clikfr.rows.joint_limit import JointLimitRows
from hrc_avoidance.clikfr.rows.plane import PlaneRows
from hrc_avoidance.clikfr.rows.pose_task import PoseTaskRows
from hrc_avoidance.clikfr.rows.sphere import SphereRows

__all__ = [
    "JointLimitRows",
    "PlaneRows",
    "PoseTaskRows",
    "Rows",
    "SphereRows",
    "StepContext",
    "sigmoid_weight",
]
