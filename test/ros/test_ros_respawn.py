"""hrc launch respawns a dead or stalled process; the arm stays stopped meanwhile.

The stalled process is the perception group with a helper node that blocks the executor (as the
issue-13 stall did: the camera subscription is never served again); perception_node's watchdog
thread sees a matched camera but no frame handled, and ends the process with code 75.
"""

from __future__ import annotations

import os
import time
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hrc_bringup.launcher import GraphConfigError, NodeSpec, load_graph, run_graph
from hrc_bringup.run_report import RUN_TOPICS, load_run
from hrc_sim.ros.bags import read_bag

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[2]
BAG = REPO / "bags" / "synthetic_reach"
HELPERS = Path(__file__).resolve().parent / "helpers"
CONFIG = Path(str(resources.files("hrc_bringup") / "config" / "perception_synthetic.yaml"))
TOPIC = "/camera/camera/depth/color/points"


def test_respawn_fields_are_parsed_and_checked():
    specs, _ = load_graph({"nodes": [{"module": "a.b", "respawn": True, "respawn_delay": 0.5}]})
    assert specs[0].respawn and specs[0].respawn_delay == 0.5
    assert not load_graph({"nodes": [{"module": "a.b"}]})[0][0].respawn
    for bad in ({"respawn": "yes"}, {"respawn_delay": -1}, {"respawn_delay": float("nan")}):
        with pytest.raises(GraphConfigError, match="respawn"):
            load_graph({"nodes": [{"module": "a.b", **bad}]})
    demo, _ = load_graph(Path(str(resources.files("hrc_bringup") / "graphs" / "demo.yaml")))
    assert {s.name for s in demo if s.respawn} == {"bag_replay", "perception_node"}


def test_a_dead_node_with_respawn_is_restarted_and_the_graph_goes_on(tmp_path, domain_id,
                                                                   corrupt_copy):  # fmt: skip
    bag = corrupt_copy(BAG, tmp_path / "corrupt")  # the replay dies (exit 1) after ~56 frames
    specs = [
        NodeSpec("bag_record", "hrc_sim.ros.recorder",
                 {"output": str(tmp_path / "out"), "topics": [TOPIC]}, on_exit="ignore",
                 group="rec"),
        NodeSpec("bag_replay", "hrc_sim.ros.bag_replay", {"bag": str(bag), "start_delay": 1.0},
                 group="cam", respawn=True, respawn_delay=0.2),
    ]  # fmt: skip
    lines: list[str] = []
    restarts: dict[str, int] = {}
    code = run_graph(specs, domain_id=domain_id, timeout_s=24, log=lines.append,
                     restarts=restarts)  # fmt: skip
    assert code == 0, lines  # ended by the timeout, not by the deaths
    assert restarts.get("cam", 0) >= 1, lines
    assert any("cam died with exit code 1: restarting" in line for line in lines)
    assert any("restarted cam" in line for line in lines)
    # Every incarnation published its ~56 good frames: more than one pass reached the recorder.
    assert len(list(read_bag(tmp_path / "out"))) > 50


def test_a_stalled_perception_is_restarted_while_the_arm_stays_stopped(tmp_path, domain_id):
    marker = tmp_path / "stalled_once"
    q0 = [-0.852, -0.3, 1.334, 0.0, 1.508, 0.719]
    specs = [
        NodeSpec("bag_record", "hrc_sim.ros.recorder",
                 {"output": str(tmp_path / "out"), "topics": RUN_TOPICS}, on_exit="ignore",
                 group="control"),
        NodeSpec("bag_replay", "hrc_sim.ros.bag_replay",
                 {"bag": str(BAG), "loop": True, "start_delay": 1.0}, group="perception",
                 respawn=True, respawn_delay=0.5),
        NodeSpec("perception_node", "hrc_perception.ros.perception_node",
                 {"config": str(CONFIG), "stall_exit": True, "markers": False},
                 group="perception", respawn=True, respawn_delay=0.5),
        NodeSpec("stall_node", "stall_node", {"after_s": 5.0, "marker": str(marker)},
                 group="perception", respawn=True, respawn_delay=0.5),
        NodeSpec("avoidance_node", "hrc_avoidance.ros.avoidance_node",
                 {"poses": [0.35, 0.4, 0.3, np.pi, 0.0, np.pi / 2,
                            0.35, -0.4, 0.3, np.pi, 0.0, np.pi / 2],
                  "cycle": True, "duration": 3.0}, group="control"),
        NodeSpec("sim_node", "hrc_sim.ros.sim_node", {"q0": q0}, group="control"),
    ]  # fmt: skip
    lines: list[str] = []
    restarts: dict[str, int] = {}
    pythonpath = os.pathsep.join(p for p in (str(HELPERS), os.environ.get("PYTHONPATH")) if p)
    code = run_graph(specs, domain_id=domain_id, timeout_s=70, log=lines.append,
                     restarts=restarts, env_extra={"PYTHONPATH": pythonpath})  # fmt: skip
    assert code == 0, lines
    assert marker.exists(), lines  # the helper did block the perception process executor
    assert restarts == {"perception": 1}, lines
    assert any("perception died with exit code 75: restarting" in line for line in lines)
    rows = load_run(tmp_path / "out")
    models = np.array([t for t, _ in rows["/hrc/human_model"]])
    status = [(t, s.mode) for t, s in rows["/hrc/status"]]
    # The model gap is the stall plus the restart; models come back after it.
    gaps = np.diff(models)
    i = int(np.argmax(gaps))
    assert gaps[i] > 2.0, (lines, models[0], models[-1], marker.read_text())
    t_lost, t_back = models[i], models[i + 1]
    assert (models > t_back).sum() > 30  # the restarted perception runs at ~30 Hz again
    # From max_model_age + 200 ms after the last model until the next, the arm is stopped.
    held = [m for t, m in status if t_lost + 0.3 < t < t_back]
    assert held and set(held) <= {"stopping", "stopped"}, set(held)
    assert held[-1] == "stopped"
    cmds = [(t, np.asarray(c.velocity)) for t, c in rows["/hrc/joint_command"]]
    still = [v for t, v in cmds if t_lost + 1.0 < t < t_back]
    assert still and max(np.abs(v).max() for v in still) < 1e-9


def test_the_watchdog_verdicts():
    from hrc_perception.ros.watchdog import BUSY_LIMIT_S, Verdict, WatchState, check

    inf = float("inf")
    fresh = WatchState(started=0.0, last_frame=9.9, last_model=9.8, frames=300, publishers=1)
    assert check(fresh, 10.0, 1.0, 2.0)[0] is Verdict.OK
    # frames keep coming, every one stale or dropped: no model for 1.5 s
    v, lasted = check(fresh._replace(last_model=8.5), 10.0, 1.0, 2.0)
    assert v is Verdict.NO_MODELS and lasted == pytest.approx(1.5)
    # a matched camera that was sending, no callback for 2.5 s: the executor is stalled
    v, lasted = check(fresh._replace(last_frame=7.5, last_model=7.5), 10.0, 1.0, 2.0)
    assert v is Verdict.STALLED and lasted == pytest.approx(2.5)
    # the same silence without a publisher: a camera that went away, not a stall
    assert check(fresh._replace(last_frame=7.5, publishers=0), 10.0, 1.0, 2.0)[0] is Verdict.OK
    # never a frame yet (start-up): nothing to say
    start = WatchState(0.0, -inf, -inf, 0, 1)
    assert check(start, 10.0, 1.0, 2.0)[0] is Verdict.OK
    # inside a long first callback (numba compiling): OK until BUSY_LIMIT_S
    busy = fresh._replace(last_frame=1.0, busy_since=1.0)
    assert check(busy, 1.0 + BUSY_LIMIT_S - 1, 1.0, 2.0)[0] is Verdict.OK
    assert check(busy, 1.0 + BUSY_LIMIT_S + 1, 1.0, 2.0)[0] is Verdict.STALLED


def test_the_soak_summary_counts_a_stall_and_the_longest_command_gap():
    from hrc_bringup.commands.bench_soak import summarize

    cmd = list(np.arange(0.0, 100.0, 1 / 30))
    cmd = [t for t in cmd if not 40.0 < t < 40.2]  # one 0.2 s command gap
    model = [t for t in np.arange(5.0, 100.0, 1 / 30) if not 60.0 < t < 63.0]  # a 3 s stall
    samples = [{"t": t, "rss_mb": {"perception": 300.0 + t * 0.01}, "cpu_percent": {},
                "pids": {"perception": 1}} for t in np.arange(0.0, 100.0, 10.0)]  # fmt: skip
    rows = {r["name"]: r for r in summarize(cmd, model, samples, {}, t_lo=10.0, t_hi=99.5,
                                              stall_s=1.0)}  # fmt: skip
    assert rows["soak_command_interval"]["longest_gap_s"] == pytest.approx(0.2, abs=0.04)
    assert rows["soak_command_interval"]["rate_hz"] == pytest.approx(30.0, abs=0.2)
    assert rows["soak_model_interval"]["gaps_over_stall"] == 1
    rss = rows["soak_rss_perception"]
    assert rss["rss_growth_mb"] == pytest.approx(0.8) and rss["restarts"] == 0


def test_the_soak_tells_a_gap_on_the_way_from_a_gap_in_publishing():
    from hrc_bringup.commands.bench_soak import stamp_gaps

    stamps = list(np.arange(0.0, 20.0, 1 / 30) + 1e9)  # published every period
    arrival = [s - 1e9 + 0.002 for s in stamps]
    held = [a if not 10.0 < a < 10.1 else 10.1 for a in arrival]  # the probe held 0.1 s
    row = stamp_gaps(held, stamps, t_lo=1.0, t_hi=19.0)
    assert row["longest_gap_s"] == pytest.approx(1 / 30, abs=1e-6) and row["gaps_over_50ms"] == 0
    late = [s for s in stamps if not 1e9 + 10.0 < s < 1e9 + 10.1]  # not published for 0.1 s
    row = stamp_gaps([s - 1e9 for s in late], late, t_lo=1.0, t_hi=19.0)
    assert row["longest_gap_s"] == pytest.approx(0.1 + 1 / 30, abs=0.034)
    stepped = [s + (28.0 if s > 1e9 + 12.0 else 0.0) for s in stamps]  # the wall clock stepped
    row = stamp_gaps(arrival, stepped, t_lo=1.0, t_hi=19.0)
    assert row["clock_steps"] == 1 and row["longest_gap_s"] == pytest.approx(1 / 30, abs=1e-6)


def test_the_soak_tells_a_pause_of_the_machine_from_a_gap_of_the_graph():
    from hrc_bringup.commands.bench_soak import _Sleeper, machine_pauses

    pauses = [(100.0, 0.080), (200.0, 0.004 + 0.002)]  # one 80 ms pause, one small delay
    gaps = [(100.05, 0.110), (300.0, 0.070)]  # (end, length): at the pause, and elsewhere
    row = machine_pauses(pauses, 9000, gaps, t0=0.0)
    assert row["gaps_over_50ms_at_machine_pauses"] == 1
    assert row["gaps_over_50ms_not_explained"] == 1
    assert row["longest_gap_not_explained_s"] == pytest.approx(0.070)
    assert row["wakeups_over_10ms"] == 1 and row["longest_late_s"] == pytest.approx(0.080)
    sleeper = _Sleeper(0, 0.5, report_s=0.0, period_s=1 / 30)  # the real sleepers (one per
    time.sleep(0.8)  # CPU): all wake-ups reported
    events, n = sleeper.result()
    cpus = len(os.sched_getaffinity(0))
    assert 10 <= n <= 16 and len(events) >= cpus * n and all(x >= 0 for _, x in events)
    dense = _Sleeper(0, 0.2)  # the default 2 ms grid: ≤ 100 wake-ups in 0.2 s (fewer if
    time.sleep(1.0)  # a pause made it skip grid points)
    assert 25 <= dense.result()[1] <= 101


def test_the_soak_can_run_the_control_process_real_time(capsys):
    from hrc_bringup.cli import main
    from hrc_bringup.commands.bench_soak import soak_specs

    bag = Path("bags/synthetic_reach")
    shipped = {n.name: n.priority for n in soak_specs(bag)}
    # graphs/demo.yaml: the control process (its group's highest priority) at FIFO 50, the rest
    # at normal priority
    assert shipped["avoidance_node"] == 50
    assert shipped["perception_node"] == shipped["bag_replay"] == shipped["tf_publisher"] == 0
    rt = {n.name: n.priority for n in soak_specs(bag, control_priority=70)}
    assert rt["avoidance_node"] == 70 and rt["perception_node"] == 0
    assert main(["bench", "soak", "--minutes", "1", "--control-priority", "120"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--control-priority must be in [0, 99]" in err[0]


def test_a_spun_process_has_its_start_up_heap_frozen():
    import gc

    from hrc_ros.spin import freeze_heap

    try:
        freeze_heap()
        assert gc.get_freeze_count() > 1000  # everything imported so far
    finally:
        gc.unfreeze()


_FAULTS_PER_FRAME = """
import resource, sys
from hrc_ros.spin import keep_freed_memory
applied = keep_freed_memory() if sys.argv[1] == "keep" else False
def frame():  # what a 640x480 frame does: a few fresh 4.9 MB buffers, written, then freed
    bufs = [bytearray(4_915_200) for _ in range(3)]
    for b in bufs:
        b[::4096] = b"x" * len(b[::4096])
    del bufs
for _ in range(3):
    frame()
f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    frame()
print(applied, (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0) / 20)
"""


@pytest.mark.parametrize("mode", ["keep", "default"])
def test_big_frame_buffers_are_reused_not_page_faulted_every_frame(mode):
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", _FAULTS_PER_FRAME, mode], capture_output=True,
                         text=True, check=True).stdout.split()  # fmt: skip
    applied, faults = out[0] == "True", float(out[1])
    if mode == "keep":  # glibc here: applied, and a frame touches no fresh page
        assert applied and faults < 10, faults
    else:  # glibc's defaults: the freed blocks go back to the system, ~1,200 pages each
        assert faults > 1000, faults
