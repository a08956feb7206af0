"""Inverse kinematics: analytic (elfin5, all branches) and numeric DLS (elfin5_thesis, planar3)."""

import numpy as np
import pytest
from hrc_kinematics.trajectory import pose_error
from hrc_kinematics.transforms import homogeneous, rot_z

from hrc_kinematics import KinematicsError, UnsupportedChain


def _err(robot, T, q):
    e = pose_error(T, robot.fk(q))
    return np.linalg.norm(e[:3]), np.linalg.norm(e[3:])


def test_elfin5_analytic_ik_round_trips_1000_random_poses_on_every_branch(robots, rng):
    robot = robots["elfin5"]
    assert robot.has_analytic_ik
    counts = []
    for _ in range(1000):
        q = robot.random_q(rng)
        T = robot.fk(q)
        sols = robot.ik_all(T)
        counts.append(len(sols))
        assert any(np.abs(s - q).max() < 1e-7 for s in sols), (
            "the generating q is among the branches"
        )
        for s in sols:
            assert robot.limits.within(s)
            ep, er = _err(robot, T, s)
            assert ep <= 1e-9 and er <= 1e-9
    assert max(counts) == 8  # shoulder × elbow × wrist
    assert np.mean(counts) > 4


def test_elfin5_ik_picks_the_branch_nearest_the_seed(robots, rng):
    robot = robots["elfin5"]
    for _ in range(50):
        q = robot.random_q(rng)
        res = robot.ik(robot.fk(q), q_seed=q + rng.normal(scale=0.05, size=6))
        assert res.success and res.method == "analytic"
        np.testing.assert_allclose(res.q, q, atol=1e-7)


def test_elfin5_ik_reports_unreachable_poses_honestly(robots):
    robot = robots["elfin5"]
    T = homogeneous(p=[2.0, 0.0, 0.5])  # beyond the 1.06 m reach
    res = robot.ik(T)
    assert not res.success and res.q is None
    assert robot.ik_all(T) == []


def test_elfin5_ik_drops_branches_outside_joint_limits(robots):
    robot = robots["elfin5"]
    # the arm folded back on itself: q3 = ±180° is outside ±149.5°, so that branch must go
    for s in robot.ik_all(robot.fk(np.array([0.3, 0.5, 2.5, 0.2, 1.0, -0.4]))):
        assert robot.limits.within(s)


def test_numeric_ik_round_trips_200_random_poses(robots, rng):
    for name, count in (("elfin5_thesis", 120), ("planar3", 100)):
        robot = robots[name]
        assert not robot.has_analytic_ik
        ok = 0
        for _ in range(count):
            q = robot.random_q(rng)
            T = robot.fk(q)
            res = robot.ik(T)
            assert res.method == "numeric"
            if res.success:
                ok += 1
                assert robot.limits.within(res.q)
                ep, er = _err(robot, T, res.q)
                assert ep <= 1e-9 and er <= 1e-9
            else:
                assert res.q is None
        assert ok >= 0.95 * count, f"{name}: {ok}/{count}"


def test_numeric_ik_converges_from_a_nearby_seed(robots, rng):
    robot = robots["elfin5_thesis"]
    for _ in range(30):
        q = robot.random_q(rng, margin=0.2)
        res = robot.ik(robot.fk(q), q_seed=q + rng.normal(scale=0.1, size=6), restarts=0)
        assert res.success, res.message


def test_planar3_ik_uses_x_y_yaw_and_reaches_the_thesis_start_pose(robots):
    robot = robots["planar3"]
    T = homogeneous(rot_z(np.pi / 2), [-0.2, 0.4, 0.0])  # thesis 5.4.1 start, RPY [0, 0, π/2]
    res = robot.ik(T)
    assert res.success
    np.testing.assert_allclose(robot.fk(res.q), T, atol=1e-9)


def test_numeric_ik_reports_failure_for_an_unreachable_pose(robots):
    robot = robots["planar3"]
    res = robot.ik(homogeneous(p=[1.0, 0.0, 0.0]), restarts=2)
    assert not res.success and res.q is None
    assert res.error_pos > 0.2
    assert "no solution" in res.message


def test_ik_all_needs_a_spherical_wrist(robots):
    with pytest.raises(UnsupportedChain, match="no analytic IK"):
        robots["elfin5_thesis"].ik_all(np.eye(4))


def test_ik_rejects_a_non_rigid_target(robots):
    with pytest.raises(KinematicsError, match="orthonormal"):
        robots["elfin5"].ik(np.diag([2.0, 1.0, 1.0, 1.0]))


@pytest.mark.parametrize(
    "q",
    [
        np.zeros(6),  # shoulder and wrist singular at once (arm straight up)
        np.array([0.3, 0.4, 0.8, 0.2, 0.0, 0.1]),  # wrist singular: only q4 + q6 is fixed
    ],
)
def test_ik_at_a_singular_pose_returns_the_solution_nearest_the_seed(robots, q):
    robot = robots["elfin5"]
    T = robot.fk(q)
    res = robot.ik(T, q_seed=q)
    assert res.success
    np.testing.assert_allclose(res.q, q, atol=1e-8)
    assert res.error_pos <= 1e-9 and res.error_rot <= 1e-9
