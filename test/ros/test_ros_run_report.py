"""Run summaries from a recorded bag: latency components and drops add up as defined."""

from __future__ import annotations

import numpy as np
import pytest
from hrc_bringup.graph_bench import count_dropped
from hrc_bringup.run_report import (
    RUN_TOPICS,
    command_timing,
    load_run,
    robot_separation,
    summarize_run,
)
from hrc_ros.stamps import sec_to_stamp
from hrc_sim.ros.bags import BagMessage, BagRecorder
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from shape_msgs.msg import Plane as PlaneMsg

from hrc_interfaces.msg import AvoidanceStatus, HumanModel, HumanSphere
from hrc_kinematics import load_robot

NAMES = [f"elfin_joint{i}" for i in range(1, 7)]


@pytest.fixture
def run(tmp_path):
    """10 camera frames at 30 Hz: transport 2 ms, perception 7 ms, model at avoidance +1 ms,
    the step 0.5 ms later, the command received 1 ms after that."""
    msgs = []
    for k in range(10):
        cam = 100.0 + k / 30
        model = HumanModel(timing_names=["transport", "node_total"], timing_values=[0.002, 0.007])
        model.header.stamp, model.header.frame_id = sec_to_stamp(cam), "base"
        msgs.append(("/hrc/human_model", "hrc_interfaces/msg/HumanModel", cam + 0.0095, model))
        step = cam + 0.0105
        st = AvoidanceStatus(mode="full_pose", min_distance=0.2 - 0.01 * k,
                             model_age=step - cam, model_latency=0.010,
                             model_stamp=sec_to_stamp(cam), goal_reached=k == 9)  # fmt: skip
        st.header.stamp = sec_to_stamp(step)
        msgs.append(("/hrc/status", "hrc_interfaces/msg/AvoidanceStatus", step + 0.001, st))
        cmd = JointState(name=NAMES, position=[0.0] * 6, velocity=[0.0] * 6)
        cmd.header.stamp = sec_to_stamp(step)
        msgs.append(("/hrc/joint_command", "sensor_msgs/msg/JointState", step + 0.001, cmd))
        js = JointState(name=NAMES, position=[0.1] * 6, velocity=[0.0] * 6)
        msgs.append(("/joint_states", "sensor_msgs/msg/JointState", step + 0.002, js))
    msgs.sort(key=lambda m: m[2])
    with BagRecorder(tmp_path / "run") as rec:
        rec.write_all(
            BagMessage(t, ty, round(s * 1e9), serialize_message(m)) for t, ty, s, m in msgs
        )
    return load_run(tmp_path / "run")


def test_the_summary_splits_camera_to_command_into_its_components(run):
    s = summarize_run(run)
    assert set(RUN_TOPICS) <= set(run)
    assert s["goal_reached"] == 1.0 and s["controller_min_distance_m"] == pytest.approx(0.11)
    assert np.isnan(s["min_separation_m"])  # the models hold no spheres or planes
    assert s["transport_median_s"] == pytest.approx(0.002)
    assert s["perception_median_s"] == pytest.approx(0.007)
    assert s["model_transport_median_s"] == pytest.approx(0.001, abs=1e-6)
    assert s["tick_wait_median_s"] == pytest.approx(0.0005, abs=1e-6)
    assert s["camera_to_command_median_s"] == pytest.approx(0.0115, abs=1e-6)
    assert s["command_rate_hz"] == pytest.approx(30.0, rel=1e-3)
    assert s["stale_model_stops"] == 0.0


def test_drops_count_the_camera_frames_missing_between_used_ones():
    t = 100.0 + np.arange(30) / 30
    assert count_dropped(t, 1 / 30) == 0
    assert count_dropped(np.delete(t, [3, 4, 17]), 1 / 30) == 3
    assert count_dropped(t + np.random.default_rng(0).uniform(-0.005, 0.005, 30), 1 / 30) == 0


def test_command_timing_counts_skipped_and_repeated_servo_set_points():
    T = 1 / 30
    servo = 100.0 + np.arange(31) * T
    regular = servo[:-1] + 0.012 + np.random.default_rng(0).uniform(-0.001, 0.001, 30)
    ok = command_timing(regular, servo, T)
    assert ok["servo_periods"] == 28  # the periods inside the command span
    assert ok["servo_periods_without_command"] == ok["servo_periods_with_2_commands"] == 0
    assert ok["interval_dev_p99"] < 0.07
    # Arrival-triggered spacing: a command 0.64 T after the one before, one 1.36 T after.
    irregular = regular.copy()
    irregular[10] = servo[10] - 0.002  # with command 9 in period 9; none in period 10
    irregular[21] = servo[22] + 0.002  # none in period 21; with command 22 in period 22
    bad = command_timing(np.sort(irregular), servo, T)
    assert bad["servo_periods_with_2_commands"] == 2
    assert bad["servo_periods_without_command"] == 2
    assert bad["interval_p1_s"] < 0.75 * T and bad["interval_p99_s"] > 1.25 * T


def _model(stamp: float, spheres=(), planes=()) -> HumanModel:
    m = HumanModel(planes=[PlaneMsg(coef=list(p)) for p in planes])
    for c, r, v in spheres:
        sp = HumanSphere(radius=r)
        sp.center.x, sp.center.y, sp.center.z = c
        sp.velocity.x, sp.velocity.y, sp.velocity.z = v
        m.spheres.append(sp)
    m.header.stamp, m.header.frame_id = sec_to_stamp(stamp), "elfin_base_link"
    return m


def _js(stamp: float, q) -> JointState:
    js = JointState(name=NAMES, position=list(q))
    js.header.stamp = sec_to_stamp(stamp)
    return js


def test_the_separation_uses_the_newest_model_received_before_each_joint_state_moved_to_its_stamp():
    rob = load_robot("elfin5")
    q = [0.3, -0.4, 1.2, 0.1, 1.0, 0.2]
    a, b = rob.state(q).capsule_segments[2]  # the wrist_tool capsule
    r_cap, r_s = rob.capsule_radii[2], 0.1
    u = (b - a) / np.linalg.norm(b - a)
    # At the joint-state stamp (t = 10.5) the sphere is 0.05 m beyond the tool end, on the axis:
    # it was 0.5 s earlier 0.2 m further out, coming in at 0.3 m/s (predicted 0.05 m).
    c_now = b + u * (r_cap + r_s + 0.05)
    v = -0.3 * u
    rows = {
        "/hrc/human_model": [
            (10.01, _model(10.0, [(c_now - 0.5 * v, r_s, v)])),
            # received after the joint state: not used for it (it would give −0.05 m)
            (10.6, _model(10.55, [(b + u * (r_cap + r_s - 0.05), r_s, (0, 0, 0))])),
        ],
        "/joint_states": [(10.0, _js(9.99, q)), (10.51, _js(10.5, q))],
    }
    sep = robot_separation(rows)
    assert sep.samples == 1  # the first joint state came before any model
    assert sep.distance == pytest.approx(0.05, abs=1e-9)
    assert (sep.capsule, sep.capsule_name) == (2, "wrist_tool")
    assert sep.time == pytest.approx(10.5)
    # A plane 0.5 m below the base, normal up (toward the robot): every capsule clears it.
    plane_only = {**rows, "/hrc/human_model": [(10.01, _model(10.0, planes=[(0, 0, 2.0, 1.0)]))]}
    segs = rob.state(q).capsule_segments
    want = (segs[:, :, 2].min(axis=1) + 0.5 - rob.capsule_radii).min()
    assert robot_separation(plane_only).distance == pytest.approx(want, abs=1e-9)
    # A sphere inside the arm: negative (penetration), in the summary too.
    inside = {**rows, "/hrc/human_model": [(10.01, _model(10.0, [(b, 0.02, (0, 0, 0))]))]}
    assert robot_separation(inside).distance == pytest.approx(-r_cap - 0.02, abs=1e-9)
