"""``hrc bench soak --minutes N [--json FILE]``: the demo graph for a long run, bag looping.

The graph is ``graphs/demo.yaml`` as ``hrc demo`` runs it (default grouped launch, respawn as
configured there), except that the arm keeps moving between two poses (``cycle``) and never ends
the run. A probe node in this process (its own DDS participant) takes the arrival time of every
``/hrc/joint_command`` and ``/hrc/human_model``; every ``--sample`` seconds the RSS and CPU of
each launched process are read (psutil). Reported (one JSON like every bench):

* ``soak_command_interval``: command intervals (median / p99 / max = the longest gap), mean
  command rate over the run;
* ``soak_model_interval``: the same for human models; ``stalls``: model gaps > ``--stall`` s
  (1 s; the bag loops without a pause, so any such gap is a stall or a restart);
* ``soak_rss_<process>``: RSS samples; growth = last − first sample after the warm-up, and
  scaled to MB per 30 min;
* restarts per process (the launcher's respawns).
"""

from __future__ import annotations

import argparse
import itertools
import os
import random
import threading
import time
from importlib import resources
from pathlib import Path
from typing import Any

GROUP = "bench"


def soak_specs(bag: Path, rate: float = 1.0, control_priority: int = 0) -> list:
    """The demo graph, with the arm cycling between two poses for ever.

    ``control_priority`` > 0: the control process (avoidance + sim) runs SCHED_FIFO at it after
    its warm-up (``priority:`` in the graph) instead of the shipped 50; 0: as shipped.
    """
    import yaml

    from hrc_bringup.graph_bench import POSES
    from hrc_bringup.launcher import load_graph

    cfg_dir = Path(str(resources.files("hrc_bringup") / "config"))
    text = Path(str(resources.files("hrc_bringup") / "graphs" / "demo.yaml")).read_text()
    data = yaml.safe_load(text.replace("BAG", str(bag)).replace("CONFIG_DIR", str(cfg_dir)))
    for n in data["nodes"]:
        if n["name"] == "avoidance_node":
            n["params"].update(poses=POSES, cycle=True, duration=3.0, exit_after_goal=-1.0)
            if control_priority:
                n["priority"] = int(control_priority)
        if n["name"] == "bag_replay":
            n["params"]["rate"] = float(rate)
    specs, _ = load_graph(data, "demo.yaml")
    return specs


class _Probe:
    """Arrival times (monotonic s) of commands and models, in a thread of this process."""

    def __init__(self, domain_id: int, priority: int = 0) -> None:
        self.priority = priority  # SCHED_FIFO of the probe's threads (0: normal), see start()
        self.cmd: list[float] = []
        self.cmd_stamp: list[float] = []  # header stamps (s): when the avoidance node published
        self.model: list[float] = []
        self._domain = domain_id
        self._stop = threading.Event()
        self._ready = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)

    def _spin(self) -> None:
        import rclpy
        from hrc_ros.spin import freeze_heap, raise_priority
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from sensor_msgs.msg import JointState

        from hrc_interfaces.msg import HumanModel

        ctx = Context()
        rclpy.init(context=ctx, domain_id=self._domain)
        node = Node("soak_probe", context=ctx)
        clock = time.monotonic

        def on_cmd(m: JointState) -> None:
            self.cmd.append(clock())
            self.cmd_stamp.append(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec)

        node.create_subscription(JointState, "/hrc/joint_command", on_cmd, 10)
        node.create_subscription(HumanModel, "/hrc/human_model",
                                 lambda _m: self.model.append(clock()), 10)  # fmt: skip
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        freeze_heap()  # as the nodes do: no full collection delays an arrival time
        if self.priority > 0:  # this thread and the middleware threads its init started only
            mine = {int(t) for t in os.listdir("/proc/self/task")} - self._before
            self.priority = raise_priority(self.priority, sorted(mine))
        self._ready.set()
        try:
            while not self._stop.is_set():
                ex.spin_once(timeout_sec=0.1)
        finally:
            ex.shutdown(timeout_sec=1.0)
            node.destroy_node()
            ctx.try_shutdown()

    def start(self) -> None:
        """Start the probe; with ``priority`` its threads run SCHED_FIFO, like a servo driver's.

        Only its own threads: the launcher's children would inherit FIFO from a FIFO thread.
        """
        self._before = {int(t) for t in os.listdir("/proc/self/task")}
        self.thread.start()
        self._ready.wait(30.0)

    def stop(self) -> None:
        self._stop.set()
        self.thread.join(10.0)


class _Sampler:
    """RSS (MB) and CPU (% of one core) of the launched processes every ``period_s``."""

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self.pids: dict[str, int] = {}
        self.samples: list[dict[str, Any]] = []  # {"t": s, "rss_mb": {...}, "cpu": {...}}
        self._stop = threading.Event()
        self._t0 = time.monotonic()
        self._cpu0: dict[str, tuple[int, float, float]] = {}
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _sample(self) -> None:
        import psutil

        now = time.monotonic()
        rss, cpu = {}, {}
        for name, pid in dict(self.pids).items():
            try:
                p = psutil.Process(pid)
                rss[name] = p.memory_info().rss / 1e6
                t = p.cpu_times()
                used = t.user + t.system
            except psutil.Error:
                continue
            prev = self._cpu0.get(name)
            if prev is not None and prev[0] == pid and now > prev[1]:
                cpu[name] = 100.0 * (used - prev[2]) / (now - prev[1])
            self._cpu0[name] = (pid, now, used)
        self.samples.append({"t": now - self._t0, "rss_mb": rss, "cpu_percent": cpu,
                             "pids": dict(self.pids)})  # fmt: skip

    def _run(self) -> None:
        while not self._stop.wait(self.period_s):
            self._sample()

    def start(self) -> None:
        self._t0 = time.monotonic()
        self.thread.start()

    def stop(self) -> None:
        self._stop.set()
        self.thread.join(5.0)
        self._sample()


#: The machine's own pauses, measured beside the graph: a process that only sleeps to a fixed
#: grid (at the probe's priority) and prints how late each wake-up was, with its monotonic time.
_SLEEPER = """
import os, signal, sys, time
prio, T, end = int(sys.argv[1]), float(sys.argv[5]), time.monotonic() + float(sys.argv[2])
n = 0
def _stop(*_):
    print(f"n {n}", flush=True)
    os._exit(0)
signal.signal(signal.SIGTERM, _stop)
if int(sys.argv[4]) >= 0:
    os.sched_setaffinity(0, {int(sys.argv[4])})
if prio > 0:
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(prio))
    except OSError:
        pass
t0, k = time.monotonic(), 0
while True:
    k += 1
    due = t0 + k * T
    if due > end:
        break
    d = due - time.monotonic()
    if d > 0:
        time.sleep(d)
    late = time.monotonic() - due
    n += 1
    if late > float(sys.argv[3]):
        print(f"{due:.4f} {late:.4f}", flush=True)
    k += int(late // T)  # one pause, one report: skip the grid points it covered
print(f"n {n}", flush=True)
"""


class _Sleeper:
    """The baseline: how late processes that do nothing but sleep to a fixed grid wake up.

    One process pinned to each CPU this bench may use (no GIL shared with the probe). A pause
    of a vCPU (the hypervisor running something else: the steal time in /proc/stat; here
    100 ms at a time, every 1-2 min, on one vCPU or both) delays whatever runs on it, at any
    priority: a command gap at such a pause is the machine's, not the graph's. The grid is
    ``period_s`` = 2 ms (each sleeper ~2 % of a core: 0.22 s CPU for two in 5 s), so every
    pause ≥ 12 ms overlaps a wake-up and shows as ≥ 10 ms late; a 30 Hz grid caught a 30 ms
    pause as ≥ 10 ms late only when a wake-up fell in its first 20 ms (about 60 % of them).
    A late wake-up skips the grid points it passed, so each pause is reported once. At normal
    priority a sleeper also waits for the graph's own processes on its CPU (CFS): only at the
    probe's real-time priority is a late wake-up the machine's alone.
    """

    def __init__(self, priority: int, seconds: float, report_s: float = 0.005,
                 period_s: float = 0.002) -> None:  # fmt: skip
        import subprocess
        import sys

        cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else [-1]
        self.procs = [subprocess.Popen(
            [sys.executable, "-c", _SLEEPER, str(priority), str(seconds), str(report_s),
             str(cpu), str(period_s)], stdout=subprocess.PIPE, text=True) for cpu in cpus]  # fmt: skip

    def result(self) -> tuple[list[tuple[float, float]], int]:
        """Every wake-up over 5 ms late: (monotonic due time, lateness s), and the count.

        All CPUs' in time order; the count is the smallest per CPU.
        """
        events, counts = [], []
        for proc in self.procs:
            proc.terminate()
            out, _ = proc.communicate(timeout=10)
            n = 0
            for line in out.splitlines():
                a, b = line.split()
                if a == "n":
                    n = int(b)
                else:
                    events.append((float(a), float(b)))
            counts.append(n)
        return sorted(events), min(counts, default=0)


def machine_pauses(events: list[tuple[float, float]], n: int, gaps: list[tuple[float, float]],
                   *, t0: float, window_s: float = 0.2) -> dict[str, Any]:  # fmt: skip
    """The baseline row, and which command gaps > 50 ms a machine pause explains.

    ``gaps``: (end time, length) of the command intervals over 50 ms, monotonic s; a gap is
    the machine's when the sleeper woke ≥ 10 ms late within ``window_s`` of it.
    """
    import numpy as np

    late = np.array([x for _, x in events]) if events else np.zeros(0)
    big = [t for t, x in events if x >= 0.010]
    explained = [g for g in gaps if any(g[0] - g[1] - window_s <= t <= g[0] + window_s
                                        for t in big)]  # fmt: skip
    rest = [g for g in gaps if g not in explained]
    return {"name": "soak_machine_baseline", "median_s": float("nan"), "p99_s": float("nan"),
            "n": n, "wakeups_over_10ms": int(np.sum(late >= 0.010)),
            "wakeups_over_17ms": int(np.sum(late >= 0.017)),
            "longest_late_s": float(late.max()) if late.size else 0.0,
            "gaps_over_50ms_at_machine_pauses": len(explained),
            "gaps_over_50ms_not_explained": len(rest),
            "longest_gap_not_explained_s": max((x for _, x in rest), default=0.0),
            "pauses": [[round(t - t0, 3), round(x, 4)] for t, x in events if x >= 0.010]}  # fmt: skip


def summarize(cmd_t: list[float], model_t: list[float], samples: list[dict[str, Any]],
              restarts: dict[str, int], *, t_lo: float, t_hi: float, stall_s: float,
              period: float = 1 / 30.0) -> list[dict[str, Any]]:  # fmt: skip
    """The result rows of one soak (arrival times and sample times relative to one origin)."""
    import numpy as np

    from hrc_bringup.bench import stats

    rows: list[dict[str, Any]] = []
    for name, times in (("command", cmd_t), ("model", model_t)):
        t = np.asarray([x for x in times if t_lo <= x <= t_hi])
        if t.size < 3:
            rows.append({"name": f"soak_{name}_interval", "median_s": float("nan"),
                         "p99_s": float("nan"), "max_s": float("inf"), "n": int(t.size),
                         "rate_hz": 0.0, "gaps_over_stall": 1})  # fmt: skip
            continue
        dt = np.diff(t)
        # A stall: a gap longer than stall_s, including after the last one (not before the
        # first: a loaded machine may take longer than the warm-up to start the graph).
        edges = np.concatenate([dt, [t_hi - t[-1]]])
        rows.append(stats(dt, f"soak_{name}_interval",
                          first_s=float(t[0]),
                          rate_hz=float((t.size - 1) / (t[-1] - t[0])),
                          rate_error=float((t.size - 1) / (t[-1] - t[0]) * period - 1.0),
                          longest_gap_s=float(edges.max()),
                          gaps_over_50ms=int(np.sum(dt > 0.050)),
                          gaps_over_stall=int(np.sum(edges > stall_s))))  # fmt: skip
    names = sorted({k for s in samples for k in s["rss_mb"]})
    for name in names:
        pts = [(s["t"], s["rss_mb"][name], s["pids"].get(name)) for s in samples
               if name in s["rss_mb"] and s["t"] >= t_lo]  # fmt: skip
        if not pts:
            continue
        # Growth within the last process instance (a restart starts a new one).
        last_pid = pts[-1][2]
        own = [(t, r) for t, r, pid in pts if pid == last_pid]
        rss = [r for _, r, _ in pts]
        growth = own[-1][1] - own[0][1]
        span = max(own[-1][0] - own[0][0], 1e-9)
        cpu = [s["cpu_percent"][name] for s in samples
               if name in s["cpu_percent"] and s["t"] >= t_lo]  # fmt: skip
        rows.append({"name": f"soak_rss_{name}", "median_s": float("nan"), "p99_s": float("nan"),
                     "n": len(rss), "rss_first_mb": own[0][1], "rss_last_mb": own[-1][1],
                     "rss_max_mb": max(rss), "rss_growth_mb": growth,
                     "rss_growth_mb_per_30min": growth / span * 1800.0 if span > 60 else None,
                     "cpu_median_percent": float(np.median(cpu)) if cpu else None,
                     "restarts": int(restarts.get(name, 0)),
                     "series": [[round(t, 1), round(r, 2)] for t, r, _ in pts]})  # fmt: skip
    return rows


def stamp_gaps(arrival: list[float], stamps: list[float], *, t_lo: float,
               t_hi: float, step_s: float = 0.5) -> dict[str, Any]:  # fmt: skip
    """Intervals of the commands' header stamps (as published) over the measured window.

    Beside the arrival intervals: a gap in both is the avoidance node's; one in the arrivals
    only happened on the way (transport, or this probe's own process). The stamps are wall
    clock: an interval whose stamp step differs from its arrival step by more than ``step_s``
    is the system clock being stepped (seen here: +28 s once in a 3-min soak on a freshly
    booted VM, besides a 500 ppm slew), not a publishing gap; those are counted, not pooled.
    """
    import numpy as np

    from hrc_bringup.bench import stats

    pairs = [(a, s) for a, s in zip(arrival, stamps, strict=True) if t_lo <= a <= t_hi]
    if len(pairs) < 3:
        return {"name": "soak_command_stamp_interval", "median_s": float("nan"),
                "p99_s": float("nan"), "n": len(pairs), "longest_gap_s": float("inf")}  # fmt: skip
    a, t = np.asarray(pairs).T
    dt, da = np.diff(t), np.diff(a)
    step = np.abs(dt - da) > step_s
    dt = dt[~step]
    return stats(dt, "soak_command_stamp_interval", longest_gap_s=float(dt.max()),
                 gaps_over_50ms=int(np.sum(dt > 0.050)), clock_steps=int(step.sum()))  # fmt: skip


def _run(args: argparse.Namespace) -> int:
    from hrc_bringup.bench import write_report
    from hrc_bringup.launcher import run_graph
    from hrc_bringup.ros_env import apply_ros_env

    if not (args.minutes > 0 and args.minutes <= 24 * 60):
        print(f"hrc bench soak: --minutes must be in (0, 1440], got {args.minutes}",
              file=__import__("sys").stderr)  # fmt: skip
        return 2
    if not 0 <= args.control_priority <= 99:
        print(f"hrc bench soak: --control-priority must be in [0, 99], got {args.control_priority}",
              file=__import__("sys").stderr)  # fmt: skip
        return 2
    dom = (args.domain_id if args.domain_id is not None
           else random.Random(os.getpid()).randrange(1, 100))  # fmt: skip
    apply_ros_env(dom)
    bag = Path(args.bag).expanduser().resolve()
    specs = soak_specs(bag, args.rate, args.control_priority)
    seconds = args.minutes * 60.0
    # The probe stands in for the arm's driver: at the control loop's priority (if any).
    prio = (args.probe_priority if args.probe_priority is not None
            else max((n.priority for n in specs), default=0))  # fmt: skip
    probe, sampler = _Probe(dom, prio), _Sampler(args.sample)
    restarts: dict[str, int] = {}
    log_lines: list[str] = []

    def log(line: str) -> None:
        log_lines.append(f"{time.monotonic() - t0:8.1f} {line}")
        print(line, flush=True)

    def on_start(pids: dict[str, int]) -> None:
        sampler.pids = dict(pids)

    probe.start()
    sleeper = _Sleeper(probe.priority, seconds + 30.0)
    t0 = time.monotonic()
    sampler._t0 = t0
    sampler.start()
    print(f"[bench soak] {args.minutes:g} min, {args.mode} launch, domain {dom}, bag {bag}, "
          f"probe priority {probe.priority or 'normal'}")  # fmt: skip
    code = run_graph(specs, domain_id=dom, timeout_s=seconds, mode=args.mode, log=log,
                     on_start=on_start, restarts=restarts)  # fmt: skip
    sampler.stop()
    probe.stop()
    rel = [t - t0 for t in probe.cmd], [t - t0 for t in probe.model]
    rows = summarize(*rel, sampler.samples, restarts, t_lo=args.warmup, t_hi=seconds - 0.5,
                     stall_s=args.stall)  # fmt: skip
    rows.append(stamp_gaps(rel[0], probe.cmd_stamp, t_lo=args.warmup, t_hi=seconds - 0.5))
    arr = [t for t in probe.cmd if args.warmup <= t - t0 <= seconds - 0.5]
    gaps = [(b, b - a) for a, b in itertools.pairwise(arr) if b - a > 0.050]
    rows.append(machine_pauses(*sleeper.result(), gaps, t0=t0))
    by = {r["name"]: r for r in rows}
    cmd, model = by["soak_command_interval"], by["soak_model_interval"]
    stalls = model["gaps_over_stall"]
    growth = {r["name"][9:]: r["rss_growth_mb_per_30min"] for r in rows
              if r["name"].startswith("soak_rss_")}  # fmt: skip
    verdict = {
        "stalls": stalls,
        "restarts": sum(restarts.values()),
        "command_rate_hz": cmd.get("rate_hz"),
        "longest_command_gap_s": cmd.get("longest_gap_s"),
        "longest_command_stamp_gap_s": by["soak_command_stamp_interval"].get("longest_gap_s"),
        "model_rate_hz": model.get("rate_hz"),
        # the gaps a pause of the whole machine does not explain (baseline sleeper)
        "longest_command_gap_not_at_machine_pause_s":
            by["soak_machine_baseline"]["longest_gap_not_explained_s"],
        "machine_longest_late_s": by["soak_machine_baseline"]["longest_late_s"],
        "rss_growth_mb_per_30min": growth,
        "pass": bool(stalls == 0 and code == 0 and abs(cmd.get("rate_error", 1.0)) <= 0.01
                     and cmd.get("longest_gap_s", 1.0) < 0.050
                     and all(g is not None and g < 10.0 for g in growth.values())),
    }  # fmt: skip
    write_report(rows, args.json, minutes=args.minutes, mode=args.mode, bag=str(bag),
                 probe_priority=probe.priority,
                 rate=args.rate, graph_exit_code=code, verdict=verdict,
                 goal={"stalls": 0, "rss_growth_mb_per_30min": 10.0, "command_rate_hz": [29.7, 30.3],
                       "longest_command_gap_s": 0.050},
                 launcher_log=log_lines)  # fmt: skip
    print(f"[bench soak] commands {cmd.get('rate_hz', 0):.2f} Hz, longest gap "
          f"{cmd.get('longest_gap_s', float('inf')) * 1e3:.0f} ms (as published "
          f"{verdict['longest_command_stamp_gap_s'] * 1e3:.0f} ms, wall-clock steps "
          f"{by['soak_command_stamp_interval'].get('clock_steps', 0)}); models "
          f"{model.get('rate_hz', 0):.2f} Hz; stalls {stalls}; restarts {restarts or 0}")  # fmt: skip
    mb = by["soak_machine_baseline"]
    print(f"[bench soak] machine baseline (a sleeper per CPU, 2 ms grid): {mb['wakeups_over_10ms']} wake-ups "
          f"≥ 10 ms late, longest {mb['longest_late_s'] * 1e3:.0f} ms; command gaps > 50 ms at "
          f"those pauses {mb['gaps_over_50ms_at_machine_pauses']}, elsewhere "
          f"{mb['gaps_over_50ms_not_explained']} (longest "
          f"{mb['longest_gap_not_explained_s'] * 1e3:.0f} ms)")  # fmt: skip
    for name, g in growth.items():
        print(f"[bench soak]   RSS {name}: {by['soak_rss_' + name]['rss_first_mb']:.0f} → "
              f"{by['soak_rss_' + name]['rss_last_mb']:.0f} MB"
              + (f" ({g:+.1f} MB / 30 min)" if g is not None else ""))  # fmt: skip
    print(f"[bench soak] {'PASS' if verdict['pass'] else 'FAIL'}")
    if args.json:
        print(f"wrote {args.json}")
    return 0 if code == 0 else 1


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``hrc bench soak``."""
    p = sub.add_parser("soak", help="long run of the demo graph: stalls, RSS growth, command gaps")
    p.add_argument("--minutes", type=float, default=30.0, help="run time (min)")
    p.add_argument("--json", default=None, help="write the report here")
    p.add_argument("--bag", default="bags/synthetic_reach", help="camera bag (looped)")
    p.add_argument("--mode", choices=("grouped", "single", "process"), default="grouped")
    p.add_argument("--rate", type=float, default=1.0, help="replay speed factor")
    p.add_argument("--sample", type=float, default=30.0, help="RSS sampling period (s)")
    p.add_argument("--warmup", type=float, default=10.0, help="not measured at the start (s)")
    p.add_argument("--stall", type=float, default=1.0, help="a model gap longer than this (s)")
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID")
    p.add_argument("--control-priority", type=int, default=0,
                   help="SCHED_FIFO priority 1-99 of the control process after warm-up (0: "
                   "as graphs/demo.yaml ships: 50)")  # fmt: skip
    p.add_argument("--probe-priority", type=int, default=None,
                   help="SCHED_FIFO priority of the probe's threads (default: the graph's "
                   "highest node priority, as a driver beside a real-time loop; 0: normal)")  # fmt: skip
    p.set_defaults(func=_run)
