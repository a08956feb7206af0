"""End to end: the shipped bag → perception → avoidance → simulated Elfin, real rclpy nodes.

All nodes run in this process on one executor (as ``hrc launch --mode single`` runs them), on
the test's own ROS domain. Tolerances are the spec's (30 Hz ± 10 %, stop within 100 ms of
max_model_age, separation ≥ 0); timeouts are generous for a loaded two-core machine. The sim
node stands in for the real Elfin driver: it samples the newest command at its own 30 Hz, so
it must get exactly one new command per period once the loop has locked.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hrc_avoidance.controllers import make_controller, register_controller
from hrc_avoidance.interface import Command
from hrc_avoidance.ros.avoidance_node import AvoidanceNode
from hrc_perception.ros.perception_node import PerceptionNode
from hrc_ros.conversions import arrays_to_pointcloud2
from hrc_ros.spin import make_executor
from hrc_ros.stamps import sec_to_stamp, stamp_to_sec
from hrc_sim.ros.bag_replay import BagReplay
from hrc_sim.ros.sim_node import SimNode
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState, PointCloud2, PointField
from visualization_msgs.msg import MarkerArray

from hrc_interfaces.msg import AvoidanceStatus
from hrc_interfaces.msg import HumanModel as HumanModelMsg

pytestmark = pytest.mark.ros

BAG = Path(__file__).resolve().parents[2] / "bags" / "synthetic_reach"
CONFIG = Path(str(resources.files("hrc_bringup") / "config" / "perception_synthetic.yaml"))
BACKGROUND = CONFIG.parent / "background_synthetic.npz"  # the empty cell: table objects static
# The demo task: the tool crosses the table (y -0.4 → +0.4 m) where the person reaches in.
GOAL = [0.35, 0.4, 0.3, math.pi, 0.0, math.pi / 2]
Q0 = [-0.852, -0.3, 1.334, 0.0, 1.508, 0.719]
NAMES = [f"elfin_joint{i}" for i in range(1, 7)]
T = 1 / 30


def _params(**kw: object) -> list[Parameter]:
    return [Parameter(k, value=v) for k, v in kw.items()]


class Probe(Node):
    """Records what the graph publishes (receive time on the ROS clock, message)."""

    def __init__(self, context) -> None:
        super().__init__("probe", context=context)
        rel = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        self.status: list[tuple[float, AvoidanceStatus]] = []
        self.commands: list[tuple[float, JointState]] = []
        self.models: list[tuple[float, HumanModelMsg]] = []
        self.joint_states: list[tuple[float, JointState]] = []
        self.arm_markers: list[tuple[float, MarkerArray]] = []
        for topic, typ, sink in (("/hrc/status", AvoidanceStatus, self.status),
                                 ("/hrc/joint_command", JointState, self.commands),
                                 ("/hrc/human_model", HumanModelMsg, self.models),
                                 ("/joint_states", JointState, self.joint_states),
                                 ("/hrc/markers/arm", MarkerArray, self.arm_markers)):  # fmt: skip
            self.create_subscription(typ, topic, self._keep(sink), rel)
        self.pub_cloud = self.create_publisher(
            PointCloud2, "/camera/camera/depth/color/points", QoSProfile(depth=2)
        )
        self.pub_js = self.create_publisher(JointState, "/joint_states", QoSProfile(depth=5))
        self.pub_cmd = self.create_publisher(JointState, "/hrc/joint_command", QoSProfile(depth=5))

    def _keep(self, sink: list) -> Callable:
        return lambda m: sink.append((self.get_clock().now().nanoseconds * 1e-9, m))


class Graph:
    """replay → perception → avoidance → sim (+ probe) on one events executor."""

    def __init__(self, context, **avoidance: object) -> None:
        self.replay = BagReplay(context=context, parameter_overrides=_params(
            bag=str(BAG), loop=True, start_delay=0.2))  # fmt: skip
        self.perception = PerceptionNode(
            context=context,
            parameter_overrides=_params(
                config=str(CONFIG), markers=False, background=str(BACKGROUND)
            ),
        )
        self.avoidance = AvoidanceNode(context=context, parameter_overrides=_params(
            poses=GOAL, duration=4.0, **avoidance))  # fmt: skip
        self.sim = SimNode(context=context, parameter_overrides=_params(q0=Q0))
        self.probe = Probe(context)
        self.nodes = [self.replay, self.perception, self.avoidance, self.sim, self.probe]
        self.ex = make_executor(context=context)
        for n in self.nodes:
            self.ex.add_node(n)

    def spin_until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.ex.spin_once(timeout_sec=0.02)
            if done():
                return True
        return False

    def spin_for(self, seconds: float) -> None:
        self.spin_until(lambda: False, seconds)

    def close(self) -> None:
        self.ex.shutdown(timeout_sec=1.0)
        for n in self.nodes:
            n.destroy_node()


@pytest.fixture
def graph(ros_context):
    # These tests are about the ROS path (rates, dropout, malformed input, the servo stream), so
    # the arm must move past the replayed person freely: shield off. The shield's graph tests
    # are in test_ros_hostile.py; its offline sweeps in hrc bench crossings / thesis.
    g = Graph(ros_context, shield="off")
    yield g
    g.close()


def test_plain_tracking_runs_into_the_replayed_person(tmp_path, domain_id):
    """The demo is dangerous: without avoidance (`none`) the arm penetrates the human model."""
    from hrc_bringup.commands.demo import _graph
    from hrc_bringup.launcher import run_graph
    from hrc_bringup.run_report import load_run, summarize_run

    out = tmp_path / "run"
    lines: list[str] = []
    code = run_graph(_graph(BAG, "none", out, "grouped", shield="off"), domain_id=domain_id,
                     timeout_s=60.0, log=lines.append)  # fmt: skip
    assert code == 0, lines
    s = summarize_run(load_run(out))
    assert s["separation_samples"] > 30
    assert s["min_separation_m"] < -0.02, s
    _the_recording_replays_in_foxglove(out)


def _the_recording_replays_in_foxglove(out: Path) -> None:
    """The demo MCAP (read with rosbags) holds TF, the markers and the decimated camera cloud."""
    from hrc_bringup.run_report import CLOUD_EVERY, CLOUD_TOPIC
    from hrc_sim.ros.bags import bag_topics, read_bag
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import PointCloud2

    from tf2_msgs.msg import TFMessage

    held = bag_topics(out)
    for t, typ in [("/tf", "tf2_msgs/msg/TFMessage"), ("/tf_static", "tf2_msgs/msg/TFMessage"),
                   ("/hrc/markers/human", "visualization_msgs/msg/MarkerArray"),
                   ("/hrc/markers/arm", "visualization_msgs/msg/MarkerArray"),
                   (CLOUD_TOPIC, "sensor_msgs/msg/PointCloud2")]:  # fmt: skip
        assert held.get(t, ("", 0))[0] == typ and held[t][1] > 0, (t, held)
    clouds = [deserialize_message(m.data, PointCloud2) for m in read_bag(out, [CLOUD_TOPIC])]
    assert all(c.width * c.height > 0 for c in clouds)
    # Decimated: one cloud of every CLOUD_EVERY camera frames (30 Hz, stamped when replayed).
    stamps = np.array([c.header.stamp.sec + c.header.stamp.nanosec * 1e-9 for c in clouds])
    assert np.median(np.diff(stamps)) >= 0.8 * CLOUD_EVERY / 30.0, np.diff(stamps)
    # The cloud's frame is in the recorded static TF (camera → robot base), so it can be drawn.
    static = [deserialize_message(m.data, TFMessage) for m in read_bag(out, ["/tf_static"])]
    children = {tr.child_frame_id for m in static for tr in m.transforms}
    assert {c.header.frame_id for c in clouds} <= children, children


def _running(status: list) -> list:
    """Statuses from the first control step on a fresh model."""
    i = next((k for k, (_, s) in enumerate(status) if s.mode not in ("stopping", "stopped")), None)
    return [] if i is None else status[i:]


def test_the_arm_reaches_its_goal_beside_the_replayed_person_at_30_hz(tmp_path, domain_id):
    """The demo graph as `hrc demo` launches it (default grouped mode: two processes)."""
    from hrc_bringup.commands.demo import _graph
    from hrc_bringup.launcher import run_graph
    from hrc_bringup.run_report import command_timing, first_uses, load_run, summarize_run

    out = tmp_path / "run"
    lines: list[str] = []
    # As shipped: the shield on (tracked). Without it CLIKFR alone kept −2 mm here and −60 mm in
    # CI (stale-model stops in the person's path on a loaded machine, 2026-12-17).
    code = run_graph(_graph(BAG, "clikfr", out, "grouped", shield="tracked"),
                     domain_id=domain_id, timeout_s=60.0, log=lines.append)  # fmt: skip
    assert code == 0, lines
    rows = load_run(out)
    s = summarize_run(rows)
    assert s["goal_reached"] == 1.0, f"no goal in 60 s: {lines}"
    run = _running(rows["/hrc/status"])
    d = np.array([st.min_distance for _, st in run])
    assert np.isfinite(d).sum() > 30  # the person was seen on most steps
    assert np.nanmin(d) >= 0.0
    # Measured independently of the controller (recorded joint states vs the newest recorded
    # model predicted to each stamp): caught a clock mix-up that hid every moving sphere.
    assert s["separation_samples"] > 30
    assert s["min_separation_m"] >= 0.0, s
    assert s["controller_min_distance_m"] == pytest.approx(s["min_separation_m"], abs=0.03)
    # The command stream while running, on the stamps (step times; the recorder's receive times
    # add its own callback latency, see summarize_run).
    t = np.array([stamp_to_sec(m.header.stamp) for rx, m in rows["/hrc/joint_command"]
                  if rx >= run[0][0]])  # fmt: skip
    assert 27.0 <= (t.size - 1) / (t[-1] - t[0]) <= 33.0
    assert 27.0 <= 1.0 / np.median(np.diff(t)) <= 33.0
    v = np.array([m.velocity for _, m in rows["/hrc/joint_command"]])
    assert np.abs(v).max() <= 1.57 + 1e-9  # the Elfin's velocity limit
    # A regular stream for the sim's 30 Hz servo (its joint states mark its ticks), 1 s after
    # the first fresh model (lock time).
    servo = [stamp_to_sec(m.header.stamp) for _, m in rows["/joint_states"]]
    timing = command_timing(t[t > t[0] + 1.0], servo, T)
    assert timing["servo_periods"] > 100
    # A loaded 2-core machine can move a command across a servo tick (a period with none, then
    # one with two): in at most 3 % of the periods (exact one-per-period: test_ros_schedule).
    irregular = timing["servo_periods_without_command"] + timing["servo_periods_with_2_commands"]
    assert irregular <= 0.03 * timing["servo_periods"], timing
    # The intervals: with the sim's servo ticks known the step runs as soon as its model is
    # in, inside the servo period its command belongs to (PhaseLock.early_step), so they
    # carry the models' arrival jitter (±5-10 ms) while each servo period still gets one
    # command (above). Until 2026-12-24 (steps at the phase-locked time only) this asserted
    # ± 10 % for 95 % of them.
    # In the servo phase where a model is sometimes in time for its period and sometimes
    # waits for the tick (10-16 ms, below) consecutive intervals are T ± that: 48.4 ms was
    # seen in CI on 2026-12-24 (±40 % until then).
    iv = np.diff(t[t > t[0] + 1.0])
    assert 0.5 * T <= np.percentile(iv, 1) and np.percentile(iv, 99) <= 1.5 * T
    # Phase-locked: each model waits for its step at most about the learned lag (the arrival
    # jitter's largest residual + margin, ≤ T/2, plus the servo keep-out's few ms), mostly
    # not at all (stepped on arrival), with little spread; unlocked, the waits would spread
    # evenly over 0-33 ms (interquartile range T/2). The median alone (< 15 ms until
    # 2026-12-23) failed once in CI at 17.2 ms: a loaded machine learns a large lag, which
    # is the lock working.
    waits = np.array([st.model_age - st.model_latency for st in first_uses(run).values()])
    q25, q50, q75 = np.percentile(waits, [25, 50, 75])
    print(f"tick wait p25/p50/p75 {q25 * 1e3:.1f}/{q50 * 1e3:.1f}/{q75 * 1e3:.1f} ms")
    # With early steps a servo phase at the boundary mixes the two (a model in time for its
    # servo period is stepped at once, the next waits for the tick: CI 2026-12-24 q25 / q50 /
    # q75 0 / 12.7 / 15.5 ms, zero drops): a quarter stepped on arrival is the lock too.
    # Unlocked (uniform over 0-T): q25 = T/4 and q75 - q25 = T/2, which fails both.
    locked = q75 - q25 < 0.25 * T or q25 < 0.002
    assert waits.size > 100 and locked and q50 < 0.75 * T, (q25, q50, q75)
    # Why no one-process variant of this test (it was here until 2026-12-17): with perception
    # in the same thread as the sim's servo tick and the loop's step, a 13-20 ms perception
    # callback moved commands across ticks (0-15 of 120 periods without one, the lock lost for
    # up to 22 % of the time) on the slower host after a restart; with the control group alone
    # in the pytest process the sim's own tick came 17-49 ms apart. Single mode is for
    # debugging, never in front of an arm (src/hrc_bringup/README.md).


def test_a_perception_dropout_stops_the_arm_within_100_ms_of_max_model_age_and_it_resumes(graph):
    g, p = graph, graph.probe
    # Moving on fresh models for a while (the move takes 4 s).
    assert g.spin_until(lambda: len(_running(p.status)) > 30, 30.0), "never started moving"
    moving = [m for _, m in p.commands[-5:]]
    assert max(np.abs(m.velocity).max() for m in moving) > 0.02
    # The arm's capsules are drawn every step: a cylinder and two end spheres per capsule.
    markers = p.arm_markers[-1][1].markers
    assert len(markers) > 0 and len(markers) % 3 == 0
    assert {m.header.frame_id for m in markers} == {"elfin_base_link"}
    g.ex.remove_node(g.perception)  # perception stops: no more human models
    n_before = len(p.status)
    assert g.spin_until(lambda: any(s.mode == "stopped" for _, s in p.status[n_before:]), 5.0), (
        "the arm did not stop"
    )
    last_model = max(stamp_to_sec(m.header.stamp) for _, m in p.models)
    after = [s for _, s in p.status[n_before:]]
    braking = next(s for s in after if s.mode in ("stopping", "stopped"))
    stopped = next(s for s in after if s.mode == "stopped")
    max_age = g.avoidance.get_parameter("max_model_age").value
    t_brake, t_stop = stamp_to_sec(braking.header.stamp), stamp_to_sec(stopped.header.stamp)
    # Braking starts within 100 ms of max_model_age; the arm is then at rest after braking at
    # the acceleration limit from the speed it had (plus one period of rounding).
    assert t_brake - last_model <= max_age + 0.1, f"braking {t_brake - last_model:.3f} s after"
    cmd = {stamp_to_sec(m.header.stamp): m for _, m in p.commands}
    v0 = np.abs(np.asarray(cmd[t_brake].velocity))
    lim = g.avoidance.robot.limits
    t_rest = float(np.max(v0 / np.asarray(lim.acceleration))) + 2 * T
    assert t_stop - t_brake <= t_rest, f"at rest {t_stop - t_brake:.3f} s after braking began"
    # Braking at the acceleration limit, never a jump: the stop command has zero velocity.
    assert np.abs(cmd[t_stop].velocity).max() == 0.0
    g.spin_for(0.3)
    assert all(s.mode == "stopped" for _, s in p.status[-5:])
    g.ex.add_node(g.perception)  # perception back: the arm moves on
    n_back = len(p.status)
    assert g.spin_until(
        lambda: any(s.mode in ("full_pose", "position_only") for _, s in p.status[n_back:]), 10.0
    ), "the arm did not resume"
    assert g.spin_until(lambda: any(s.goal_reached for _, s in p.status), 30.0)


def _bad_clouds() -> list[PointCloud2]:
    xyz = np.full((12, 16, 3), np.nan, np.float32)
    nan_cloud = arrays_to_pointcloud2(xyz, frame_id="camera_color_optical_frame",
                                      stamp=sec_to_stamp(time.time()))  # fmt: skip
    no_z = arrays_to_pointcloud2(np.ones((12, 16, 3), np.float32), frame_id="cam",
                                 stamp=sec_to_stamp(time.time()))  # fmt: skip
    no_z.fields = [f for f in no_z.fields if f.name != "z"]
    short = PointCloud2(height=4, width=4, point_step=16, row_step=64, data=b"\x00" * 10,
                        fields=[PointField(name=c, offset=4 * i, datatype=7, count=1)
                                for i, c in enumerate("xyz")])  # fmt: skip
    short.header.stamp = sec_to_stamp(time.time())  # fresh, or it is skipped as stale
    return [nan_cloud, no_z, short]


def _bad_joint_states() -> list[JointState]:
    ok = dict(name=NAMES, position=[0.0] * 6, velocity=[0.0] * 6)
    return [
        JointState(**{**ok, "name": [f"j{i}" for i in range(6)]}),  # wrong names
        JointState(**{**ok, "position": [0.0] * 5}),  # wrong length
        JointState(**{**ok, "position": [0.0, math.nan, 0, 0, 0, 0]}),  # NaN
        JointState(**{**ok, "velocity": [math.inf] + [0.0] * 5}),
    ]


def test_malformed_clouds_and_joint_states_are_dropped_and_the_nodes_keep_publishing(graph, capfd):
    g, p = graph, graph.probe
    assert g.spin_until(lambda: len(_running(p.status)) > 10, 30.0), "never started"
    counts = (len(p.models), len(p.commands), len(p.joint_states) + 2 * 4)
    # The nodes keep only the newest message per topic (depth 1): one bad message at a time.
    for _ in range(2):
        for c in _bad_clouds():
            p.pub_cloud.publish(c)
            g.spin_for(0.05)
        for js in _bad_joint_states():
            p.pub_js.publish(js)
            p.pub_cmd.publish(js)
            g.spin_for(0.05)
    g.spin_for(0.3)
    # Depth-1 queues: a good message arriving before the callback may replace a bad one, so
    # not every bad message is seen (6 clouds, 8 joint states, 8 commands were sent).
    assert g.perception.dropped >= 2
    assert g.avoidance.loop.inputs.drops["joint_invalid"] >= 2
    assert g.sim.dropped >= 2
    err = capfd.readouterr().err  # logged (rcutils, stderr), throttled to one per second
    assert "dropped frame: sensor_msgs/PointCloud2" in err
    assert "dropped joint state: sensor_msgs/JointState" in err
    assert "dropped command: sensor_msgs/JointState" in err
    # Still alive: new models, commands and joint states after the bad messages.
    g.spin_for(0.5)
    assert len(p.models) > counts[0] + 5
    assert len(p.commands) > counts[1] + 10
    assert len(p.joint_states) > counts[2] + 10
    assert g.spin_until(lambda: any(s.goal_reached for _, s in p.status), 30.0)
    sim_js = [m for _, m in p.joint_states if m.header.stamp.sec > 0]  # the sim's, not ours
    assert np.isfinite(np.array([m.position for m in sim_js])).all()


class FlakyController:
    """CLIKFR that raises on its steps 20-29 and returns NaN on step 35 (a broken solver)."""

    def __init__(self, inner) -> None:
        self.inner, self.name, self.steps = inner, "flaky", 0

    def reset(self, state) -> None:
        self.inner.reset(state)

    def step(self, state, obstacles, reference) -> Command:
        self.steps += 1
        if 20 <= self.steps < 30:
            raise RuntimeError("solver failed (test)")
        cmd = self.inner.step(state, obstacles, reference)
        if self.steps == 35:
            return Command(q=np.full(6, np.nan), dq=np.zeros(6))
        return cmd


def test_a_failing_controller_is_logged_braked_within_limits_counted_and_survived(
    ros_context, capfd
):
    register_controller("flaky", lambda robot, params, period, delay: FlakyController(
        make_controller("clikfr", robot, params, period=period, delay_samples=delay)))  # fmt: skip
    g = Graph(ros_context, controller="flaky", shield="off")
    try:
        p = g.probe
        assert g.spin_until(lambda: g.avoidance.ctrl.steps > 50, 30.0), "controller not run"
        g.spin_for(0.2)
        assert g.avoidance.loop.controller_errors == 11
        st = [s for _, s in _running(p.status)]
        assert max(s.controller_errors for s in st) >= 11  # its own field of the status
        modes = [s.mode for s in st]
        k = next(i for i, s in enumerate(st) if s.controller_errors >= 1)
        assert modes[k] in ("stopping", "stopped")  # the first failure brakes (or holds) ...
        assert any(m in ("full_pose", "position_only") for m in modes[k:])  # ... then it runs
        err = capfd.readouterr().err
        assert "controller flaky failed" in err and "solver failed (test)" in err
        # Every command, braking ones included, within the Elfin's velocity and acceleration
        # limits relative to the one before.
        lim = g.avoidance.robot.limits
        v = np.array([m.velocity for _, m in p.commands])
        q = np.array([m.position for _, m in p.commands])
        assert np.isfinite(q).all()
        assert np.all(np.abs(v) <= np.asarray(lim.velocity) + 1e-9)
        assert np.all(np.abs(np.diff(v, axis=0)) <= np.asarray(lim.acceleration) * T + 1e-6)
    finally:
        g.close()
