"""Topic names and QoS profiles of the hrc graph: one place, so nodes, launch and tests agree.

Names are relative: without a namespace they resolve to ``/joint_states``, ``/hrc/...``; with
``-r __ns:=/robot2`` a node's topics move with it (two robots, two graphs). Bags record the
resolved names (:func:`absolute`).
"""

from __future__ import annotations

from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

__all__ = [
    "CLOUD",
    "CLOUD_QOS",
    "COMMAND_QOS",
    "GOAL",
    "HUMAN_MODEL",
    "JOINT_COMMAND",
    "JOINT_STATES",
    "MARKERS_ARM",
    "MARKERS_HUMAN",
    "STATUS",
    "absolute",
]

CLOUD = "camera/camera/depth/color/points"  # realsense2_camera's default (camera/camera ns)
HUMAN_MODEL = "hrc/human_model"
JOINT_COMMAND = "hrc/joint_command"
JOINT_STATES = "joint_states"
GOAL = "hrc/goal"
STATUS = "hrc/status"
MARKERS_ARM = "hrc/markers/arm"
MARKERS_HUMAN = "hrc/markers/human"

# Only the newest camera frame (sensor-data reliability/durability, depth 1): while one frame is
# processed older ones are overwritten rather than queued.
CLOUD_QOS = QoSProfile(depth=1, reliability=qos_profile_sensor_data.reliability,
                       durability=qos_profile_sensor_data.durability)  # fmt: skip
# Joint commands and joint states: reliable, only the newest (a servo samples the newest).
COMMAND_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)


def absolute(name: str, namespace: str = "/") -> str:
    """The resolved name of relative topic ``name`` in ``namespace`` (as a bag records it)."""
    return namespace.rstrip("/") + "/" + name.lstrip("/")
