"""The arm adapter: joint commands → a real arm's controller interface, and the graph behind it."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hrc_avoidance.ros.arm_adapter import ArmAdapter
from hrc_ros.conversions import (
    forward_position_from_msg,
    forward_position_to_msg,
    joint_command_to_msg,
    joint_trajectory_from_msg,
    joint_trajectory_to_msg,
)
from hrc_ros.errors import ParameterError, TrajectoryMessageError
from hrc_ros.spin import make_executor
from hrc_ros.stamps import sec_to_stamp
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Bool, Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from hrc_ros import topics

pytestmark = pytest.mark.ros

NAMES = [f"elfin_joint{i}" for i in range(1, 7)]
BAG = Path(__file__).resolve().parents[2] / "bags" / "synthetic_reach"
Q = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])
DQ = np.array([0.01, 0.02, 0.03, 0.04, 0.05, 0.06])


def test_a_one_point_trajectory_carries_positions_velocities_and_the_lead():
    msg = joint_trajectory_to_msg(NAMES, Q, DQ, 1 / 30)
    assert msg.joint_names == NAMES and len(msg.points) == 1
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (0, 0)  # start on receipt
    p = msg.points[0]
    np.testing.assert_allclose(p.positions, Q)
    np.testing.assert_allclose(p.velocities, DQ)
    assert p.time_from_start.sec == 0 and p.time_from_start.nanosec == 33_333_333
    # Read back by name, in another order.
    msg.joint_names = NAMES[::-1]
    msg.points[0].positions = Q[::-1].tolist()
    q, lead = joint_trajectory_from_msg(msg, NAMES)
    np.testing.assert_allclose(q, Q)
    assert lead == pytest.approx(1 / 30, abs=1e-9)
    with pytest.raises(ValueError, match="lead"):
        joint_trajectory_to_msg(NAMES, Q, DQ, 0.0)


def test_bad_trajectories_and_arrays_are_message_errors():
    with pytest.raises(TrajectoryMessageError, match="0 points"):
        joint_trajectory_from_msg(JointTrajectory(joint_names=NAMES), NAMES)
    msg = joint_trajectory_to_msg([*NAMES[:5], "other"], Q, DQ, 0.1)
    with pytest.raises(TrajectoryMessageError, match="need"):
        joint_trajectory_from_msg(msg, NAMES)
    msg = joint_trajectory_to_msg(NAMES, Q, DQ, 0.1)
    msg.points[0].positions[2] = math.nan
    with pytest.raises(TrajectoryMessageError, match="positions"):
        joint_trajectory_from_msg(msg, NAMES)
    with pytest.raises(TrajectoryMessageError, match="need 6 finite"):
        forward_position_from_msg(Float64MultiArray(data=[0.0] * 5), 6)


def test_a_forward_position_command_is_in_the_controllers_joint_order():
    order = [NAMES[i] for i in (1, 0, 2, 3, 4, 5)]  # elfin_arm_control.yaml's driver order
    msg = forward_position_to_msg(order, NAMES, Q)
    np.testing.assert_allclose(msg.data, Q[[1, 0, 2, 3, 4, 5]])
    assert msg.layout.dim[0].size == 6
    with pytest.raises(ValueError, match="not in the command"):
        forward_position_to_msg(["elfin_joint7"], NAMES, Q)


def _params(**kw: object) -> list[Parameter]:
    return [Parameter(k, value=v) for k, v in kw.items()]


def test_the_adapter_forwards_only_while_the_driver_is_enabled_and_fault_free(ros_context):
    adapter = ArmAdapter(context=ros_context, parameter_overrides=_params(
        interface="joint_trajectory", require_enabled=True))  # fmt: skip
    probe = Node("probe", context=ros_context)
    got: list[JointTrajectory] = []
    probe.create_subscription(JointTrajectory, topics.ARM_TRAJECTORY, got.append, 10)
    pub_cmd = probe.create_publisher(type(joint_command_to_msg(NAMES, Q, DQ, sec_to_stamp(0))),
                                     topics.JOINT_COMMAND, topics.COMMAND_QOS)  # fmt: skip
    pub_en = probe.create_publisher(Bool, topics.ENABLE_STATE, 1)
    pub_fault = probe.create_publisher(Bool, topics.FAULT_STATE, 1)
    ex = make_executor(context=ros_context)
    for n in (adapter, probe):
        ex.add_node(n)

    def send(k: int = 10) -> None:
        for _ in range(k):
            pub_cmd.publish(joint_command_to_msg(NAMES, Q, DQ, sec_to_stamp(1.0)))
            for _ in range(5):
                ex.spin_once(timeout_sec=0.01)

    def until(cond, s: float = 10.0, also=lambda: None) -> bool:
        import time

        end = time.monotonic() + s
        while time.monotonic() < end and not cond():
            also()  # latest driver flags again (discovery of a new topic takes a while)
            send(1)
        return cond()

    try:
        until(lambda: pub_cmd.get_subscription_count() > 0 and adapter.held > 3)
        assert got == [] and adapter.forwarded == 0  # enable state not known yet
        assert until(lambda: len(got) > 3, also=lambda: pub_en.publish(Bool(data=True)))
        np.testing.assert_allclose(got[-1].points[0].positions, Q)
        assert until(lambda: adapter.fault, also=lambda: pub_fault.publish(Bool(data=True)))
        n, held = len(got), adapter.held
        send(5)
        assert adapter.held >= held + 5 and len(got) <= n + 1
        assert until(lambda: len(got) > n + 3, also=lambda: pub_fault.publish(Bool(data=False)))
        # A command without the adapter's joints is dropped; the adapter keeps running.
        bad = joint_command_to_msg(NAMES[:5], Q[:5], DQ[:5], sec_to_stamp(1.0))
        for _ in range(100):
            pub_cmd.publish(bad)
            for _ in range(5):
                ex.spin_once(timeout_sec=0.01)
            if adapter.dropped:
                break
        assert adapter.dropped >= 1
    finally:
        ex.shutdown(timeout_sec=1.0)
        adapter.destroy_node()
        probe.destroy_node()


def test_duplicate_joints_are_a_parameter_error(ros_context):
    with pytest.raises(ParameterError, match="duplicate"):
        ArmAdapter(context=ros_context, parameter_overrides=_params(joints=[*NAMES[:5], NAMES[0]]))


@pytest.mark.slow
@pytest.mark.parametrize(("interface", "servo_hz"), [
    # Cause found (issue 12): the sim arm, stepped at the servo rate with the plain acceleration
    # limit, oscillated behind the set-point path (0.6 rad tracking error at 50 Hz, the goal never
    # reached at 250 Hz); test/avoidance/test_setpoint.py shows it without ROS. Fixed by
    # servo_rate_limits + the adapter's forward_position stream (250 Hz tracking error p99
    # 0.9 → 0.004 rad). Seen passing 8 of 8 times on a quiet machine (fresh-clone CI + 7 reruns).
    ("joint_trajectory", 50.0),
    ("forward_position", 250.0),
])  # fmt: skip
def test_the_graph_reaches_its_goal_behind_each_arm_interface(tmp_path, domain_id, interface,
                                                              servo_hz):  # fmt: skip
    """Demo graph with the sim behind the adapter, servo (joint states) at 50 or 250 Hz."""
    from hrc_bringup.commands.demo import _graph
    from hrc_bringup.launcher import NodeSpec, run_graph
    from hrc_bringup.run_report import load_run, summarize_run

    out = tmp_path / "run"
    specs = []
    for s in _graph(
        BAG, "clikfr", out, "grouped", shield="tracked"
    ):  # the ROS path as shipped, as test_ros_graph
        if s.name == "sim_node":
            joints = [NAMES[i] for i in (1, 0, 2, 3, 4, 5)]  # another order than the robot's
            s = dataclasses.replace(s, params={**s.params, "interface": interface,
                                               "rate_hz": servo_hz, "joints": joints})  # fmt: skip
            specs.append(NodeSpec("arm_adapter", "hrc_avoidance.ros.arm_adapter", {
                "interface": interface, "joints": joints,
                "stream_rate_hz": servo_hz if interface == "forward_position" else 0.0,
                "require_enabled": interface == "joint_trajectory"}, group="control"))  # fmt: skip
        specs.append(s)
    lines: list[str] = []
    code = run_graph(specs, domain_id=domain_id, timeout_s=60.0, log=lines.append)
    assert code == 0, lines
    # The recording replays in RViz/Foxglove: TF (links + latched camera) and the markers.
    from hrc_sim.ros.bags import bag_topics

    held = bag_topics(out)
    for t in ("/tf", "/tf_static", "/hrc/markers/human", "/hrc/markers/arm"):
        assert held[t][1] > 0, (t, held)
    rows = load_run(out)
    s = summarize_run(rows)
    assert s["goal_reached"] == 1.0, lines
    assert s["separation_samples"] > 30
    assert s["min_separation_m"] >= 0.0, s
    # The joint states came at the servo rate, the commands at 30 Hz (the loop locked).
    js = np.array([t for t, _ in rows["/joint_states"]])
    assert 1.0 / np.median(np.diff(js)) == pytest.approx(servo_hz, rel=0.1)
    assert abs(s["command_rate_hz"] - 30.0) <= 3.0
