"""Every Jacobian agrees with central finite differences at seeded random q, for every model."""

import numpy as np
import pytest
from hrc_kinematics.transforms import so3_log

MODELS = ["elfin5", "elfin5_thesis", "planar3"]
H = 1e-6


def _fd_tool(robot, q):
    J = np.zeros((6, robot.n))
    for i in range(robot.n):
        dq = np.zeros(robot.n)
        dq[i] = H
        Tp, Tm = robot.fk(q + dq), robot.fk(q - dq)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * H)
        J[3:, i] = so3_log(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * H)
    return J


@pytest.mark.parametrize("name", MODELS)
def test_tool_jacobian_matches_finite_differences(robots, rng, name):
    robot = robots[name]
    for _ in range(30):
        q = robot.random_q(rng)
        np.testing.assert_allclose(robot.jacobian(q), _fd_tool(robot, q), atol=1e-7)


@pytest.mark.parametrize("name", MODELS)
def test_point_jacobian_of_a_point_rigid_on_any_frame_matches_finite_differences(
    robots, rng, name
):
    robot = robots[name]
    for _ in range(10):
        q = robot.random_q(rng)
        for link in range(robot.n + 2):
            local = np.append(rng.uniform(-0.3, 0.3, size=3), 1.0)
            p = (robot.fk_all(q)[link] @ local)[:3]
            J = robot.point_jacobian(q, link, p)
            fd = np.zeros((3, robot.n))
            for i in range(robot.n):
                dq = np.zeros(robot.n)
                dq[i] = H
                fd[:, i] = ((robot.fk_all(q + dq)[link] - robot.fk_all(q - dq)[link]) @ local)[
                    :3
                ] / (2 * H)
            np.testing.assert_allclose(J, fd, atol=1e-7)
            assert np.all(J[:, min(link, robot.n) :] == 0.0)


@pytest.mark.parametrize("name", MODELS)
def test_capsule_point_jacobian_matches_the_motion_of_points_on_the_capsule(robots, rng, name):
    robot = robots[name]
    for _ in range(10):
        q = robot.random_q(rng)
        st = robot.state(q)
        for c in range(len(robot.capsules)):
            t = rng.uniform()
            seg = st.capsule_segments[c]
            J = st.capsule_point_jacobian(c, seg[0] + t * (seg[1] - seg[0]))
            fd = np.zeros((3, robot.n))
            for i in range(robot.n):
                dq = np.zeros(robot.n)
                dq[i] = H
                sp, sm = robot.capsule_segments(q + dq)[c], robot.capsule_segments(q - dq)[c]
                fd[:, i] = ((sp[0] + t * (sp[1] - sp[0])) - (sm[0] + t * (sm[1] - sm[0]))) / (
                    2 * H
                )
            np.testing.assert_allclose(J, fd, atol=1e-7)


def test_planar3_moves_only_in_its_task_space(robots, rng):
    robot = robots["planar3"]
    assert robot.task_space == (0, 1, 5)
    J = robot.jacobian(robot.random_q(rng))
    np.testing.assert_allclose(J[[2, 3, 4]], 0.0, atol=1e-15)
    assert robot.task_jacobian(np.zeros(3)).shape == (3, 3)


def test_batched_point_jacobians_equal_single_calls(robots, rng):
    robot = robots["elfin5"]
    st = robot.state(robot.random_q(rng))
    links = np.array([2, 3, 7])
    pts = rng.normal(size=(3, 3))
    batch = st.point_jacobians(links, pts)
    for k in range(3):
        np.testing.assert_array_equal(batch[k], st.point_jacobian(int(links[k]), pts[k]))


def test_point_jacobians_accept_one_link_for_many_points(robots, rng):
    st = robots["elfin5"].state(np.zeros(6))
    pts = rng.normal(size=(4, 3))
    batch = st.point_jacobians(3, pts)
    assert batch.shape == (4, 3, 6)
    np.testing.assert_array_equal(batch[2], st.point_jacobian(3, pts[2]))
