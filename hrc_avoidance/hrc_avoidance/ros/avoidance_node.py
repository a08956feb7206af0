"""avoidance_node: joint states + human model + goal → :class:`AvoidanceLoop` → joint commands.

A thin shell: messages in, :class:`hrc_avoidance.loop.AvoidanceLoop` (gates, freshness, goal
sequencing, controller, fallback, final clamp, safety shield — all pure and shared with the
offline runner), messages out. The loop runs at a fixed period phase-locked to the model
arrivals (:mod:`hrc_avoidance.ros.schedule`). Every input keeps its own stamp (ROS time); a
joint state stamped 0 is taken at its receive time. Models arrive raw: the sphere count is
read from the CDR bytes before the message is decoded (a 1000-sphere model took 13 ms).
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped
from hrc_kinematics.transforms import homogeneous, rpy_to_matrix
from hrc_ros.conversions import human_model_from_msg, joint_command_to_msg, joint_state_to_arrays
from hrc_ros.errors import MessageError, ParameterError
from hrc_ros.params import declare_params
from hrc_ros.spin import run_node
from hrc_ros.stamps import sec_to_stamp, stamp_to_sec
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from hrc_avoidance.controllers import make_controller
from hrc_avoidance.errors import AvoidanceError
from hrc_avoidance.gates import DropReason, GateParams
from hrc_avoidance.loop import AvoidanceLoop, Task, warm_up
from hrc_avoidance.ros import conversions as cv
from hrc_avoidance.ros.avoidance_params import PARAMS, load_controller_config
from hrc_avoidance.ros.schedule import PhaseLock
from hrc_avoidance.shield import ShieldParams
from hrc_interfaces.msg import AvoidanceStatus
from hrc_interfaces.msg import HumanModel as HumanModelMsg
from hrc_kinematics import KinematicsError, load_robot
from hrc_ros import topics


class AvoidanceNode(Node):
    """CLIKFR/NMPC avoidance behind the ROS topics of the hrc graph."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("avoidance_node", **node_kwargs)
        p = self.p = declare_params(self, PARAMS)
        try:
            self.robot = load_robot(p["robot"])
        except KinematicsError as exc:
            raise ParameterError(self.get_name(), [f"robot: {exc}"]) from None
        self.T = 1.0 / p["rate_hz"]
        cfg = load_controller_config(p["controller_config"])
        try:
            self.ctrl = make_controller(p["controller"], self.robot, cfg, period=self.T,
                                        delay_samples=int(p["delay_samples"]))  # fmt: skip
        except AvoidanceError as exc:
            raise ParameterError(self.get_name(), [f"controller: {exc}"]) from None
        poses = np.asarray(p["poses"], float).reshape(-1, 6)
        task = Task(goals=tuple(homogeneous(rpy_to_matrix(x[3:]), x[:3]) for x in poses),
                    duration=p["duration"], cycle=p["cycle"],
                    tolerance_position=p["tolerance_position"],
                    tolerance_orientation=p["tolerance_orientation"])  # fmt: skip
        gates = GateParams(max_model_age=p["max_model_age"], future_skew=p["future_skew"],
                           joint_state_timeout=p["joint_state_timeout"],
                           max_sphere_speed=p["max_sphere_speed"], max_spheres=int(p["max_spheres"]))  # fmt: skip
        # Before any subscription: compile every kernel now, not in the first control periods.
        warm = warm_up(self.robot, self.ctrl, task, period=self.T,
                       delay_samples=int(p["delay_samples"]))  # fmt: skip
        self.loop = AvoidanceLoop(self.robot, self.ctrl, task, period=self.T,
                                  delay_samples=int(p["delay_samples"]), gates=gates,
                                  shield=ShieldParams(mode=p["shield"], new_track_s=p["shield_new_track_s"]))  # fmt: skip
        self.names = list(self.robot.joint_names)
        self.model_latency, self.model_stamp = np.inf, None
        self.sync = PhaseLock(self.T, max_adjust=p["sync_max_adjust"], margin_s=p["sync_margin"],
                              quantile=p["sync_quantile"], servo_guard_s=p["servo_guard"],
                              early=bool(p["sync_early"]))  # fmt: skip
        self.done, self.mode, self.t_goal, self.errors = False, None, np.inf, 0
        self._warned: dict[str, float] = {}
        self.pub_cmd = self.create_publisher(JointState, topics.JOINT_COMMAND, topics.COMMAND_QOS)
        self.pub_status = self.create_publisher(AvoidanceStatus, topics.STATUS, 10)
        self.pub_markers = self.create_publisher(MarkerArray, topics.MARKERS_ARM, 1)
        self.markers = cv.CapsuleMarkers(self.robot.base_frame)
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_js, topics.COMMAND_QOS)
        self.create_subscription(HumanModelMsg, topics.HUMAN_MODEL, self._on_model, 2, raw=True)
        self.create_subscription(PoseStamped, topics.GOAL, self._on_goal, 2)
        self.stale_timers = 0
        self.timer = self.create_timer(self.T, self._on_timer)
        self.get_logger().info(f"{self.ctrl.name} at {p['rate_hz']} Hz on {self.robot.name}, "
                               f"shield {p['shield']}, ready (warm-up {warm:.2f} s)")  # fmt: skip

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _warn(self, what: str, why: object) -> None:
        """One warning per input kind and second (rclpy's throttle would share one call site)."""
        t = time.monotonic()
        if t - self._warned.get(what, -np.inf) >= 1.0:
            self._warned[what] = t
            self.get_logger().warning(f"dropped {what}: {why}")

    def _on_js(self, msg: JointState) -> None:
        now = self._now()
        self.sync.on_servo(now)
        try:
            q, dq = joint_state_to_arrays(msg, self.names)
        except MessageError as exc:
            return self._warn("joint state", f"{exc} ({self.loop.drop(DropReason.JOINT_INVALID)})")
        stamp = stamp_to_sec(msg.header.stamp) or now
        if (why := self.loop.joint_state(q, dq, stamp, now)) is not None:
            return self._warn("joint state", f"{why} (stamp {stamp:.3f}, now {now:.3f})")
        self._early(now)  # a servo tick passed: a waiting model's servo period may have begun

    def _on_model(self, raw: bytes) -> None:
        now = self._now()
        try:
            n = cv.cdr_first_sequence_length(raw)
            if (why := self.loop.model_size(n, 0)) is not None:
                return self._warn("human model", f"{why} ({n} spheres, not decoded)")
            msg = deserialize_message(raw, HumanModelMsg)
            if (why := self.loop.model_size(len(msg.spheres), len(msg.planes))) is not None:
                return self._warn("human model", f"{why} ({len(msg.planes)} planes)")
            model = human_model_from_msg(msg)
            if model.frame != self.robot.base_frame:
                raise MessageError(f"frame {model.frame!r} is not {self.robot.base_frame!r}")
        except (MessageError, ValueError) as exc:
            return self._warn("human model", f"{exc} ({self.loop.drop(DropReason.MODEL_INVALID)})")
        if (why := self.loop.human_model(model, now)) is not None:
            return self._warn("human model", f"{why} (age {now - model.stamp:.3f} s)")
        self.model_stamp, self.model_latency = msg.header.stamp, now - model.stamp
        self.sync.on_model(now)
        self._early(now)

    def _early(self, now: float) -> None:
        """Step now or sooner than scheduled for a model that is in (``PhaseLock.early_step``)."""
        at = self.sync.early_step(now)  # the scheduled step is the model's deadline
        if at <= now + 0.0005:
            self._step(now)
        elif math.isfinite(at):
            self.timer.timer_period_ns = max(round((at - now) * 1e9), 100_000)
            self.timer.reset()

    def _on_goal(self, msg: PoseStamped) -> None:
        try:
            self.loop.set_goal(cv.pose_from_msg(msg, self.robot.base_frame), self._now())
        except MessageError as exc:
            self._warn("goal", f"{exc} ({self.loop.drop('goal_invalid')})")

    def _on_timer(self) -> None:
        now = self._now()
        if self.sync.stale_timer(now):  # fired for a step an early one already made
            self.stale_timers += 1
            self.get_logger().info(f"timer event of an early-stepped period ignored "
                                   f"({self.stale_timers} so far)", throttle_duration_sec=5.0)  # fmt: skip
            self.timer.timer_period_ns = max(round((self.sync.fire_time(now) - now) * 1e9),
                                             1_000_000)  # fmt: skip
            self.timer.reset()
            return
        self._step(now)

    def _step(self, now: float) -> None:
        period_ns = max(round(self.sync.step(now) * 1e9), 1_000_000)
        if self.timer.timer_period_ns != period_ns:
            self.timer.timer_period_ns = period_ns
        self.timer.reset()
        out = self.loop.tick(now)
        if out is None:
            return  # no joint state yet: nothing to hold
        st, stamp = out.status, sec_to_stamp(now)
        self.pub_cmd.publish(joint_command_to_msg(self.names, out.q, out.dq, stamp))
        self.sync.published(self._now())
        if st.controller_errors > self.errors:
            self.errors = st.controller_errors
            self.get_logger().error(f"controller {self.ctrl.name} failed ({self.errors} so far), "
                                    f"braking: {self.loop.last_error}", throttle_duration_sec=1.0)  # fmt: skip
        mode = (st.command.mode, st.stop_reason)
        if mode != self.mode:
            # Functional redundancy can flip full_pose/position_only every period near its
            # threshold (thesis 4.51-4.53 has no hysteresis): those flips are debug, stops are info.
            stop_changed = self.mode is None or mode[1] != self.mode[1]
            log = self.get_logger().info if stop_changed else self.get_logger().debug
            why = f" ({st.stop_reason}, model age {st.model_age * 1e3:.0f} ms)" if mode[1] else ""
            log(f"mode {st.command.mode}{why}")
            self.mode = mode
        self.pub_status.publish(cv.status_to_msg(
            st, controller=self.ctrl.name, shield_mode=self.p["shield"], frame=self.robot.base_frame,
            stamp=stamp, model_latency=self.model_latency, model_stamp=self.model_stamp))  # fmt: skip
        if st.goal_reached and not np.isfinite(self.t_goal):
            self.t_goal = now
            self.get_logger().info("goal reached")
        if 0 <= self.p["exit_after_goal"] <= now - self.t_goal:
            self.done = True
        js = self.loop.inputs.js
        if js is not None:
            s = self.robot.state(js[0])
            self.pub_markers.publish(self.markers.update(s.capsule_segments, s.capsule_radii,
                                                         stamp))  # fmt: skip


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run hrc_avoidance avoidance_node``)."""
    return run_node(AvoidanceNode, args, fatal=(ParameterError,), fatal_code=2)


if __name__ == "__main__":
    sys.exit(main())
