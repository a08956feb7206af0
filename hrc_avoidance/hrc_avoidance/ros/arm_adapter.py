"""arm_adapter: ``/hrc/joint_command`` → the command interface of a real arm's controller.

``interface`` picks what the arm's driver takes (topics in :mod:`hrc_ros.topics`):

* ``joint_trajectory``: a one-point ``trajectory_msgs/JointTrajectory`` (positions +
  velocities by joint name, ``time_from_start`` = one control period or ``lead``, header stamp
  zero = "start on receipt") on ``elfin_arm_controller/joint_trajectory``: Han's Robot's
  elfin_robot_ros2 runs ``elfin_arm_controller``, a ros2_control JointTrajectoryController
  with a position command interface. Its ``/joint_goal`` topic is also a JointState but
  *plans a move*, so a plain remap of our commands onto it would be wrong.
* ``forward_position``: ``std_msgs/Float64MultiArray`` ordered by ``joints`` on
  ``forward_position_controller/commands`` (ros2_control's forward command controller). It
  writes each array to the hardware as it comes, so with ``stream_rate_hz`` set to the
  controller's update rate the adapter streams the set-point path a trajectory controller
  would follow (from the set-point now to each command over ``lead``,
  :mod:`hrc_avoidance.setpoint`) instead of a 30 Hz staircase (a step of up to v_max·T in one
  servo tick).
* ``joint_state``: the JointState command as it is, on ``arm/joint_command``.

The Elfin driver reports ``enable_state`` and ``fault_state`` (std_msgs/Bool). While the
servos are reported disabled or a fault is active, commands are not forwarded (counted and
logged): a trajectory sent to a disabled arm would start when it is enabled, from wherever
the avoidance loop was then. With ``require_enabled`` nothing is forwarded until the driver
said it is enabled.
"""

from __future__ import annotations

import sys
from typing import Any

from hrc_ros.conversions import (
    forward_position_to_msg,
    joint_state_to_arrays,
    joint_trajectory_to_msg,
)
from hrc_ros.errors import MessageError, ParameterError
from hrc_ros.params import Param, declare_params, in_range, one_of, string_list
from hrc_ros.spin import run_node
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from hrc_avoidance.setpoint import Segment, next_segment
from hrc_ros import topics

INTERFACES = tuple(topics.ARM_INTERFACES)
ELFIN_JOINTS = [f"elfin_joint{i}" for i in range(1, 7)]

PARAMS = (
    Param("interface", "joint_trajectory", "What the arm takes: " + ", ".join(INTERFACES),
          one_of(*INTERFACES), read_only=True),
    Param("joints", ELFIN_JOINTS, "The controller's joints, in its order (the order of a "
          "Float64MultiArray).", lambda v: string_list(v) or (None if v else "empty"),
          read_only=True),
    Param("rate_hz", 30.0, "Rate of the commands (Hz): time_from_start is one period.",
          in_range(1.0, 1000.0), read_only=True),
    Param("lead", 0.0, "time_from_start (s) of each trajectory point (0: one period).",
          in_range(0.0, 1.0), read_only=True),
    Param("stream_rate_hz", 0.0, "forward_position: publish the interpolated set-point at "
          "this rate (the controller's update rate; 0: one array per command).",
          lambda v: None if v == 0 or 1.0 <= v <= 1000.0 else f"must be 0 or in [1, 1000], got {v!r}",
          read_only=True),
    Param("require_enabled", False, "Forward nothing until the driver reports enable_state "
          "true.", read_only=True),
)  # fmt: skip


class ArmAdapter(Node):
    """Republishes each joint command in the arm controller's interface."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("arm_adapter", **node_kwargs)
        self.p = declare_params(self, PARAMS)
        self.joints = list(self.p["joints"])
        if len(set(self.joints)) != len(self.joints):
            raise ParameterError(self.get_name(), [f"joints: duplicate names {self.joints}"])
        self.lead = self.p["lead"] or 1.0 / self.p["rate_hz"]
        self.interface = self.p["interface"]
        self.enabled: bool | None = None  # unknown until the driver says
        self.fault = False
        self.forwarded = self.dropped = self.held = 0
        self.streamed = 0
        self._segment: Segment | None = None
        self.stream = self.interface == "forward_position" and self.p["stream_rate_hz"] > 0
        typ = {"joint_trajectory": JointTrajectory, "forward_position": Float64MultiArray,
               "joint_state": JointState}[self.interface]  # fmt: skip
        out = topics.ARM_INTERFACES[self.interface]
        self.pub = self.create_publisher(typ, out, topics.COMMAND_QOS)
        self.create_subscription(JointState, topics.JOINT_COMMAND, self._on_command,
                                 topics.COMMAND_QOS)  # fmt: skip
        self.create_subscription(Bool, topics.ENABLE_STATE, self._on_enable, 1)
        self.create_subscription(Bool, topics.FAULT_STATE, self._on_fault, 1)
        if self.stream:
            self.create_timer(1.0 / self.p["stream_rate_hz"], self._on_stream)
        how = f", streamed at {self.p['stream_rate_hz']:g} Hz" if self.stream else ""
        self.get_logger().info(
            f"{topics.JOINT_COMMAND} → {self.interface} on {self.pub.topic_name} "
            f"(lead {self.lead * 1e3:.1f} ms{how})"
        )

    def _on_enable(self, msg: Bool) -> None:
        if msg.data != self.enabled:
            self.get_logger().info(f"driver: servos {'enabled' if msg.data else 'disabled'}")
        self.enabled = bool(msg.data)

    def _on_fault(self, msg: Bool) -> None:
        if msg.data != self.fault:
            self.get_logger().warning(f"driver: fault {'active' if msg.data else 'cleared'}")
        self.fault = bool(msg.data)

    def ready(self) -> bool:
        """Commands go to the arm: no fault, and enabled (or not known, unless required)."""
        enabled = self.enabled if self.p["require_enabled"] else self.enabled is not False
        return bool(enabled) and not self.fault

    def _on_command(self, msg: JointState) -> None:
        if not self.ready():
            self._segment = None  # re-enabled: start from the next command, not an old path
            self.held += 1
            self.get_logger().warning(
                f"holding commands: servos enabled {self.enabled}, fault {self.fault} "
                f"({self.held} so far)", throttle_duration_sec=1.0)  # fmt: skip
            return
        try:
            if self.stream:
                q, _ = joint_state_to_arrays(msg, self.joints, need_velocity=True)
                now = self._now()
                self._segment = next_segment(self._segment, q, now, q, self.lead)
            else:
                self.pub.publish(self.convert(msg))
        except (MessageError, ValueError) as exc:
            self.dropped += 1
            self.get_logger().warning(f"dropped command: {exc}", throttle_duration_sec=1.0)
            return
        self.forwarded += 1

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_stream(self) -> None:
        """One set-point of the path, until the last command's segment has ended."""
        seg, now = self._segment, self._now()
        if seg is None or not self.ready():
            return
        if now > seg.t0 + seg.duration + 1.0 / self.p["stream_rate_hz"]:
            return  # the controller holds the last array
        self.pub.publish(forward_position_to_msg(self.joints, self.joints, seg.at(now)))
        self.streamed += 1

    def convert(self, msg: JointState) -> JointTrajectory | Float64MultiArray | JointState:
        """One joint command in the configured interface.

        Raises:
            JointStateMessageError: a joint of ``joints`` missing, wrong lengths, non-finite.
        """
        q, dq = joint_state_to_arrays(msg, self.joints, need_velocity=True)
        if self.interface == "joint_trajectory":
            return joint_trajectory_to_msg(self.joints, q, dq, self.lead)
        if self.interface == "forward_position":
            return forward_position_to_msg(self.joints, self.joints, q)
        return msg


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run hrc_avoidance arm_adapter``)."""
    return run_node(ArmAdapter, args, fatal=(ParameterError,), fatal_code=2)


if __name__ == "__main__":
    sys.exit(main())
