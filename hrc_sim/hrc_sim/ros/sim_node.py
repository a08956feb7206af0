"""sim_node: the simulated Elfin 5 — joint commands in, delayed and limited motion, joint states out.

Each period the newest ``/hrc/joint_command`` (or the last one, if none arrived) goes through
the :class:`hrc_sim.arm.DelayedArm` core (limits 4.57–4.59, τ_d delay) and the measured state
is published on ``/joint_states``. Like a real servo it only samples the newest command; it
counts how many new commands each of its periods got (``per_tick``: 1 each for a regular
stream, 0 = a repeated set-point, 2+ = a skipped one), logged when the node closes. Optionally a synthetic D415 renders the scripted person and
publishes organized PointCloud2 frames (decimated like the RealSense decimation filter).

``interface`` makes it stand in for a real arm's controller behind hrc_avoidance's
``arm_adapter`` (the same three interfaces): ``joint_state`` (``/hrc/joint_command``
directly), ``joint_trajectory`` (like a JointTrajectoryController on
``elfin_arm_controller/joint_trajectory``: the set-point moves linearly from where it was to
the point over its ``time_from_start``; it also publishes the Elfin driver's
``enable_state``/``fault_state``) or ``forward_position`` (``Float64MultiArray`` in ``joints``
order: the set-point itself). ``rate_hz`` is the servo rate, the rate of ``/joint_states``
(the Elfin's controller runs at 50 Hz). Behind a servo faster than the commands
(``command_rate_hz``) the arm model's acceleration limit is scaled by the rate ratio
(:func:`hrc_avoidance.setpoint.servo_rate_limits`): a linear set-point path puts a command
period's velocity change into one servo tick, and with the plain limit the arm oscillated
(issue 12: 0.6 rad tracking errors at 50 Hz, the goal never reached at 250 Hz).
"""

from __future__ import annotations

import dataclasses
import sys
from collections import Counter, deque
from typing import Any

import numpy as np
from hrc_avoidance.setpoint import Segment, next_segment, servo_rate_limits
from hrc_ros.conversions import (
    arrays_to_pointcloud2,
    forward_position_from_msg,
    joint_command_to_msg,
    joint_state_to_arrays,
    joint_trajectory_from_msg,
)
from hrc_ros.errors import MessageError, ParameterError
from hrc_ros.params import Param, declare_params, in_range, one_of, string_list
from hrc_ros.spin import run_node
from hrc_ros.stamps import sec_to_stamp
from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Bool, Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from hrc_kinematics import load_robot
from hrc_ros import topics
from hrc_sim.arm import ArmLimits, DelayedArm

PARAMS = (
    Param("robot", "elfin5", "Robot model name or file.", read_only=True),
    Param("rate_hz", 30.0, "Control rate (Hz) of the arm.", in_range(1.0, 1000.0), read_only=True),
    Param("delay_samples", 0, "Command delay τ_d in periods.", read_only=True,
          check=lambda v: None if isinstance(v, int) and v >= 0 else f"must be an int >= 0, got {v!r}"),
    Param("q0", [0.0, -0.6, 1.2, 0.0, 1.0, 0.0], "Start joint positions (rad).", read_only=True),
    Param("camera", False, "Also publish synthetic D415 clouds of the scripted person.", read_only=True),
    Param("camera_rate_hz", 30.0, "Synthetic camera frame rate (Hz).", in_range(1.0, 90.0), read_only=True),
    Param("camera_decimation", 4, "Pixel decimation of the 640x480 camera (1, 2, 4).", read_only=True,
          check=lambda v: None if v in (1, 2, 4) else f"must be 1, 2 or 4, got {v!r}"),
    Param("camera_frame", "camera_color_optical_frame", "frame_id of the clouds.", read_only=True),
    Param("interface", "joint_state", "Command interface: " + ", ".join(topics.ARM_INTERFACES),
          one_of(*topics.ARM_INTERFACES), read_only=True),
    Param("joints", [], "Joint order of forward_position commands (empty: the robot's).",
          string_list, read_only=True),
    Param("command_rate_hz", 30.0, "Rate the commands are planned at (Hz): a faster servo "
          "scales the acceleration limit by rate_hz / command_rate_hz.", in_range(1.0, 1000.0),
          read_only=True),
)  # fmt: skip


class SimNode(Node):
    """Simulated arm (and optional camera) on the hrc topics."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("sim_node", **node_kwargs)
        self.p = declare_params(self, PARAMS)
        self.robot = load_robot(self.p["robot"])
        self.names = list(self.robot.joint_names)
        self.T = 1.0 / self.p["rate_hz"]
        q0 = np.asarray(self.p["q0"], dtype=float)
        if q0.shape != (self.robot.n,):
            raise ParameterError(
                self.get_name(), [f"q0: needs {self.robot.n} angles, got {q0.size}"]
            )
        limits = servo_rate_limits(ArmLimits.from_robot(self.robot), self.T,
                                   1.0 / self.p["command_rate_hz"])  # fmt: skip
        self.arm = DelayedArm(q0, limits, period=self.T, delay=self.p["delay_samples"])
        self.q_target = q0.copy()
        self.commands = self.dropped = 0
        self._new = 0  # commands since the last tick
        self.per_tick: deque[tuple[float, int]] = deque(maxlen=36_000)  # (tick time, new)
        qos = topics.COMMAND_QOS
        self.pub_js = self.create_publisher(JointState, topics.JOINT_STATES, qos)
        self.interface = self.p["interface"]
        self.order = [self.names.index(n) for n in self.p["joints"] or self.names
                      if n in self.names]  # fmt: skip
        if sorted(self.order) != list(range(len(self.names))):
            raise ParameterError(self.get_name(), [
                f"joints: need each of {self.names} once, got {self.p['joints']}"])  # fmt: skip
        self._segment: Segment | None = None
        if self.interface == "joint_state":
            self.create_subscription(JointState, topics.JOINT_COMMAND, self._on_command, qos)
        elif self.interface == "joint_trajectory":
            self.create_subscription(JointTrajectory, topics.ARM_TRAJECTORY, self._on_trajectory,
                                     qos)  # fmt: skip
            self.pub_enable = self.create_publisher(Bool, topics.ENABLE_STATE, 1)
            self.pub_fault = self.create_publisher(Bool, topics.FAULT_STATE, 1)
            self.create_timer(0.5, self._driver_status)
        else:
            self.create_subscription(Float64MultiArray, topics.ARM_FORWARD, self._on_forward, qos)
        self.create_timer(self.T, self._tick)
        if self.p["camera"]:
            self._setup_camera()
        self.t0 = self.get_clock().now().nanoseconds * 1e-9

    def _on_command(self, msg: JointState) -> None:
        try:
            self.q_target, _ = joint_state_to_arrays(msg, self.names, need_velocity=True)
        except MessageError as exc:
            self.dropped += 1
            self.get_logger().warning(f"dropped command: {exc}", throttle_duration_sec=1.0)
            return
        self.commands += 1
        self._new += 1

    def _on_trajectory(self, msg: JointTrajectory) -> None:
        try:
            q, lead = joint_trajectory_from_msg(msg, self.names)
        except MessageError as exc:
            self.dropped += 1
            self.get_logger().warning(f"dropped command: {exc}", throttle_duration_sec=1.0)
            return
        now = self.get_clock().now().nanoseconds * 1e-9
        self._segment = next_segment(self._segment, self.q_target, now, q, lead)
        self.commands += 1
        self._new += 1

    def _on_forward(self, msg: Float64MultiArray) -> None:
        try:
            q = forward_position_from_msg(msg, len(self.names))
        except MessageError as exc:
            self.dropped += 1
            self.get_logger().warning(f"dropped command: {exc}", throttle_duration_sec=1.0)
            return
        self.q_target = np.empty_like(q)
        self.q_target[self.order] = q
        self.commands += 1
        self._new += 1

    def _target(self, now: float) -> np.ndarray:
        """The set-point now: a trajectory segment is followed linearly over its lead."""
        return self.q_target if self._segment is None else self._segment.at(now)

    def _driver_status(self) -> None:
        self.pub_enable.publish(Bool(data=True))
        self.pub_fault.publish(Bool(data=False))

    def _tick(self) -> None:
        now = self.get_clock().now().nanoseconds * 1e-9
        state = self.arm.step(self._target(now))
        if self.commands:  # from the first command on
            self.per_tick.append((now, self._new))
        self._new = 0
        stamp = sec_to_stamp(now)
        self.pub_js.publish(joint_command_to_msg(self.names, state.q, state.dq, stamp))

    def close(self) -> dict[int, int]:
        """Log and return the histogram of new commands per servo period."""
        hist = dict(sorted(Counter(min(n, 2) for _, n in self.per_tick).items()))
        self.get_logger().info(
            f"servo periods by new commands (0 / 1 / 2+): {hist.get(0, 0)} / {hist.get(1, 0)} "
            f"/ {hist.get(2, 0)}"
        )
        return hist

    def _setup_camera(self) -> None:
        from hrc_sim.camera import SyntheticD415, default_scene

        k = self.p["camera_decimation"]
        cam = SyntheticD415(seed=0)
        i = cam.intrinsics
        small = dataclasses.replace(i, width=i.width // k, height=i.height // k, fx=i.fx / k,
                                    fy=i.fy / k, cx=i.cx / k, cy=i.cy / k)  # fmt: skip
        self.camera = SyntheticD415(intrinsics=small, seed=0)
        self.scene = default_scene()
        self.pub_cloud = self.create_publisher(PointCloud2, topics.CLOUD, QoSProfile(depth=2))
        self.create_timer(1.0 / self.p["camera_rate_hz"], self._camera_tick)

    def _camera_tick(self) -> None:
        now = self.get_clock().now().nanoseconds * 1e-9
        frame = self.camera.render(self.scene, t=now - self.t0)
        self.pub_cloud.publish(arrays_to_pointcloud2(
            frame.xyz, frame.rgb, frame_id=self.p["camera_frame"], stamp=sec_to_stamp(now)))  # fmt: skip


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run hrc_sim sim_node``)."""
    return run_node(SimNode, args, fatal=(ParameterError,), fatal_code=2)


if __name__ == "__main__":
    sys.exit(main())
