"""Errors of the avoidance ROS layer (rooted in :class:`hrc_ros.errors.MessageError`)."""

from __future__ import annotations

from hrc_ros.errors import MessageError

__all__ = ["PoseMessageError"]


class PoseMessageError(MessageError):
    """A PoseStamped with a wrong frame, non-finite values or a zero quaternion."""

    msg_type = "geometry_msgs/PoseStamped"
