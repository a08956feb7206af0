"""LSPB, the straight-line pose reference and the log-map pose error."""

import numpy as np
import pytest
from hrc_kinematics.trajectory import LinePoseReference, lspb, pose_error
from hrc_kinematics.transforms import homogeneous, rot_axis, so3_exp, so3_log
from hypothesis import given, settings
from hypothesis import strategies as st


@settings(max_examples=100, deadline=None)
@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(0.1, 10), st.floats(0.05, 0.5))
def test_lspb_hits_the_endpoints_and_never_exceeds_its_peak_velocity(q0, q1, T, blend):
    t = np.linspace(-0.5, T + 0.5, 2001)
    pos, vel, _ = lspb(q0, q1, T, t, blend_fraction=blend)
    np.testing.assert_allclose(lspb(q0, q1, T, 0.0, blend)[0], q0, atol=1e-12)
    np.testing.assert_allclose(lspb(q0, q1, T, T, blend)[0], q1, atol=1e-12)
    peak = abs(q1 - q0) / (T * (1 - blend))
    assert np.all(np.abs(vel) <= peak * (1 + 1e-12) + 1e-15)
    assert np.all(vel[t <= 0] == 0) and np.all(vel[t >= T] == 0)
    # monotone and consistent: velocity integrates to the displacement
    assert np.all(np.diff(pos) * np.sign(q1 - q0) >= -1e-12)
    np.testing.assert_allclose(np.trapezoid(vel, t), q1 - q0, atol=1e-3 * max(abs(q1 - q0), 1e-3))


def test_lspb_velocity_and_acceleration_are_derivatives_of_position():
    t = np.linspace(0.01, 2.99, 500)
    h = 1e-6
    pos, vel, acc = lspb([0.0, 1.0], [1.0, -2.0], 3.0, t)
    fd = (
        lspb([0.0, 1.0], [1.0, -2.0], 3.0, t + h)[0] - lspb([0.0, 1.0], [1.0, -2.0], 3.0, t - h)[0]
    ) / (2 * h)
    np.testing.assert_allclose(vel, fd, atol=1e-6)
    fda = (
        lspb([0.0, 1.0], [1.0, -2.0], 3.0, t + h)[1] - lspb([0.0, 1.0], [1.0, -2.0], 3.0, t - h)[1]
    ) / (2 * h)
    away = np.abs(t[:, None] - np.array([1.0, 2.0])).min(axis=1) > 1e-3  # blend switch points
    np.testing.assert_allclose(acc[away], fda[away], atol=1e-5)
    assert pos.shape == (500, 2)


def test_lspb_rejects_bad_parameters():
    with pytest.raises(ValueError, match="duration"):
        lspb(0, 1, 0.0, 0.5)
    with pytest.raises(ValueError, match="blend_fraction"):
        lspb(0, 1, 1.0, 0.5, blend_fraction=0.7)


def test_line_reference_goes_straight_with_slerped_orientation(rng):
    R0 = so3_exp(rng.normal(size=3))
    R1 = so3_exp(rng.normal(size=3))
    T0, T1 = homogeneous(R0, [0.3, -0.2, 0.5]), homogeneous(R1, [-0.1, 0.4, 0.7])
    ref = LinePoseReference(T0, T1, 3.3)
    assert ref.duration == 3.3
    np.testing.assert_allclose(ref.sample(0).pose, T0, atol=1e-12)
    np.testing.assert_allclose(ref.sample(3.3).pose, T1, atol=1e-12)
    np.testing.assert_allclose(ref.sample(5.0).pose, T1, atol=1e-12)
    np.testing.assert_allclose(ref.goal, T1)
    d = T1[:3, 3] - T0[:3, 3]
    h = 1e-6
    for t in np.linspace(0.05, 3.25, 17):
        s = ref.sample(t)
        off = s.pose[:3, 3] - T0[:3, 3]
        np.testing.assert_allclose(np.cross(off, d), 0.0, atol=1e-12)  # on the line
        a, b = ref.sample(t + h).pose, ref.sample(t - h).pose
        np.testing.assert_allclose(s.twist[:3], (a[:3, 3] - b[:3, 3]) / (2 * h), atol=1e-6)
        np.testing.assert_allclose(
            s.twist[3:], so3_log(a[:3, :3] @ b[:3, :3].T) / (2 * h), atol=1e-6
        )


def test_line_reference_keeps_a_constant_orientation_when_start_and_goal_agree():
    T0 = homogeneous(rot_axis([0, 0, 1], 0.4), [0, 0, 0])
    T1 = homogeneous(rot_axis([0, 0, 1], 0.4), [1, 0, 0])
    ref = LinePoseReference(T0, T1, 2.0)
    for s in ref.samples(0.033):
        np.testing.assert_allclose(s.pose[:3, :3], T0[:3, :3], atol=1e-15)
        np.testing.assert_allclose(s.twist[3:], 0.0, atol=1e-15)
    assert ref.samples(0.5)[-1].pose[0, 3] == pytest.approx(1.0)


def test_a_line_reference_with_a_start_time_is_the_same_line_later():
    T0 = homogeneous(rot_axis([0, 0, 1], 0.4), [0, 0, 0])
    T1 = homogeneous(rot_axis([1, 0, 0], 0.9), [0.5, -0.2, 0.3])
    now, later = LinePoseReference(T0, T1, 2.0), LinePoseReference(T0, T1, 2.0, t_start=1.25)
    assert later.duration == pytest.approx(3.25) and later.t_start == 1.25
    for t in (-1.0, 0.0, 0.3, 1.0, 1.9, 2.0, 2.5):
        a, b = now.sample(t), later.sample(t + 1.25)
        np.testing.assert_allclose(b.pose, a.pose, atol=1e-15)
        np.testing.assert_allclose(b.twist, a.twist, atol=1e-15)
    assert np.allclose(later.sample(1.0).pose, T0) and not later.sample(1.0).twist.any()
    assert len(later.samples(0.5)) == 5 and np.allclose(later.samples(0.5)[-1].pose, T1)
    with pytest.raises(ValueError, match="t_start"):
        LinePoseReference(T0, T1, 2.0, t_start=float("nan"))


def test_pose_error_uses_the_rotation_vector_not_rpy():
    w = np.array([0.1, -2.9, 0.4])  # near π: RPY differences would wrap, the log map does not
    T = homogeneous(p=[0.1, 0.2, 0.3])
    Td = homogeneous(so3_exp(w), [0.4, 0.2, 0.0])
    e = pose_error(Td, T)
    np.testing.assert_allclose(e[:3], [0.3, 0.0, -0.3], atol=1e-15)
    np.testing.assert_allclose(e[3:], w, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.tuples(*[st.floats(-1, 1)] * 3), st.floats(0, np.pi - 1e-6))
def test_so3_log_inverts_exp_everywhere_including_near_pi(axis, angle):
    k = np.array(axis)
    if np.linalg.norm(k) < 1e-3:
        return
    w = k / np.linalg.norm(k) * angle
    np.testing.assert_allclose(so3_log(so3_exp(w)), w, atol=1e-9)
