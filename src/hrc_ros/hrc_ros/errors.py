"""Errors of the ROS layers: a received message that cannot be converted (logged and dropped).

:class:`MessageError` is the one root for the ROS shells of every hrc package (they subclass
it), so a node catches one type around its conversions.
"""

from __future__ import annotations

__all__ = [
    "HumanModelMessageError",
    "JointStateMessageError",
    "MessageError",
    "ParameterError",
    "PointCloudMessageError",
    "TrajectoryMessageError",
]


class MessageError(ValueError):
    """A ROS message that is malformed or inconsistent; carries the topic-level reason.

    Attributes:
        msg_type: ROS type name of the offending message, e.g. ``sensor_msgs/PointCloud2``.
        reason: what is wrong with it.
    """

    msg_type = "message"

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(f"{self.msg_type}: {reason}")

    def __reduce__(self) -> tuple[type, tuple[str]]:  # picklable across processes
        return type(self), (self.reason,)


class PointCloudMessageError(MessageError):
    """A PointCloud2 without float32 x/y/z, with a wrong size, or no finite point."""

    msg_type = "sensor_msgs/PointCloud2"


class HumanModelMessageError(MessageError):
    """An hrc_interfaces/HumanModel with non-finite, negative or inconsistent fields."""

    msg_type = "hrc_interfaces/HumanModel"


class JointStateMessageError(MessageError):
    """A JointState with missing/duplicate joint names, wrong lengths or non-finite values."""

    msg_type = "sensor_msgs/JointState"


class TrajectoryMessageError(MessageError):
    """A JointTrajectory / Float64MultiArray command the arm cannot take."""

    msg_type = "trajectory_msgs/JointTrajectory"


class ParameterError(ValueError):
    """A node parameter (from a params file or the command line) is out of range.

    Attributes:
        node: the node's name.
        problems: one ``"name: reason"`` entry per bad parameter.
    """

    def __init__(self, node: str, problems: list[str]) -> None:
        self.node = node
        self.problems = problems
        super().__init__(f"node {node}: bad parameters: " + "; ".join(problems))

    def __reduce__(self) -> tuple[type, tuple[str, list[str]]]:  # picklable across processes
        return type(self), (self.node, self.problems)
