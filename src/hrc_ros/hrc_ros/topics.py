"""Topic names and QoS profiles of the hrc graph: one place, so nodes, launch and tests agree.

Names are relative: without a namespace they resolve to ``/joint_states``, ``/hrc/...``; with
``-r __ns:=/robot2`` a node's topics move with it (two robots, two graphs). Bags record the
resolved names (:func:`absolute`).
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

__all__ = [
    "ARM_FORWARD",
    "ARM_INTERFACES",
    "ARM_JOINT_STATE",
    "ARM_TRAJECTORY",
    "CLOUD",
    "CLOUD_QOS",
    "COMMAND_QOS",
    "ENABLE_STATE",
    "FAULT_STATE",
    "GOAL",
    "HUMAN_MODEL",
    "JOINT_COMMAND",
    "JOINT_STATES",
    "MARKERS_ARM",
    "MARKERS_HUMAN",
    "STATIC_QOS",
    "STATUS",
    "TF",
    "TF_STATIC",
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
TF = "tf"  # tf2_msgs/TFMessage: the arm's links
TF_STATIC = "tf_static"  # the camera → base transform (latched)

# The arm behind an adapter (hrc_avoidance's arm_adapter; hrc_sim's sim_node takes the same).
# Han's Robot's elfin_robot_ros2: a JointTrajectoryController named elfin_arm_controller
# (position command interface, 50 Hz), and the EtherCAT driver's servo/fault flags.
ARM_TRAJECTORY = "elfin_arm_controller/joint_trajectory"  # trajectory_msgs/JointTrajectory
ARM_FORWARD = "forward_position_controller/commands"  # std_msgs/Float64MultiArray (ros2_control)
ARM_JOINT_STATE = "arm/joint_command"  # sensor_msgs/JointState, for a driver that takes it
ENABLE_STATE = "enable_state"  # std_msgs/Bool: servos enabled
FAULT_STATE = "fault_state"  # std_msgs/Bool: a fault is active
ARM_INTERFACES = {
    "joint_trajectory": ARM_TRAJECTORY,
    "forward_position": ARM_FORWARD,
    "joint_state": ARM_JOINT_STATE,
}

# Only the newest camera frame (sensor-data reliability/durability, depth 1): while one frame is
# processed older ones are overwritten rather than queued.
CLOUD_QOS = QoSProfile(depth=1, reliability=qos_profile_sensor_data.reliability,
                       durability=qos_profile_sensor_data.durability)  # fmt: skip
# Joint commands and joint states: reliable, only the newest (a servo samples the newest).
COMMAND_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
# /tf_static as tf2 expects it: reliable, transient local (a late subscriber gets it).
STATIC_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip


def absolute(name: str, namespace: str = "/") -> str:
    """The resolved name of relative topic ``name`` in ``namespace`` (as a bag records it)."""
    return namespace.rstrip("/") + "/" + name.lstrip("/")
