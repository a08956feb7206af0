"""Run summaries from a recorded bag: latency components and drops add up as defined."""

from __future__ import annotations

import numpy as np
import pytest
from hrc_bringup.graph_bench import count_dropped
from hrc_bringup.run_report import RUN_TOPICS, command_timing, load_run, summarize_run
from hrc_perception.ros.conversions import sec_to_stamp
from hrc_sim.ros.bags import BagMessage, BagRecorder
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from hrc_interfaces.msg import AvoidanceStatus, HumanModel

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
    assert s["goal_reached"] == 1.0 and s["min_separation_m"] == pytest.approx(0.11)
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
