"""JointState / PoseStamped / AvoidanceStatus conversions of the avoidance node."""

from __future__ import annotations

import numpy as np
import pytest
from hrc_avoidance.interface import Command, Mode
from hrc_avoidance.ros.conversions import (
    CapsuleMarkers,
    arm_state_from_msg,
    pose_from_msg,
    pose_to_msg,
    status_to_msg,
)
from hrc_avoidance.ros.errors import PoseMessageError
from hrc_ros.conversions import joint_command_to_msg, joint_state_to_arrays
from hrc_ros.errors import JointStateMessageError, MessageError
from hrc_ros.stamps import sec_to_stamp
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker

NAMES = [f"elfin_joint{i}" for i in range(1, 7)]


def test_joint_command_round_trips_through_joint_state():
    q, dq = np.linspace(-1, 1, 6), np.linspace(0.1, 0.6, 6)
    msg = joint_command_to_msg(NAMES, q, dq, sec_to_stamp(3.5))
    q2, dq2 = joint_state_to_arrays(msg, NAMES, need_velocity=True)
    np.testing.assert_array_equal(q2, q)
    np.testing.assert_array_equal(dq2, dq)
    assert arm_state_from_msg(msg, NAMES).t == 3.5


def test_joint_state_is_reordered_by_name_and_extra_joints_are_ignored():
    msg = JointState(name=["gripper", *reversed(NAMES)], position=[9.0, 6, 5, 4, 3, 2, 1],
                     velocity=[0.0] * 7)  # fmt: skip
    q, _ = joint_state_to_arrays(msg, NAMES)
    np.testing.assert_array_equal(q, [1, 2, 3, 4, 5, 6])


def test_joint_state_without_velocities_reads_zero_velocity_unless_required():
    msg = JointState(name=NAMES, position=[0.0] * 6)
    np.testing.assert_array_equal(joint_state_to_arrays(msg, NAMES)[1], np.zeros(6))
    with pytest.raises(JointStateMessageError, match="6 names but 0 velocities"):
        joint_state_to_arrays(msg, NAMES, need_velocity=True)


@pytest.mark.parametrize(
    ("msg", "match"),
    [
        (JointState(name=NAMES[:5], position=[0.0] * 5), r"joints \['elfin_joint6'\] missing"),
        (
            JointState(name=[*NAMES[:5], "elfin_joint1"], position=[0.0] * 6),
            "duplicate joint names",
        ),
        (JointState(name=NAMES, position=[0.0] * 5), "6 names but 5 positions"),
        (
            JointState(name=NAMES, position=[0.0] * 6, velocity=[0.0] * 3),
            "6 names but 3 velocities",
        ),
        (
            JointState(name=NAMES, position=[0, 0, float("nan"), 0, 0, 0]),
            r"non-finite .*\['elfin_joint3'\]",
        ),
        (
            JointState(name=NAMES, position=[0.0] * 6, velocity=[0, 0, 0, 0, 0, float("inf")]),
            "elfin_joint6",
        ),
    ],
)
def test_malformed_joint_states_are_rejected_with_the_reason(msg, match):
    with pytest.raises(JointStateMessageError, match=match) as err:
        joint_state_to_arrays(msg, NAMES)
    assert isinstance(err.value, MessageError)
    assert str(err.value).startswith("sensor_msgs/JointState: ")


def test_joint_command_with_wrong_length_is_refused():
    with pytest.raises(ValueError, match="6 joints but q"):
        joint_command_to_msg(NAMES, np.zeros(5), np.zeros(6), sec_to_stamp(0))


def test_pose_round_trips_through_pose_stamped():
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec([0.3, -0.2, 1.0]).as_matrix()
    T[:3, 3] = [0.4, -0.1, 0.6]
    np.testing.assert_allclose(
        pose_from_msg(pose_to_msg(T, "base", sec_to_stamp(1)), "base"), T, atol=1e-12
    )


def test_pose_in_another_frame_or_with_zero_quaternion_is_rejected():
    msg = pose_to_msg(np.eye(4), "camera", sec_to_stamp(0))
    with pytest.raises(PoseMessageError, match="must be in frame 'base'"):
        pose_from_msg(msg, "base")
    msg.header.frame_id = "base"
    msg.pose.orientation.w = 0.0
    with pytest.raises(PoseMessageError, match="invalid quaternion"):
        pose_from_msg(msg, "base")


def _status(cmd, **kw):
    from hrc_avoidance.loop import LoopStatus, ShieldState, StopReason

    base = dict(command=cmd, stop_reason=StopReason.NONE, shield=ShieldState.VERIFIED,
                shield_clearance=0.25, shield_interventions=3, shield_check_s=4e-5,
                controller_errors=1, fallbacks=2, drops=(("model_future", 4),), model_age=0.03,
                position_error=0.1, orientation_error=0.2, goal_index=0, goal_reached=False)  # fmt: skip
    return LoopStatus(**{**base, **kw})


def test_status_carries_the_command_diagnostics_shield_and_drops():
    cmd = Command(q=np.zeros(6), dq=np.zeros(6), mode=Mode.POSITION_ONLY, min_distance=0.12,
                  closest_link="forearm", solve_time_s=0.002, fallbacks=9, active=("s1", "p0"))  # fmt: skip
    st = status_to_msg(_status(cmd), controller="clikfr", shield_mode="tracked", frame="base",
                       stamp=sec_to_stamp(2))  # fmt: skip
    assert (st.mode, st.min_distance, st.closest_link, st.fallbacks, st.controller_errors) == (
        "position_only",
        0.12,
        "forearm",
        2,
        1,
    )
    assert list(st.active) == ["s1", "p0"] and st.model_age == 0.03 and st.controller == "clikfr"
    assert st.model_latency == float("inf") and st.model_stamp.sec == 0  # no model yet
    assert (st.shield, st.shield_mode, st.shield_interventions) == ("verified", "tracked", 3)
    assert list(st.drop_reasons) == ["model_future"] and list(st.drop_counts) == [4]
    assert st.stop_reason == ""


def test_status_names_the_model_it_used_and_its_latency():
    cmd = Command(q=np.zeros(6), dq=np.zeros(6))
    st = status_to_msg(_status(cmd), controller="clikfr", shield_mode="off", frame="base",
                       stamp=sec_to_stamp(2.0), model_latency=0.012,
                       model_stamp=sec_to_stamp(1.97))  # fmt: skip
    assert st.model_latency == 0.012
    assert (st.model_stamp.sec, st.model_stamp.nanosec) == (1, 970_000_000)


def test_capsule_markers_align_cylinders_with_each_segment():
    seg = np.array([[[0, 0, 0], [0, 0, 0.5]], [[0, 0, 0.5], [0.3, 0, 0.5]]], float)
    arr = CapsuleMarkers("base").update(seg, np.array([0.06, 0.05]), sec_to_stamp(0), closest=1)
    cyl = [m for m in arr.markers if m.type == Marker.CYLINDER]
    assert len(cyl) == 2 and len(arr.markers) == 6
    assert cyl[1].scale.z == pytest.approx(0.3) and cyl[1].color.r > cyl[0].color.r
    o = cyl[1].pose.orientation
    z_axis = Rotation.from_quat([o.x, o.y, o.z, o.w]).apply([0, 0, 1])
    np.testing.assert_allclose(z_axis, [1, 0, 0], atol=1e-9)
