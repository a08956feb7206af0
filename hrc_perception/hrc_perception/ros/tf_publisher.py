"""tf_publisher: the arm's links from ``/joint_states`` on ``/tf``, the camera on ``/tf_static``.

A small robot_state_publisher for the venv (there is no robot_state_publisher wheel): each
joint state gives the pose of every link of the robot model (``hrc_kinematics``, the same FK
the controllers use, so RViz shows what avoidance computes) as parent → child transforms
base → link1 → … → link6 → tool. The camera's transform, base → ``camera_frame``, is the
perception config's ``extrinsic`` (``p_base = T @ p_cam``), published once, latched
(transient local) on ``/tf_static``.

On a real install with realsense2_camera, the driver publishes its own camera_link →
optical-frame transforms: set ``camera_frame`` to ``camera_link`` and an extrinsic of that
frame, so the tree stays one tree.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3
from hrc_ros.conversions import joint_state_to_arrays
from hrc_ros.errors import MessageError, ParameterError
from hrc_ros.params import Param, declare_params, in_range
from hrc_ros.spin import run_node
from rclpy.node import Node
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from hrc_kinematics import load_robot
from hrc_perception.config import PerceptionConfig, load_config
from hrc_perception.errors import PerceptionError
from hrc_ros import topics
from tf2_msgs.msg import TFMessage

PARAMS = (
    Param("robot", "elfin5", "Robot model name or file.", read_only=True),
    Param("config", "", "Perception preset or YAML whose extrinsic places the camera "
          "(empty: no camera transform).", read_only=True),
    Param("camera_frame", "camera_color_optical_frame", "Child frame of the camera transform.",
          read_only=True),
    Param("max_rate_hz", 60.0, "Publish /tf at most this often (joint states may come at "
          "250 Hz).", in_range(1.0, 1000.0), read_only=True),
)  # fmt: skip


def transform_msg(T: np.ndarray, parent: str, child: str, stamp: Time) -> TransformStamped:
    """4×4 pose of ``child`` in ``parent`` → TransformStamped."""
    x, y, z, w = Rotation.from_matrix(np.asarray(T)[:3, :3]).as_quat()
    return TransformStamped(
        header=Header(frame_id=parent, stamp=stamp),
        child_frame_id=child,
        transform=Transform(
            translation=Vector3(x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
            rotation=Quaternion(x=float(x), y=float(y), z=float(z), w=float(w)),
        ),
    )


def link_transforms(
    poses: np.ndarray, frames: Sequence[str], stamp: Time
) -> list[TransformStamped]:
    """(n, 4, 4) frame poses in the base frame → parent → child transforms along the chain."""
    return [
        transform_msg(np.linalg.solve(poses[i - 1], poses[i]), frames[i - 1], frames[i], stamp)
        for i in range(1, len(frames))
    ]


class TfPublisher(Node):
    """The robot model's links on /tf, the camera extrinsic on /tf_static."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("tf_publisher", **node_kwargs)
        self.p = declare_params(self, PARAMS)
        self.robot = load_robot(self.p["robot"])
        self.names = list(self.robot.joint_names)
        self.frames = list(self.robot.frame_names)
        self.min_dt = 1.0 / self.p["max_rate_hz"]
        self.last = -np.inf
        self.published = self.dropped = 0
        self.pub_tf = self.create_publisher(TFMessage, topics.TF, 10)
        self.pub_static = self.create_publisher(TFMessage, topics.TF_STATIC, topics.STATIC_QOS)
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_js,
                                 topics.COMMAND_QOS)  # fmt: skip
        if self.p["config"]:
            try:
                cfg: PerceptionConfig = load_config(self.p["config"])
            except PerceptionError as exc:
                raise ParameterError(self.get_name(), [f"config: {exc}"]) from None
            if cfg.base_frame != self.robot.base_frame:
                raise ParameterError(self.get_name(), [
                    f"config: base_frame {cfg.base_frame!r} is not the robot's "
                    f"{self.robot.base_frame!r}"])  # fmt: skip
            stamp = self.get_clock().now().to_msg()
            self.pub_static.publish(TFMessage(transforms=[
                transform_msg(cfg.extrinsic, cfg.base_frame, self.p["camera_frame"], stamp)]))  # fmt: skip

    def _on_js(self, msg: JointState) -> None:
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        if t - self.last < self.min_dt:
            return
        try:
            q, _ = joint_state_to_arrays(msg, self.names)
        except MessageError as exc:
            self.dropped += 1
            self.get_logger().warning(f"dropped joint state: {exc}", throttle_duration_sec=1.0)
            return
        self.last = t
        poses = self.robot.fk_all(q)
        self.pub_tf.publish(TFMessage(transforms=link_transforms(poses, self.frames,
                                                                 msg.header.stamp)))  # fmt: skip
        self.published += 1


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run hrc_perception tf_publisher``)."""
    return run_node(TfPublisher, args, fatal=(ParameterError,), fatal_code=2)


if __name__ == "__main__":
    sys.exit(main())
