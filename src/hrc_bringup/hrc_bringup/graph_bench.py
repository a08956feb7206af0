"""``hrc bench graph``: camera → command latency, dropped frames and CPU of the node graph.

Each case runs bag_replay (looping, from memory) → perception → avoidance (cycling between
two poses) → sim, plus the recorder as the probe, for a fixed time in one launch mode; the
numbers come from the recorded MCAP (:mod:`hrc_bringup.run_report`) after a warm-up:

* latency: camera stamp (the replay's publish time) → the first ``/hrc/joint_command`` computed
  from that frame, as received by the recorder process;
* dropped frames: camera frames (30 Hz) between consecutive used frames that never reached a
  command (stamp gaps), counted over the measured window;
* CPU: % of one core per process (psutil), over the measured window;
* command timing: intervals between commands as received (p1/p99, p99 of ``|Δt/T − 1|``) and
  the sim's 30 Hz periods (between its ``/joint_states``, as received by the recorder) that got
  no new command or two (what a fixed-rate servo sampling the newest command would see).

Clouds: the shipped bag's 160×120 frames, and full 640×480 frames (4.9 MB each) rendered here
with depth noise into a temporary bag (zstd and uncompressed; the read speed of each is
measured too).
"""

from __future__ import annotations

import shutil
import tempfile
import threading
import time
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["GraphCase", "bag_read_rows", "count_dropped", "make_full_res_bag", "run_case"]

CONFIG_DIR = Path(str(resources.files("hrc_bringup") / "config"))
# Tool across the table and back (x 0.35 m, z 0.3 m, pointing down): the person reaches into it.
POSES = [0.35, 0.4, 0.3, np.pi, 0.0, np.pi / 2, 0.35, -0.4, 0.3, np.pi, 0.0, np.pi / 2]
Q0 = [-0.852, -0.3, 1.334, 0.0, 1.508, 0.719]


class GraphCase:
    """One measured configuration: launch mode, bag, perception config, DDS profile."""

    def __init__(self, name: str, mode: str, bag: Path, perception: Path, *,
                 dds_profile: bool = True, executor: str = "events") -> None:  # fmt: skip
        self.name, self.mode, self.bag, self.perception = name, mode, bag, perception
        self.dds_profile, self.executor = dds_profile, executor

    def specs(self, out: Path) -> list:
        """The nodes of this case (recorder first)."""
        from hrc_bringup.launcher import NodeSpec
        from hrc_bringup.run_report import RUN_TOPICS

        return [
            NodeSpec("bag_record", "hrc_sim.ros.recorder",
                     {"output": str(out), "topics": RUN_TOPICS}, on_exit="ignore",
                     group="control"),
            NodeSpec("bag_replay", "hrc_sim.ros.bag_replay",
                     {"bag": str(self.bag), "loop": True, "start_delay": 1.0},
                     group="perception"),
            NodeSpec("perception_node", "hrc_perception.ros.perception_node",
                     {"config": str(self.perception), "markers": False,
                      "background": str(self.perception.parent / "background_synthetic.npz")},
                     group="perception"),
            NodeSpec("avoidance_node", "hrc_avoidance.ros.avoidance_node",
                     {"poses": POSES, "cycle": True, "duration": 3.0}, group="control"),
            NodeSpec("sim_node", "hrc_sim.ros.sim_node", {"q0": Q0}, group="control"),
        ]  # fmt: skip


def make_full_res_bag(path: Path, frames: int = 30, *, compress: bool = True) -> dict[str, Any]:
    """Render ``frames`` noisy 640×480 synthetic frames (reach in and out) into an MCAP bag."""
    from hrc_sim.ros.make_bags import make_synthetic_bag

    t0 = time.perf_counter()
    counts = make_synthetic_bag(path, duration_s=(frames + 2) / 2 / 30.0, decimation=1,
                                t0_s=0.55, noise=True, compress=compress)  # fmt: skip
    size = sum(f.stat().st_size for f in Path(path).iterdir())
    return {"frames": sum(counts.values()), "bytes": size, "write_s": time.perf_counter() - t0}


def bag_read_rows(bags: dict[str, Path]) -> list[dict[str, Any]]:
    """Per-message read (decompress) time of each bag, one result row each."""
    from hrc_sim.ros.bags import read_bag

    from hrc_bringup.bench import stats

    rows = []
    for name, bag in bags.items():
        samples, nbytes = [], 0
        for _ in range(2):
            it = read_bag(bag)
            while True:
                t0 = time.perf_counter()
                m = next(it, None)
                if m is None:
                    break
                samples.append(time.perf_counter() - t0)
                nbytes += len(m.data)
        size = sum(f.stat().st_size for f in Path(bag).iterdir())
        rows.append(stats(samples, f"bag_read_{name}", bag_mb=size / 1e6,
                          message_mb=nbytes / len(samples) / 1e6))  # fmt: skip
    return rows


class _CpuSampler:
    """CPU seconds of a set of processes between ``start()`` and ``stop()`` (psutil)."""

    def __init__(self) -> None:
        self.pids: dict[str, int] = {}
        self._t0: dict[str, float] = {}
        self.result: dict[str, float] = {}
        self._w0 = 0.0
        self.machine = float("nan")

    def _cpu(self, pid: int) -> float:
        import psutil

        try:
            t = psutil.Process(pid).cpu_times()
            return t.user + t.system
        except psutil.Error:
            return float("nan")

    def start(self) -> None:
        import psutil

        self._w0 = time.monotonic()
        self._t0 = {k: self._cpu(p) for k, p in self.pids.items()}
        self._m0 = psutil.cpu_times()

    def stop(self) -> None:
        import psutil

        wall = time.monotonic() - self._w0
        self.result = {k: 100.0 * (self._cpu(p) - self._t0[k]) / wall
                       for k, p in self.pids.items()}  # fmt: skip
        # Whole machine, % of one core (2 cores = 200 %): what else was running shows here.
        m1 = psutil.cpu_times()
        busy = sum(getattr(m1, f) - getattr(self._m0, f) for f in ("user", "nice", "system",
                   "irq", "softirq", "steal") if hasattr(m1, f))  # fmt: skip
        self.machine = 100.0 * busy / wall


def count_dropped(stamps: np.ndarray, period: float) -> int:
    """Frames missing between consecutive used camera stamps (a 30 Hz camera)."""
    gaps = np.diff(np.sort(stamps))
    return int(np.sum(np.maximum(np.round(gaps / period) - 1, 0)))


def run_case(case: GraphCase, *, seconds: float, warmup_s: float, domain_id: int,
             log=print, keep: Path | None = None) -> dict[str, Any]:  # fmt: skip
    """Run one case; returns its result row (latency in s, CPU in % of one core).

    ``keep``: record the run into ``keep/<case name>`` (a bag ``hrc report`` reads) instead of
    a temporary directory.
    """
    from hrc_bringup.bench import stats
    from hrc_bringup.launcher import run_graph
    from hrc_bringup.run_report import _sec, command_timing, load_run

    cpu = _CpuSampler()

    def on_start(pids: dict[str, int]) -> None:
        cpu.pids = pids
        threading.Timer(warmup_s, cpu.start).start()
        threading.Timer(seconds - 0.5, cpu.stop).start()

    with tempfile.TemporaryDirectory(prefix="hrc-bench-graph-") as tmp:
        out = Path(tmp) / "run" if keep is None else Path(keep) / case.name
        if keep is not None:
            shutil.rmtree(out, ignore_errors=True)
            out.parent.mkdir(parents=True, exist_ok=True)
        t_start = time.time()
        code = run_graph(case.specs(out), domain_id=domain_id, timeout_s=seconds,
                         mode=case.mode, log=log, on_start=on_start,
                         env_extra={"HRC_EXECUTOR": case.executor},
                         dds_profile=case.dds_profile)  # fmt: skip
        if code != 0:
            raise RuntimeError(f"graph of case {case.name} failed (exit {code})")
        rows = load_run(out)
    t_lo, t_hi = t_start + warmup_s, t_start + seconds - 0.5
    cmd_rx = {_sec(c.header.stamp): t for t, c in rows["/hrc/joint_command"]}
    first: dict[float, Any] = {}
    for _, s in rows["/hrc/status"]:
        ms = _sec(s.model_stamp)
        if t_lo <= ms <= t_hi and ms not in first:
            first[ms] = s
    lat = [cmd_rx[_sec(s.header.stamp)] - ms for ms, s in first.items()
           if _sec(s.header.stamp) in cmd_rx]  # fmt: skip
    if not lat:
        raise RuntimeError(f"case {case.name}: no command computed from a camera frame")
    used = np.array(sorted(first))
    wait = [s.model_age - s.model_latency for s in first.values()]  # model receipt → step
    models = np.array([_sec(m.header.stamp) for _, m in rows["/hrc/human_model"]])
    models = models[(models >= t_lo) & (models <= t_hi)]
    cmd_t = np.array(sorted(t for t in cmd_rx.values() if t_lo <= t <= t_hi))
    # The servo's ticks are its joint states' stamps (the sim's clock at the tick), not when
    # the recorder got them: in the control process the recorder's callbacks queue behind a
    # step, so a command sent right after a tick could be received before that tick's joint
    # state and counted in the period before.
    servo_t = np.array([_sec(m.header.stamp) for t, m in rows["/joint_states"]
                        if t_lo <= t <= t_hi])  # fmt: skip
    timing = {f"command_{k}": v for k, v in command_timing(cmd_t, servo_t, 1 / 30.0).items()}
    tm: dict[str, list[float]] = {"transport": [], "node_total": []}
    for _, m in rows["/hrc/human_model"]:
        if t_lo <= _sec(m.header.stamp) <= t_hi:
            d = dict(zip(m.timing_names, m.timing_values, strict=True))
            for k in set(tm) | set(d):  # every pipeline stage too, as `hrc bench perception`
                tm.setdefault(k, []).append(d.get(k, np.nan))
    stages = {
        k: float(np.nanmedian(v)) for k, v in tm.items() if k not in ("transport", "node_total")
    }
    row = stats(lat, f"graph_{case.name}", mode=case.mode, executor=case.executor,
                dds_profile=case.dds_profile, frames_used=int(used.size),
                dropped_frames=count_dropped(used, 1 / 30.0),
                models_recorded=int(models.size),
                command_rate_hz=float(1.0 / np.median(np.diff(cmd_t))),
                command_mean_rate_hz=float((cmd_t.size - 1) / (cmd_t[-1] - cmd_t[0])),
                transport_median_s=float(np.nanmedian(tm["transport"])),
                transport_p99_s=float(np.nanpercentile(tm["transport"], 99)),
                perception_median_s=float(np.nanmedian(tm["node_total"])),
                perception_p99_s=float(np.nanpercentile(tm["node_total"], 99)),
                pipeline_median_s=stages.get("total", float("nan")),
                stage_median_s=stages,
                tick_wait_median_s=float(np.median(wait)),
                tick_wait_p99_s=float(np.percentile(wait, 99)),
                cpu_percent=cpu.result, cpu_total_percent=float(sum(cpu.result.values())),
                machine_cpu_percent=cpu.machine,
                window_s=t_hi - t_lo, **timing)  # fmt: skip
    return row
