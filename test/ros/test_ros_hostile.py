"""End to end against hostile inputs (issue 13 defects 1, 2, 4, 5) and the shield (issue 10).

Real rclpy nodes in this process: the avoidance node, the simulated arm (or the test's own
joint states) and a probe that publishes human models as a hostile or fast person would and
records every command and status. Every published command is checked against the elfin5
limits (velocity from consecutive command positions, acceleration from their change).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np
import pytest
from hrc_avoidance.ros.avoidance_node import AvoidanceNode
from hrc_kinematics.obstacles import HumanModel
from hrc_kinematics.separation import separation
from hrc_ros.conversions import human_model_to_msg
from hrc_ros.spin import make_executor
from hrc_ros.stamps import sec_to_stamp, stamp_to_sec
from hrc_sim.ros.sim_node import SimNode
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from hrc_interfaces.msg import AvoidanceStatus
from hrc_interfaces.msg import HumanModel as HumanModelMsg
from hrc_kinematics import load_robot

pytestmark = pytest.mark.ros

ELFIN = load_robot("elfin5")
NAMES = list(ELFIN.joint_names)
Q0 = np.array([-0.852, -0.3, 1.334, 0.0, 1.508, 0.719])
GOAL = [0.35, 0.4, 0.3, math.pi, 0.0, math.pi / 2]
T = 1 / 30
BASE = ELFIN.base_frame


class Probe(Node):
    def __init__(self, context) -> None:
        super().__init__("hostile_probe", context=context)
        rel = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.commands: list[tuple[float, JointState]] = []
        self.status: list[tuple[float, AvoidanceStatus]] = []
        self.joint_states: list[tuple[float, JointState]] = []
        for topic, typ, sink in (("/hrc/joint_command", JointState, self.commands),
                                 ("/hrc/status", AvoidanceStatus, self.status),
                                 ("/joint_states", JointState, self.joint_states)):  # fmt: skip
            self.create_subscription(typ, topic, self._keep(sink), rel)
        self.pub_model = self.create_publisher(HumanModelMsg, "/hrc/human_model", 5)
        self.pub_js = self.create_publisher(JointState, "/joint_states", 5)

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _keep(self, sink: list) -> Callable:
        return lambda m: sink.append((self.now(), m))

    def model(self, model: HumanModel) -> None:
        self.pub_model.publish(human_model_to_msg(model))


class Cell:
    """avoidance node (+ sim arm unless ``sim=False``) + probe on one executor."""

    def __init__(self, context, *, sim: bool = True, **params: object) -> None:
        kw = dict(poses=GOAL, duration=3.0, **params)
        self.avoid = AvoidanceNode(context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in kw.items()])  # fmt: skip
        self.nodes: list[Node] = [self.avoid]
        if sim:
            self.nodes.append(SimNode(context=context, parameter_overrides=[
                Parameter("q0", value=Q0.tolist())]))  # fmt: skip
        self.probe = Probe(context)
        self.nodes.append(self.probe)
        self.ex = make_executor(context=context)
        for n in self.nodes:
            self.ex.add_node(n)

    def spin(self, seconds: float, every: Callable[[float], None] | None = None) -> None:
        """Spin; call ``every(now)`` at ~30 Hz (the hostile publisher)."""
        end = time.monotonic() + seconds
        nxt = time.monotonic()
        while time.monotonic() < end:
            if every is not None and time.monotonic() >= nxt:
                every(self.probe.now())
                nxt += T
            self.ex.spin_once(timeout_sec=0.005)

    def close(self) -> None:
        self.ex.shutdown(timeout_sec=1.0)
        for n in self.nodes:
            n.destroy_node()


def _far(now: float) -> HumanModel:
    return HumanModel(centers=[[-1.5, -1.5, 1.0]], radii=[0.05], stamp=now, frame=BASE)


def _commands(probe: Probe) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.array([stamp_to_sec(m.header.stamp) for _, m in probe.commands])
    q = np.array([m.position for _, m in probe.commands])
    v = np.array([m.velocity for _, m in probe.commands])
    return t, q, v


def _assert_commands_within_limits(probe: Probe) -> None:
    _, q, v = _commands(probe)
    lim = ELFIN.limits
    assert len(q) > 10
    assert np.all(np.abs(v) <= lim.velocity + 1e-9), np.abs(v).max(axis=0)
    # each command's velocity is its step over the period; its change is bounded by a_max·T
    assert np.all(np.abs(np.diff(v, axis=0)) <= lim.acceleration * T + 1e-9)
    assert np.all(np.isfinite(q))


@pytest.fixture
def cell(ros_context):
    c = Cell(ros_context)
    yield c
    c.close()


def _first_stop_after(probe: Probe, t: float) -> float:
    """Stamp (the command's time) of the first braking status after ``t``."""
    stamps = ((stamp_to_sec(s.header.stamp), s) for _, s in probe.status)
    return next(ts for ts, s in stamps if ts > t and s.stop_reason)


def test_a_future_stamped_model_brakes_the_arm_within_max_age_plus_100_ms(cell):
    """Defect 1: a +1000 s stamp was fresh for ever; now it is dropped (model_future)."""
    good: list[float] = []

    def fine(now: float) -> None:
        good.append(now)
        cell.probe.model(_far(now))

    cell.spin(2.0, every=fine)
    assert any(s.stop_reason == "" for _, s in cell.probe.status[-10:]), [  # moving
        s.stop_reason for _, s in cell.probe.status[-10:]
    ]
    t_last_good = good[-1]  # the last good model's stamp
    cell.spin(1.0, every=lambda now: cell.probe.model(_far(now + 1000.0)))
    t_stop = _first_stop_after(cell.probe, t_last_good)
    assert t_stop - t_last_good <= 0.1 + 0.1, t_stop - t_last_good
    last = cell.probe.status[-1][1]
    assert last.stop_reason == "stale_model" and last.mode in ("stopping", "stopped")
    assert dict(zip(last.drop_reasons, last.drop_counts, strict=True))["model_future"] >= 5
    _assert_commands_within_limits(cell.probe)


def test_an_absurd_sphere_velocity_never_hides_the_person(cell):
    """Defect 2: v = 1e9 m/s predicted the person 730 km away; the model is now dropped and the
    arm, having no valid model, never moves toward where the person really is."""
    tool = ELFIN.fk(Q0)[:3, 3]

    def hostile(now: float) -> None:
        cell.probe.model(HumanModel(centers=[tool + np.array([0.0, 0.15, 0.0])], radii=[0.08],
                                    velocities=[[1e9, 0.0, 0.0]], stamp=now, frame=BASE))  # fmt: skip

    cell.spin(3.0, every=hostile)
    _, q, _ = _commands(cell.probe)
    assert np.abs(q - Q0).max() < 1e-9  # never moved
    last = cell.probe.status[-1][1]
    assert dict(zip(last.drop_reasons, last.drop_counts, strict=True))["model_speed"] >= 10


def test_a_1000_sphere_model_is_dropped_before_decoding_and_commands_keep_30_hz(cell):
    """Defect 5: a 1000-sphere model took 13 ms to decode and commands fell to 22 Hz."""
    rng = np.random.default_rng(0)
    huge = rng.uniform(-1.5, -1.0, (1000, 3))
    msg = human_model_to_msg(HumanModel(centers=huge, radii=np.full(1000, 0.05), frame=BASE))
    raw = bytearray(serialize_message(msg))  # published as bytes: the probe must not starve

    def flood(now: float) -> None:
        cell.probe.model(_far(now))
        st = sec_to_stamp(now)
        raw[4:8] = int(st.sec).to_bytes(4, "little", signed=True)
        raw[8:12] = int(st.nanosec).to_bytes(4, "little")
        cell.probe.pub_model.publish(bytes(raw))

    cell.spin(1.0, every=flood)
    n0, t0 = len(cell.probe.commands), cell.probe.now()
    cell.spin(3.0, every=flood)
    rate = (len(cell.probe.commands) - n0) / (cell.probe.now() - t0)
    assert 27.0 <= rate <= 33.0, (rate, n0, len(cell.probe.commands), len(cell.probe.status))
    last = cell.probe.status[-1][1]
    assert dict(zip(last.drop_reasons, last.drop_counts, strict=True))["model_size"] >= 20


def test_from_an_out_of_limit_joint_state_commands_never_exceed_v_max_or_a_max(ros_context):
    """Defect 4: joint 1 at its upper limit + 0.1 rad gave 11 commands at −3 rad/s (2·v_max)."""
    c = Cell(ros_context, sim=False)
    try:
        q_out = Q0.copy()
        q_out[0] = ELFIN.limits.upper[0] + 0.1
        state = {"q": q_out.copy()}

        def arm(now: float) -> None:  # a reading that follows the commands (no delay)
            if c.probe.commands:
                state["q"] = np.array(c.probe.commands[-1][1].position)
            c.probe.pub_js.publish(JointState(header=Header(stamp=sec_to_stamp(now)), name=NAMES,
                                              position=state["q"].tolist(), velocity=[0.0] * 6))  # fmt: skip
            c.probe.model(_far(now))

        c.spin(4.0, every=arm)
        _assert_commands_within_limits(c.probe)
        _, q, _ = _commands(c.probe)
        assert q[-1, 0] <= ELFIN.limits.upper[0] + 1e-9  # brought back inside
    finally:
        c.close()


def test_a_person_faster_than_the_arm_can_escape_finds_it_at_rest(ros_context):
    """The shield (tracked, the node's default): a sphere runs at 1.6 m/s at the moving
    forearm; at the first contact between the true sphere and the arm (from /joint_states)
    the arm is at rest (every capsule point slower than 1 mm/s)."""
    c = Cell(ros_context)
    try:
        c.spin(1.5, every=lambda now: c.probe.model(_far(now)))  # the arm starts moving
        js = c.probe.joint_states[-1][1]
        q_now = np.array(js.position)
        target = ELFIN.state(q_now).capsule_segments[1].mean(axis=0)  # the forearm
        v = np.array([0.0, -1.6, 0.0])
        start, t_start = target - v * 1.0, c.probe.now()  # seen 1.6 m away, at the arm in 1 s

        def person(now: float) -> HumanModel:
            return HumanModel(centers=[start + v * (now - t_start)], radii=[0.08],
                              velocities=[v], stamp=now, frame=BASE)  # fmt: skip

        c.spin(2.0, every=lambda now: c.probe.model(person(now)))
        contacts = []
        prev = None
        for _, m in c.probe.joint_states:
            t = stamp_to_sec(m.header.stamp)
            if t < t_start:
                continue
            q = np.array(m.position)
            seg = ELFIN.capsule_segments(q)
            if prev is not None and separation(ELFIN.state(q), person(t)).distance < 0:
                speed = np.linalg.norm(seg - prev[1], axis=-1).max() / max(t - prev[0], 1e-6)
                contacts.append((t, speed))
            prev = (t, seg)
        assert contacts, "the person never reached the arm (test set-up)"
        t_c = contacts[0][0]
        js_t = np.array([stamp_to_sec(m.header.stamp) for _, m in c.probe.joint_states])
        gap = np.diff(js_t[(js_t > t_c - 0.6) & (js_t < t_c + 0.1)]).max()
        if gap > 2.5 * T:  # the shield's arm model: a servo that follows each period
            pytest.skip(f"the simulated servo stalled {gap * 1e3:.0f} ms (machine overloaded)")
        assert max(s for _, s in contacts) <= 1e-3, contacts[:5]
        last = c.probe.status[-1][1]
        assert last.shield_mode == "tracked" and last.shield_interventions > 0
        _assert_commands_within_limits(c.probe)
    finally:
        c.close()
