"""bag_replay publishes a real bag at its recorded rate (restamped), bag_record writes it back."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hrc_ros.conversions import arrays_to_pointcloud2, pointcloud2_to_arrays
from hrc_ros.errors import ParameterError
from hrc_ros.stamps import sec_to_stamp, stamp_to_sec
from hrc_sim.ros.bag_replay import BagReplay
from hrc_sim.ros.bags import BagMessage, BagRecorder, read_bag, restamp_cdr
from hrc_sim.ros.recorder import Recorder
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import String

N, PERIOD_NS = 12, 33_333_333
TOPIC = "/camera/camera/depth/color/points"


def _cloud(i: int) -> PointCloud2:
    xyz = np.full((48, 64, 3), float(i), np.float32)
    return arrays_to_pointcloud2(xyz, frame_id="cam", stamp=sec_to_stamp(100.0 + i / 30))


@pytest.fixture
def bag(tmp_path):
    with BagRecorder(tmp_path / "in") as rec:
        rec.write_all(BagMessage(TOPIC, "sensor_msgs/msg/PointCloud2", 10**9 + i * PERIOD_NS,
                                 serialize_message(_cloud(i))) for i in range(N))  # fmt: skip
        rec.write_all(
            [
                BagMessage(
                    "/note", "std_msgs/msg/String", 10**9, serialize_message(String(data="hi"))
                )
            ]
        )
    return tmp_path / "in"


def test_restamp_rewrites_only_the_header_stamp():
    raw = serialize_message(_cloud(3))
    back = deserialize_message(restamp_cdr(raw, 1_700_000_000_123_456_789), PointCloud2)
    assert (back.header.stamp.sec, back.header.stamp.nanosec) == (1_700_000_000, 123_456_789)
    back.header.stamp = _cloud(3).header.stamp
    assert back == _cloud(3)


@pytest.mark.ros
def test_replay_plays_every_topic_at_the_recorded_rate_restamped_and_is_recorded_again(
    bag, tmp_path, ros_context
):
    replay = BagReplay(context=ros_context, parameter_overrides=[
        Parameter("bag", value=str(bag)), Parameter("start_delay", value=0.3),
        Parameter("skip_late", value=False)])  # fmt: skip
    rec = Recorder(context=ros_context, parameter_overrides=[
        Parameter("output", value=str(tmp_path / "out")), Parameter("topics", value=[TOPIC])])  # fmt: skip
    listener = Node("listener", context=ros_context)
    got: list[tuple[float, PointCloud2]] = []
    # best effort like the sensor profile, but deep enough for all N: after a VM stall the replay
    # (skip_late off) sends the due frames in one burst, and a depth-5 queue kept only the last 5
    # of them (a fresh-clone CI run received frames 5-11 of 0-11 that way)
    deep = QoSProfile(depth=2 * N, reliability=ReliabilityPolicy.BEST_EFFORT)
    listener.create_subscription(PointCloud2, TOPIC, lambda m: got.append((time.time(), m)), deep)
    ex = SingleThreadedExecutor(context=ros_context)
    for n in (replay, rec, listener):
        ex.add_node(n)
    # the replay starts on the first spin: first let discovery match both subscribers (a
    # fresh-clone CI run lost frames 0-6 to the listener with a bare 0.3 s start delay)
    matched = time.monotonic() + 10
    while time.monotonic() < matched and (
        replay.count_subscribers(TOPIC) < 2 or listener.count_publishers(TOPIC) < 1
    ):
        time.sleep(0.02)
    deadline = time.monotonic() + 10
    while not replay.done and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
    for _ in range(10):
        ex.spin_once(timeout_sec=0.02)
    counts = rec.close()
    ex.shutdown()
    for n in (replay, rec, listener):
        n.destroy_node()
    assert replay.done and replay.published == N + 1
    assert [pointcloud2_to_arrays(m)[0][0, 0, 0] for _, m in got] == list(range(N))  # fmt: skip
    # The schedule, not the machine's timing (that is `hrc bench graph`'s): frame i is due at
    # t0 + i·period (the recorded spacing) and is stamped when it is published, never before
    # it is due and at most the replay's own reported lateness after. Two fresh-clone CI runs
    # stalled here: once the test's executor (a depth-5 queue lost frames 0-4), once the
    # replay thread itself (frames 0-9 went out together, late, in order).
    rx = np.array([t for t, _ in got])
    stamps = np.array([stamp_to_sec(m.header.stamp) for _, m in got])
    due = replay.pass_start_ns * 1e-9 + np.arange(N) * PERIOD_NS * 1e-9
    late = np.asarray(replay.lateness_ns, float) * 1e-9
    assert len(late) == N + 1 and np.all(late >= 0.0)
    assert np.all(stamps - due >= -1e-6)  # never early
    assert np.all(stamps - due <= late.max() + 1e-6)  # late by what the replay reports
    assert np.all(np.abs(stamps - rx) < 1.0)  # restamped to the publish time, not 100 s ago
    assert np.all(stamps <= rx + 0.005)  # and stamped before it was received
    assert counts[TOPIC] == N
    assert len(list(read_bag(tmp_path / "out"))) == N


@pytest.mark.ros
def test_replay_refuses_a_bag_without_the_requested_topic_and_bad_rates(bag, ros_context):
    from hrc_sim.ros.errors import BagError

    with pytest.raises(BagError, match=r"topics \['/nope'\] not in bag"):
        BagReplay(context=ros_context, parameter_overrides=[
            Parameter("bag", value=str(bag)), Parameter("topics", value=["/nope"])])  # fmt: skip
    with pytest.raises(ParameterError, match="rate: must be a finite number > 0"):
        BagReplay(context=ros_context, parameter_overrides=[
            Parameter("bag", value=str(bag)), Parameter("rate", value=-1.0)])  # fmt: skip
    with pytest.raises(ParameterError, match="loop: must be of type bool, got 'yes'"):
        BagReplay(context=ros_context, parameter_overrides=[
            Parameter("bag", value=str(bag)), Parameter("loop", value="yes")])  # fmt: skip
    two = BagReplay(
        context=ros_context,
        parameter_overrides=[Parameter("bag", value=str(bag)), Parameter("rate", value=2)],
    )  # -p rate:=2 is an int
    assert two.p["rate"] == 2.0 and isinstance(two.p["rate"], float)
    two.destroy_node()


@pytest.mark.ros
def test_a_late_replay_publishes_only_the_newest_due_frame(bag, ros_context):
    replay = BagReplay(context=ros_context, parameter_overrides=[
        Parameter("bag", value=str(bag)), Parameter("start_delay", value=0.3),
        Parameter("topics", value=[TOPIC])])  # fmt: skip
    pub = replay._pubs[TOPIC]
    calls = []

    def slow_first_publish(data):  # the replay thread loses 0.25 s (7 frames) once
        calls.append(data)
        pub.__class__.publish(pub, data)
        if len(calls) == 1:
            time.sleep(0.25)

    pub.publish = slow_first_publish
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(replay)
    deadline = time.monotonic() + 5
    while not replay.done and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
    ex.shutdown()
    replay.close()
    replay.destroy_node()
    assert replay.done and replay.published + replay.skipped == N
    assert replay.skipped >= 5  # no burst of stale frames
