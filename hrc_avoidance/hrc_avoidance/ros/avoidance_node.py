"""avoidance_node: a 30 Hz loop — joint states + human model + task → guarded joint commands.

Safety at the ROS boundary: a human model that would be older than ``max_model_age`` before
the next step (or none yet), or joint states older than ``joint_state_timeout``, makes the
node brake at the acceleration limits to a stop (mode ``stopping`` then ``stopped``); it
resumes when both are fresh again, with the reference clock paused while stopped. Every
command is clamped to the limits.

The model age is checked one period ahead (``age + T <= max_model_age``) because a command
is executed over the period after its step: checking ``age`` alone let a model go up to T
past ``max_model_age`` before braking began, and the stop came 190-225 ms after the last
camera frame under load (the dropout test needs <= max_model_age + 100 ms). In normal
operation the age is 10-30 ms (hrc bench graph), far below 0.1 s − T. The loop runs at a fixed
period T phase-locked to the model arrivals (:mod:`hrc_avoidance.ros.schedule`), so the arm
gets one command per servo period.

A controller that raises (a solver error, model content it cannot handle) or returns a
non-finite command does not end the node: the error is logged, that period brakes like a stale
model (``brake_step``), it is counted in the status ``fallbacks`` (with the controller's own
fallbacks) and the controller is reset before its next step.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from typing import Any

import numpy as np
import yaml
from geometry_msgs.msg import PoseStamped
from hrc_kinematics.obstacles import HumanModel
from hrc_kinematics.trajectory import LinePoseReference, pose_error
from hrc_kinematics.transforms import homogeneous, rpy_to_matrix
from hrc_perception.ros.conversions import human_model_from_msg, sec_to_stamp
from hrc_perception.ros.errors import MessageError, ParameterError
from hrc_perception.ros.params import Param, declare_params, in_range, one_of, positive
from hrc_perception.ros.spin import run_node
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from hrc_avoidance.controllers import available_controllers, make_controller
from hrc_avoidance.errors import AvoidanceError
from hrc_avoidance.interface import ArmState, Command, Mode
from hrc_avoidance.ros.conversions import (
    capsule_markers,
    joint_command_to_msg,
    joint_state_to_arrays,
    pose_from_msg,
    status_to_msg,
)  # fmt: skip
from hrc_avoidance.ros.safety import brake_step, clamp_command
from hrc_avoidance.ros.schedule import PhaseLock, model_is_fresh
from hrc_interfaces.msg import AvoidanceStatus
from hrc_interfaces.msg import HumanModel as HumanModelMsg
from hrc_kinematics import KinematicsError, load_robot


def _poses(v: Any) -> str | None:
    ok = isinstance(v, list) and len(v) >= 6 and len(v) % 6 == 0 and np.isfinite(v).all()
    return None if ok else f"must be 6k finite numbers [x, y, z, roll, pitch, yaw]..., got {v!r}"


PARAMS = (
    Param("robot", "elfin5", "Robot model name or file.", read_only=True),
    Param("controller", "clikfr", "Controller: " + ", ".join(available_controllers()),
          lambda v: one_of(*available_controllers())(v), read_only=True),
    Param("controller_config", "", "Optional YAML mapping of controller parameters.", read_only=True),
    Param("rate_hz", 30.0, "Control rate (Hz).", in_range(1.0, 500.0), read_only=True),
    Param("delay_samples", 0, "Command delay of the arm in periods (τ_d).", read_only=True),
    Param("poses", [0.4, 0.1, 0.3, np.pi, 0.0, np.pi / 2], "Task poses, 6 per pose "
          "[x, y, z (m), roll, pitch, yaw (rad)] in the base frame, visited in turn.", _poses),
    Param("cycle", False, "Start again at the first pose after the last one."),
    Param("duration", 4.0, "Reference duration (s) of each move.", positive),
    Param("tolerance_position", 0.005, "Goal reached below this tool position error (m).", positive),
    Param("tolerance_orientation", 0.05, "… and this orientation error (rad).", positive),
    Param("max_model_age", 0.1, "Brake when the human model would be older than this (s) "
          "before the next step.", positive),
    Param("joint_state_timeout", 0.1, "Brake when joint states are older than this (s).", positive),
    Param("sync_max_adjust", 0.04, "ε: the period may change by this fraction per step to "
          "phase-lock the loop to the model arrivals (0: a free-running 1/rate_hz timer).",
          in_range(0.0, 0.2), read_only=True),
    Param("sync_margin", 0.0015, "Step this long (s) after the learned sync_quantile of the "
          "model arrivals.", in_range(0.0, 0.015), read_only=True),
    Param("sync_quantile", 1.0, "Quantile of the model arrival jitter the step waits for.",
          in_range(0.5, 1.0), read_only=True),
    Param("servo_guard", 0.003, "Keep each command this far (s) from the arm's servo ticks "
          "(seen as /joint_states at rate_hz; 0: off).", in_range(0.0, 0.008), read_only=True),
    Param("exit_after_goal", -1.0, "End the node this many seconds after the final goal is "
          "reached (< 0: never; the demo uses it to end the run).", read_only=True),
)  # fmt: skip


class AvoidanceNode(Node):
    """CLIKFR/NMPC avoidance behind the ROS topics of the hrc graph."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("avoidance_node", **node_kwargs)
        self.p = declare_params(self, PARAMS)
        try:
            self.robot = load_robot(self.p["robot"])
        except KinematicsError as exc:
            raise ParameterError(self.get_name(), [f"robot: {exc}"]) from None
        self.T = 1.0 / self.p["rate_hz"]
        cfg: Any = {}
        if self.p["controller_config"]:
            try:
                with open(self.p["controller_config"]) as f:
                    cfg = yaml.safe_load(f) or {}
            except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
                reason = str(exc).replace("\n", " ")
                raise ParameterError(self.get_name(), [f"controller_config: {reason}"]) from None
            if not isinstance(cfg, dict):
                raise ParameterError(self.get_name(), ["controller_config: must hold a mapping"])
        try:
            self.ctrl = make_controller(self.p["controller"], self.robot, cfg, period=self.T,
                                        delay_samples=int(self.p["delay_samples"]))  # fmt: skip
        except AvoidanceError as exc:
            raise ParameterError(self.get_name(), [f"controller: {exc}"]) from None
        self.names = list(self.robot.joint_names)
        self.model, self.js, self.js_rx = None, None, -np.inf
        self.model_latency, self.model_rx = np.inf, -np.inf
        self.sync = PhaseLock(self.T, max_adjust=self.p["sync_max_adjust"],
                              margin_s=self.p["sync_margin"], quantile=self.p["sync_quantile"],
                              servo_guard_s=self.p["servo_guard"])  # fmt: skip
        self.controller_errors, self.ctrl_fallbacks = 0, 0
        self.model_stamp = None
        self.dropped = {"/joint_states": 0, "/hrc/human_model": 0, "/hrc/goal": 0}
        self.q_cmd = self.v_cmd = None
        self.reference, self.t_ref, self.goal_index, self.goal_reached = None, 0.0, 0, False
        self.running, self.done, self.mode, self.t_goal = False, False, None, np.inf
        cmd_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
        self.pub_cmd = self.create_publisher(JointState, "/hrc/joint_command", cmd_qos)
        self.pub_status = self.create_publisher(AvoidanceStatus, "/hrc/status", 10)
        self.pub_markers = self.create_publisher(MarkerArray, "/hrc/markers/arm", 1)
        self.create_subscription(JointState, "/joint_states", self._on_js, cmd_qos)
        self.create_subscription(HumanModelMsg, "/hrc/human_model", self._on_model, 2)
        self.create_subscription(PoseStamped, "/hrc/goal", self._on_goal, 2)
        self.timer = self.create_timer(self.T, self._on_timer)
        self.get_logger().info(f"{self.ctrl.name} at {self.p['rate_hz']} Hz on {self.robot.name}")

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _pose(self, i: int) -> np.ndarray:
        v = np.asarray(self.get_parameter("poses").value, float)[6 * i : 6 * i + 6]
        return homogeneous(rpy_to_matrix(v[3:]), v[:3])

    def _start_move(self, T_goal: np.ndarray) -> None:
        self.reference = LinePoseReference(self.robot.fk(self.q_cmd), T_goal, self.p["duration"])
        self.t_ref, self.goal_reached = 0.0, False

    def _on_js(self, msg: JointState) -> None:
        try:
            self.js = joint_state_to_arrays(msg, self.names)
        except MessageError as exc:
            self.dropped["/joint_states"] += 1
            self.get_logger().warning(f"dropped joint state: {exc}", throttle_duration_sec=1.0)
            return
        self.js_rx = self._now()
        self.sync.on_servo(self.js_rx)
        if self.q_cmd is None:  # first state: commands start from where the arm is
            self.q_cmd, self.v_cmd = self.js[0].copy(), np.zeros(len(self.names))
            self._start_move(self._pose(0))

    def _on_model(self, msg: HumanModelMsg) -> None:
        try:
            model = human_model_from_msg(msg)
            if model.frame != self.robot.base_frame:
                raise MessageError(
                    f"frame {model.frame!r} is not the base {self.robot.base_frame!r}"
                )
        except MessageError as exc:
            self.dropped["/hrc/human_model"] += 1
            self.get_logger().warning(f"dropped human model: {exc}", throttle_duration_sec=1.0)
            return
        self.model, self.model_stamp = model, msg.header.stamp
        self.model_rx = self._now()
        self.model_latency = self.model_rx - model.stamp
        self.sync.on_model(self.model_rx)

    def _on_timer(self) -> None:
        now = self._now()
        period_ns = max(round(self.sync.step(now) * 1e9), 1_000_000)
        if self.timer.timer_period_ns != period_ns:
            self.timer.timer_period_ns = period_ns
        self.timer.reset()
        self._tick(now)

    def _on_goal(self, msg: PoseStamped) -> None:
        try:
            T_goal = pose_from_msg(msg, self.robot.base_frame)
        except MessageError as exc:
            self.dropped["/hrc/goal"] += 1
            self.get_logger().warning(f"dropped goal: {exc}")
            return
        if self.q_cmd is not None:
            self._start_move(T_goal)

    def _tick(self, now: float) -> None:
        if self.q_cmd is None:
            return  # no joint state yet: nothing to hold
        age = now - self.model.stamp if self.model is not None else np.inf
        fresh = model_is_fresh(age, self.T, self.p["max_model_age"]) and (
            now - self.js_rx <= self.p["joint_state_timeout"]
        )
        cmd = self._control() if fresh else None
        if cmd is not None:
            q, v = clamp_command(cmd.q, self.q_cmd, self.v_cmd, self.robot.limits, self.T)
            self.t_ref += self.T
        else:
            self.running = False
            q, v = brake_step(self.q_cmd, self.v_cmd, self.robot.limits, self.T)
            mode = Mode.STOPPING if np.any(v != 0) else Mode.STOPPED
            cmd = Command(q=q, dq=v, mode=mode, min_distance=float("nan"))
        cmd = dataclasses.replace(cmd, fallbacks=self.ctrl_fallbacks + self.controller_errors)
        self.q_cmd, self.v_cmd = q, v
        if cmd.mode != self.mode:
            why = f" (model age {age * 1e3:.0f} ms)" if not fresh else ""
            self.get_logger().info(f"mode {cmd.mode}{why}")
            self.mode = cmd.mode
        stamp = sec_to_stamp(now)
        self.pub_cmd.publish(joint_command_to_msg(self.names, q, v, stamp))
        self.sync.published(self._now())
        e = pose_error(self.reference.goal, self.robot.fk(self.js[0]))
        ep, er = float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))
        if (
            not self.goal_reached
            and ep < self.p["tolerance_position"]
            and er < self.p["tolerance_orientation"]
        ):
            self._next_goal()
        self.pub_status.publish(status_to_msg(
            cmd, controller=self.ctrl.name, frame=self.robot.base_frame, stamp=stamp,
            position_error=ep, orientation_error=er, model_age=age, model_latency=self.model_latency, model_stamp=self.model_stamp,
            goal_reached=self.goal_reached,
        ))  # fmt: skip
        if 0 <= self.p["exit_after_goal"] <= now - self.t_goal:
            self.done = True
        st = self.robot.state(self.js[0])
        self.pub_markers.publish(capsule_markers(st.capsule_segments, st.capsule_radii,
                                                 self.robot.base_frame, stamp))  # fmt: skip

    def _control(self) -> Command | None:
        """One controller step on fresh inputs; None (brake) if the controller failed."""
        state = ArmState(q=self.js[0], dq=self.js[1], t=self.t_ref)
        t0 = time.perf_counter()
        try:
            if not self.running:
                self.ctrl.reset(state)
                self.running = True
            cmd = self.ctrl.step(state, self._model_on_reference_clock(), self.reference)
            if np.shape(cmd.q) != (len(self.names),) or not np.isfinite(cmd.q).all():
                raise ValueError(f"non-finite or mis-shaped command q={cmd.q!r}")
        except Exception as exc:  # any controller failure: brake this period, keep running
            self.controller_errors += 1
            self.get_logger().error(
                f"controller {self.ctrl.name} failed ({self.controller_errors} so far), "
                f"braking: {type(exc).__name__}: {exc}", throttle_duration_sec=1.0,
            )  # fmt: skip
            return None
        self.ctrl_fallbacks = int(cmd.fallbacks)
        # The node measures the step: CLIKFR leaves Command.solve_time_s at 0.
        return dataclasses.replace(cmd, solve_time_s=time.perf_counter() - t0)

    def _model_on_reference_clock(self) -> HumanModel:
        """The human model with its stamp moved onto the clock of ``ArmState.t``.

        Controllers predict spheres to the state's time as c + v·(t − stamp). ``ArmState.t`` is the
        reference time (s since the move began, paused while braking); the model's stamp is ROS
        time. Passing both unconverted predicted every moving sphere ~1.8e9 s away: the demo's
        independent separation showed −49 mm while the controller reported 200 mm.
        """
        return dataclasses.replace(self.model, stamp=self.model.stamp - self._now() + self.t_ref)

    def _next_goal(self) -> None:
        n = len(self.get_parameter("poses").value) // 6
        if self.goal_index + 1 < n or self.get_parameter("cycle").value:
            self.goal_index = (self.goal_index + 1) % n
            self._start_move(self._pose(self.goal_index))
        else:
            self.goal_reached, self.t_goal = True, self._now()
            self.get_logger().info("goal reached")


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run hrc_avoidance avoidance_node``)."""
    return run_node(AvoidanceNode, args, fatal=(ParameterError,), fatal_code=2)


if __name__ == "__main__":
    sys.exit(main())
