"""Errors of the avoidance ROS layer (rooted in :class:`hrc_perception.ros.errors.MessageError`)."""

from __future__ import annotations

from hrc_perception.ros.errors import MessageError

__all__ = ["JointStateMessageError", "MessageError", "PoseMessageError"]


class JointStateMessageError(MessageError):
    """A JointState with missing/duplicate joint names, wrong lengths or non-finite values."""

    msg_type = "sensor_msgs/JointState"


class PoseMessageError(MessageError):
    """A PoseStamped with a wrong frame, non-finite values or a zero quaternion."""

    msg_type = "geometry_msgs/PoseStamped"
