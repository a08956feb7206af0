"""Forward kinematics of elfin5 agrees with an independent evaluation of the vendor URDF."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hrc_kinematics import load_robot


def _urdf_fk(path, q):
    """Independent URDF evaluation: walk the XML, compose origin·Rot(axis, q) with scipy."""
    root = ET.parse(path).getroot()
    by_parent = {}
    for j in root.findall("joint"):
        by_parent.setdefault(j.find("parent").get("link"), []).append(j)
    poses = {"world": np.eye(4)}
    stack = ["world"]
    k = 0
    order = []
    while stack:
        link = stack.pop()
        for j in by_parent.get(link, []):
            o = j.find("origin")
            T = np.eye(4)
            T[:3, :3] = Rotation.from_euler(
                "xyz", [float(v) for v in o.get("rpy").split()]
            ).as_matrix()
            T[:3, 3] = [float(v) for v in o.get("xyz").split()]
            M = poses[link] @ T
            if j.get("type") == "revolute":
                axis = np.array([float(v) for v in j.find("axis").get("xyz").split()])
                R = np.eye(4)
                idx = int(j.get("name")[-1]) - 1
                R[:3, :3] = Rotation.from_rotvec(axis * q[idx]).as_matrix()
                M = M @ R
                order.append(j.find("child").get("link"))
                k += 1
            child = j.find("child").get("link")
            poses[child] = M
            stack.append(child)
    return poses


def test_elfin5_yaml_fk_matches_independent_urdf_evaluation_at_random_q(
    robots, elfin5_urdf_path, rng
):
    robot = robots["elfin5"]
    flange = np.eye(4)
    flange[2, 3] = 0.1565
    gripper = np.eye(4)
    gripper[2, 3] = 0.1
    for _ in range(150):
        q = robot.random_q(rng)
        poses = _urdf_fk(elfin5_urdf_path, q)
        frames = robot.fk_all(q)
        for i in range(1, 7):
            np.testing.assert_allclose(frames[i], poses[f"elfin_link{i}"], atol=1e-9, rtol=0)
        np.testing.assert_allclose(frames[7], poses["elfin_end_link"] @ gripper, atol=1e-9, rtol=0)
        np.testing.assert_allclose(frames[6] @ flange, poses["elfin_end_link"], atol=1e-9, rtol=0)


def test_urdf_loader_gives_the_same_fk_as_the_elfin5_yaml(robots, elfin5_urdf_path, rng):
    yaml_robot = robots["elfin5"]
    urdf_robot = load_robot(str(elfin5_urdf_path), base_link="elfin_base_link")
    assert urdf_robot.joint_names == yaml_robot.joint_names
    assert urdf_robot.tool_frame == "elfin_end_link"
    np.testing.assert_allclose(urdf_robot.limits.lower, yaml_robot.limits.lower)
    np.testing.assert_allclose(urdf_robot.limits.upper, yaml_robot.limits.upper)
    np.testing.assert_allclose(urdf_robot.limits.velocity, 1.57)
    gripper = np.eye(4)
    gripper[2, 3] = 0.1
    for _ in range(100):
        q = yaml_robot.random_q(rng)
        a, b = urdf_robot.fk_all(q), yaml_robot.fk_all(q)
        # the YAML keeps the URDF's own numbers (1.5708, 3.1416), so agreement is to rounding
        np.testing.assert_allclose(a[:7], b[:7], atol=1e-9, rtol=0)
        np.testing.assert_allclose(a[7] @ gripper, b[7], atol=1e-9, rtol=0)


def test_urdf_tip_link_selects_the_branch(elfin5_urdf_path):
    robot = load_robot(str(elfin5_urdf_path), tip_link="elfin_dummy_gripper")
    assert robot.tool_frame == "elfin_dummy_gripper"
    np.testing.assert_allclose(robot.tool[:3, 3], [0, -0.0935, 0], atol=1e-12)


def test_elfin5_points_straight_up_at_zero(robots):
    T = robots["elfin5"].fk(np.zeros(6))
    np.testing.assert_allclose(T[:3, 3], [0, 0, 0.22 + 0.38 + 0.42 + 0.1565 + 0.1], atol=2e-5)
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=2e-5)


@pytest.mark.parametrize("name", ["elfin5", "elfin5_thesis", "planar3"])
def test_compiled_state_matches_the_numpy_reference(robots, rng, name):
    from hrc_kinematics.reference import point_jacobian_numpy, state_numpy

    robot = robots[name]
    for _ in range(20):
        q = robot.random_q(rng)
        st = robot.state(q)
        frames, J, axes, origins, segs = state_numpy(robot, q)
        np.testing.assert_allclose(st.frames, frames, atol=1e-12)
        np.testing.assert_allclose(st.jacobian, J, atol=1e-12)
        np.testing.assert_allclose(st.capsule_segments, segs, atol=1e-12)
        p = rng.normal(size=3)
        for link in range(robot.n + 2):
            np.testing.assert_allclose(
                st.point_jacobian(link, p),
                point_jacobian_numpy(axes, origins, link, p),
                atol=1e-12,
            )
