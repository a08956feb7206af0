"""TF: the arm's links from /joint_states on /tf, the camera extrinsic latched on /tf_static."""

from __future__ import annotations

import time
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hrc_perception.config import load_config
from hrc_perception.ros.tf_publisher import TfPublisher, link_transforms
from hrc_ros.conversions import joint_command_to_msg
from hrc_ros.spin import make_executor
from hrc_ros.stamps import sec_to_stamp
from rclpy.node import Node
from rclpy.parameter import Parameter
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState

from hrc_kinematics import load_robot
from hrc_ros import topics
from tf2_msgs.msg import TFMessage

pytestmark = pytest.mark.ros

CONFIG = Path(str(resources.files("hrc_bringup") / "config" / "perception_synthetic.yaml"))


def _matrix(tf) -> np.ndarray:
    T = np.eye(4)
    r, p = tf.transform.rotation, tf.transform.translation
    T[:3, :3] = Rotation.from_quat([r.x, r.y, r.z, r.w]).as_matrix()
    T[:3, 3] = [p.x, p.y, p.z]
    return T


def test_chained_link_transforms_give_back_the_fk_of_every_frame():
    robot = load_robot("elfin5")
    q = robot.random_q(np.random.default_rng(0))
    poses = robot.fk_all(q)
    tfs = link_transforms(poses, robot.frame_names, sec_to_stamp(1.0))
    assert [t.header.frame_id for t in tfs] == list(robot.frame_names[:-1])
    T = np.eye(4)
    for k, t in enumerate(tfs, start=1):
        T = T @ _matrix(t)
        np.testing.assert_allclose(T, poses[k], atol=1e-9)


def test_the_node_publishes_links_on_tf_and_the_camera_on_tf_static(ros_context):
    robot = load_robot("elfin5")
    tf_node = TfPublisher(context=ros_context, parameter_overrides=[
        Parameter("config", value=str(CONFIG))])  # fmt: skip
    probe = Node("probe", context=ros_context)
    dyn: list[TFMessage] = []
    static: list[TFMessage] = []
    probe.create_subscription(TFMessage, topics.TF, dyn.append, 10)
    # Subscribed after the node published: transient local hands it over anyway.
    probe.create_subscription(TFMessage, topics.TF_STATIC, static.append, topics.STATIC_QOS)
    pub = probe.create_publisher(JointState, topics.JOINT_STATES, topics.COMMAND_QOS)
    ex = make_executor(context=ros_context)
    for n in (tf_node, probe):
        ex.add_node(n)
    q = np.array([0.3, -0.5, 1.0, 0.2, 0.9, -0.4])
    try:
        end, k = time.monotonic() + 15.0, 0
        while time.monotonic() < end and not (dyn and static):
            k += 1
            pub.publish(joint_command_to_msg(robot.joint_names, q, np.zeros(6),
                                             sec_to_stamp(100.0 + k)))  # fmt: skip
            for _ in range(5):
                ex.spin_once(timeout_sec=0.01)
        assert dyn and static
        (cam,) = static[0].transforms
        cfg = load_config(CONFIG)
        assert (cam.header.frame_id, cam.child_frame_id) == (
            "elfin_base_link", "camera_color_optical_frame")  # fmt: skip
        np.testing.assert_allclose(_matrix(cam), cfg.extrinsic, atol=1e-7)
        tfs = dyn[-1].transforms
        assert [t.child_frame_id for t in tfs] == list(robot.frame_names[1:])
        T = np.eye(4)
        for t in tfs:
            T = T @ _matrix(t)
        np.testing.assert_allclose(T, robot.fk_all(q)[-1], atol=1e-7)
    finally:
        ex.shutdown(timeout_sec=1.0)
        tf_node.destroy_node()
        probe.destroy_node()


def test_perception_drops_clouds_of_another_frame_than_its_extrinsic(ros_context):
    from hrc_perception.ros.perception_node import PerceptionNode
    from hrc_ros.conversions import arrays_to_pointcloud2

    node = PerceptionNode(context=ros_context, parameter_overrides=[
        Parameter("config", value=str(CONFIG)),
        Parameter("camera_frame", value="camera_color_optical_frame")])  # fmt: skip
    try:
        xyz = np.random.default_rng(0).uniform(-1, 1, (50, 3)).astype(np.float32)
        stamp = node.get_clock().now().to_msg()
        node._on_cloud(arrays_to_pointcloud2(xyz, frame_id="camera_link", stamp=stamp), 0.0, 0.0)
        assert (node.dropped, node.frames) == (1, 0)
        node._on_cloud(arrays_to_pointcloud2(xyz, frame_id="camera_color_optical_frame",
                                             stamp=stamp), 0.0, 0.0)  # fmt: skip
        assert (node.dropped, node.frames) == (1, 1)
    finally:
        node.destroy_node()
