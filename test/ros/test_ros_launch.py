"""hrc launch: both launch modes run a real graph to its end; a node that fails ends it with 1."""

from __future__ import annotations

import numpy as np
import pytest
from hrc_bringup.launcher import NodeSpec, run_graph
from hrc_ros.conversions import arrays_to_pointcloud2
from hrc_ros.stamps import sec_to_stamp
from hrc_sim.ros.bags import BagMessage, BagRecorder, read_bag
from rclpy.serialization import serialize_message

pytestmark = pytest.mark.ros

TOPIC = "/camera/camera/depth/color/points"


@pytest.fixture
def bag(tmp_path):
    with BagRecorder(tmp_path / "in") as rec:
        rec.write_all(
            BagMessage(TOPIC, "sensor_msgs/msg/PointCloud2", 10**9 + i * 33_333_333,
                       serialize_message(arrays_to_pointcloud2(
                           np.full((8, 8, 3), float(i), np.float32), frame_id="cam",
                           stamp=sec_to_stamp(1.0 + i / 30))))
            for i in range(20)
        )  # fmt: skip
    return tmp_path / "in"


@pytest.mark.parametrize("mode", ["grouped", "single", "process"])
def test_a_graph_runs_until_the_replay_ends_and_the_recorder_keeps_what_it_saw(
    mode, bag, tmp_path, domain_id
):
    specs = [
        NodeSpec("bag_record", "hrc_sim.ros.recorder",
                 {"output": str(tmp_path / "out"), "topics": [TOPIC]}, on_exit="ignore", group="a"),
        NodeSpec("bag_replay", "hrc_sim.ros.bag_replay", {"bag": str(bag), "start_delay": 2.0},
                 group="b"),
    ]  # fmt: skip
    lines: list[str] = []
    assert run_graph(specs, domain_id=domain_id, timeout_s=60, mode=mode, log=lines.append) == 0
    assert any("finished" in line for line in lines)
    assert 10 <= len(list(read_bag(tmp_path / "out"))) <= 20


@pytest.mark.parametrize("mode", ["grouped", "single", "process"])
def test_a_node_with_a_bad_parameter_ends_the_graph_with_exit_code_1(mode, domain_id):
    specs = [
        NodeSpec("sim_node", "hrc_sim.ros.sim_node", {"q0": [0.0, 0.0]}, group="a"),
        NodeSpec("bag_replay", "hrc_sim.ros.bag_replay", {"bag": "/nonexistent"}, group="a"),
    ]
    lines: list[str] = []
    assert run_graph(specs, domain_id=domain_id, timeout_s=60, mode=mode, log=lines.append) == 1
    assert any("died" in line for line in lines)


def test_a_node_with_a_priority_runs_under_sched_fifo_where_permitted(bag, tmp_path, domain_id):
    import os
    import time

    from hrc_bringup import launcher

    specs = [
        NodeSpec("bag_record", "hrc_sim.ros.recorder",
                 {"output": str(tmp_path / "out"), "topics": [TOPIC]}, on_exit="ignore",
                 group="a", priority=50),
        NodeSpec("bag_replay", "hrc_sim.ros.bag_replay", {"bag": str(bag), "start_delay": 4.0},
                 group="b"),
    ]  # fmt: skip
    policies: dict[str, int] = {}

    def on_start(pids: dict[str, int]) -> None:
        t_end = time.monotonic() + 15.0  # the node raises its priority once built, not at exec
        while time.monotonic() < t_end:
            policies.update({label: os.sched_getscheduler(pid) for label, pid in pids.items()})
            if policies["a"] == os.SCHED_FIFO:
                break
            time.sleep(0.1)

    lines: list[str] = []
    assert run_graph(specs, domain_id=domain_id, timeout_s=60, log=lines.append,
                     on_start=on_start) == 0  # fmt: skip
    assert policies["b"] == os.SCHED_OTHER
    if launcher.realtime_permitted(50, "probe", log=lines.append):
        assert policies["a"] == os.SCHED_FIFO
    else:  # not permitted on this machine: said, and the graph still ran at normal priority
        assert any("not permitted" in line for line in lines) and policies["a"] == os.SCHED_OTHER
    assert 10 <= len(list(read_bag(tmp_path / "out"))) <= 20, lines


@pytest.mark.parametrize("bad", [-1, 100, 2.5, True, "high"])
def test_a_bad_priority_is_a_graph_config_error(bad):
    from hrc_bringup.launcher import GraphConfigError, load_graph

    with pytest.raises(GraphConfigError, match=r"nodes\[0\]\.priority: must be an integer"):
        load_graph({"nodes": [{"module": "hrc_sim.ros.sim_node", "priority": bad}]}, "g.yaml")


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGKILL"])
def test_the_nodes_end_with_the_launcher_when_it_is_terminated_or_killed(tmp_path, domain_id, sig):
    """SIGTERM stops the graph like Ctrl-C; SIGKILL (no handler runs) ends the node processes
    by PR_SET_PDEATHSIG. Before, a terminated `hrc launch` left its nodes running, orphaned."""
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    import psutil
    import yaml

    bag = Path(__file__).resolve().parents[2] / "bags" / "synthetic_reach"
    graph = tmp_path / "g.yaml"
    graph.write_text(yaml.safe_dump({"nodes": [
        {"name": "bag_replay", "module": "hrc_sim.ros.bag_replay", "group": "a",
         "params": {"bag": str(bag), "loop": True}},
        {"name": "tf_publisher", "module": "hrc_perception.ros.tf_publisher", "group": "b"},
    ]}))  # fmt: skip
    launcher = subprocess.Popen([sys.executable, "-m", "hrc_bringup.cli", "launch", str(graph),
                                 "--domain-id", str(domain_id), "--timeout", "120"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    nodes: list[psutil.Process] = []
    try:
        me = psutil.Process(launcher.pid)
        deadline = time.monotonic() + 30
        while len(me.children()) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        nodes = me.children()
        assert len(nodes) == 2, nodes
        time.sleep(2.0)  # the nodes are up (their handlers installed)
        launcher.send_signal(getattr(signal, sig))
        _, alive = psutil.wait_procs(nodes, timeout=15)
        assert not alive, f"still running after the launcher got {sig}: {alive}"
        assert launcher.wait(timeout=15) == (0 if sig == "SIGTERM" else -signal.SIGKILL)
    finally:  # orphans are no longer our children: kill them by pid
        for p in [*psutil.Process().children(recursive=True), *nodes]:
            try:
                p.kill()
            except psutil.NoSuchProcess:
                pass
