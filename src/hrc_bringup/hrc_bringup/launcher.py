"""Start an hrc node graph from a YAML file without ros2cli/launch.

Modes: ``single`` (all nodes in one process on one executor, :mod:`hrc_bringup.single_process`),
``process`` (one process per node) and ``grouped`` (one process per ``group`` of the config;
nodes without a group alone). :data:`DEFAULT_MODE` is chosen by ``hrc bench graph`` (numbers in
src/hrc_bringup/README.md).

Config::

    domain_id: 42            # optional; default: ROS_DOMAIN_ID of the environment
    nodes:
      - name: sim_node                        # label for logs
        module: hrc_sim.ros.sim_node          # run as ``python -m MODULE --ros-args ...``
        params: {rate_hz: 30.0}               # written to a params file under ``/**``
        remap: {/joint_states: /sim/joint_states}
        on_exit: shutdown                     # shutdown (default): a clean exit ends the graph;
                                              # ignore: a clean exit is fine, the rest go on
        group: control                        # grouped mode: nodes of a group share a process
        respawn: true                         # restart the process when it dies (exit code != 0
                                              # or a signal; a stalled node exits itself, see
                                              # hrc_perception.ros.watchdog), as ros2 launch does
        respawn_delay: 1.0                    # seconds before the restart (default 1)
        priority: 50                          # SCHED_FIFO priority 1-99 of the node's process
                                              # (the control loop, as ros2_control runs its
                                              # update thread); 0 (default): normal. Passed
                                              # as HRC_RT_PRIORITY when this machine permits it
                                              # (root, or ulimit -r; else a log line), applied
                                              # by the node once warmed up (hrc_ros.spin)

Every child gets :func:`hrc_bringup.ros_env.ros_env` (shared-memory Fast DDS profile,
localhost discovery). Ctrl-C or SIGTERM is forwarded to every node (SIGINT), then
SIGTERM/SIGKILL after a grace period; a launcher killed outright takes its nodes along
(``PR_SET_PDEATHSIG``: each gets SIGTERM). A node that exits non-zero ends the graph with exit
code 1, unless it (or, in grouped/single mode, a node of its process) has ``respawn``: then its
process is started again after ``respawn_delay`` and the restart is logged (``[launch] ...
restarting``); the rest of the graph keeps running (the avoidance node brakes on the missing
models meanwhile).
"""

from __future__ import annotations

import ctypes
import json
import math
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from hrc_bringup.ros_env import clean_stale_shm, ros_env

__all__ = ["DEFAULT_MODE", "MODES", "GraphConfigError", "NodeSpec", "load_graph", "run_graph"]

MODES = ("grouped", "single", "process")
DEFAULT_MODE = "grouped"


class GraphConfigError(ValueError):
    """A launch config that is unreadable or has a bad field (names file and field)."""

    def __init__(self, source: str, field: str, reason: str) -> None:
        self.source, self.field, self.reason = source, field, reason
        super().__init__(f"{source}: {field}: {reason}")

    def __reduce__(self) -> tuple[type, tuple[str, str, str]]:  # picklable across processes
        return type(self), (self.source, self.field, self.reason)


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph."""

    name: str
    module: str
    params: dict[str, Any] = field(default_factory=dict)
    remap: dict[str, str] = field(default_factory=dict)
    on_exit: str = "shutdown"
    group: str | None = None
    respawn: bool = False
    respawn_delay: float = 1.0
    priority: int = 0  # SCHED_FIFO priority of the node's process (0: normal scheduling)


def partition(specs: list[NodeSpec], mode: str) -> list[tuple[str, list[NodeSpec]]]:
    """The processes of a graph: ``(label, nodes)`` each.

    ``single``: one process; ``process``: one per node; ``grouped``: one per ``group`` value,
    nodes without a group alone.
    """
    if mode == "single":
        return [("graph", list(specs))]
    if mode == "process":
        return [(s.name, [s]) for s in specs]
    out: dict[str, list[NodeSpec]] = {}
    for s in specs:
        out.setdefault(s.group or s.name, []).append(s)
    return list(out.items())


def load_graph(
    data: dict[str, Any] | str | Path, source: str = "<dict>"
) -> tuple[list[NodeSpec], int | None]:
    """Parse a graph config (mapping or YAML path) into node specs and the domain id."""
    if not isinstance(data, dict):
        source = str(data)
        try:
            data = yaml.safe_load(Path(data).read_text())
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
            reason = str(exc).replace("\n", " ")  # YAML errors span lines: keep one
            raise GraphConfigError(
                source, "<file>", f"not a readable YAML file: {reason}"
            ) from None
    if not isinstance(data, dict) or not isinstance(data.get("nodes"), list) or not data["nodes"]:
        raise GraphConfigError(source, "nodes", "must be a non-empty list")
    specs = []
    for i, n in enumerate(data["nodes"]):
        where = f"nodes[{i}]"
        if not isinstance(n, dict) or not isinstance(n.get("module"), str):
            raise GraphConfigError(source, where, "needs a 'module' string")
        unknown = set(n) - {"name", "module", "params", "remap", "on_exit", "group", "respawn",
                            "respawn_delay", "priority"}  # fmt: skip
        if unknown:
            raise GraphConfigError(source, f"{where}.{sorted(unknown)[0]}", "unknown key")
        if n.get("on_exit", "shutdown") not in ("shutdown", "ignore"):
            raise GraphConfigError(source, f"{where}.on_exit", "must be shutdown or ignore")
        if not isinstance(n.get("group", ""), str):
            raise GraphConfigError(source, f"{where}.group", "must be a string")
        for key in ("params", "remap"):
            if not isinstance(n.get(key, {}), dict):
                raise GraphConfigError(source, f"{where}.{key}", "must be a mapping")
        if not isinstance(n.get("respawn", False), bool):
            raise GraphConfigError(source, f"{where}.respawn", "must be true or false")
        delay = n.get("respawn_delay", 1.0)
        if (isinstance(delay, bool) or not isinstance(delay, int | float)
                or not math.isfinite(delay) or not 0.0 <= delay <= 600.0):  # fmt: skip
            raise GraphConfigError(source, f"{where}.respawn_delay", "must be in [0, 600] s")
        prio = n.get("priority", 0)
        if isinstance(prio, bool) or not isinstance(prio, int) or not 0 <= prio <= 99:
            raise GraphConfigError(source, f"{where}.priority", "must be an integer in [0, 99]")
        specs.append(NodeSpec(str(n.get("name", n["module"].rsplit(".", 1)[-1])), n["module"],
                              dict(n.get("params", {})), dict(n.get("remap", {})),
                              n.get("on_exit", "shutdown"), n.get("group"),
                              n.get("respawn", False), float(delay), prio))  # fmt: skip
    dom = data.get("domain_id")
    if dom is not None and not isinstance(dom, int):
        raise GraphConfigError(source, "domain_id", f"must be an integer, got {dom!r}")
    return specs, dom


def _params_file(spec: NodeSpec, params_dir: Path) -> str | None:
    if not spec.params:
        return None
    f = params_dir / f"{spec.name}.yaml"
    f.write_text(yaml.safe_dump({"/**": {"ros__parameters": spec.params}}))
    return str(f)


def node_command(spec: NodeSpec, params_dir: Path) -> list[str]:
    """The command line of one node process."""
    cmd = [sys.executable, "-m", spec.module, "--ros-args"]
    f = _params_file(spec, params_dir)
    if f:
        cmd += ["--params-file", f]
    for a, b in spec.remap.items():
        cmd += ["-r", f"{a}:={b}"]
    return cmd


def single_process_command(specs: list[NodeSpec], params_dir: Path) -> list[str]:
    """The command line of the one process that runs every node (``single`` mode)."""
    graph = [{"name": s.name, "module": s.module, "params_file": _params_file(s, params_dir),
              "remap": s.remap, "on_exit": s.on_exit} for s in specs]  # fmt: skip
    f = params_dir / "graph.json"
    f.write_text(json.dumps(graph, indent=1))
    return [sys.executable, "-m", "hrc_bringup.single_process", str(f)]


_RT_PERMITTED: dict[int, bool] = {}


def realtime_permitted(priority: int, label: str, log=print) -> bool:
    """Whether this machine lets a process use SCHED_FIFO at ``priority`` (probed once).

    Tried with ``chrt -f P true`` (root in a container may still lack CAP_SYS_NICE or
    real-time bandwidth); refused, the process runs at normal priority and the launcher says so.
    """
    if priority <= 0:
        return False
    if priority not in _RT_PERMITTED:
        chrt = shutil.which("chrt")
        _RT_PERMITTED[priority] = chrt is not None and subprocess.run(
            [chrt, "-f", str(priority), "true"], capture_output=True).returncode == 0  # fmt: skip
    if not _RT_PERMITTED[priority]:
        log(f"[launch] {label}: SCHED_FIFO priority {priority} not permitted here (needs root or "
            f"ulimit -r {priority}): normal priority")  # fmt: skip
    return _RT_PERMITTED[priority]


def run_graph(
    specs: list[NodeSpec], *, domain_id: int | None = None, timeout_s: float | None = None,
    grace_s: float = 5.0, log=print, mode: str | None = None,
    env_extra: dict[str, str] | None = None, on_start=None, dds_profile: bool = True,
    restarts: dict[str, int] | None = None,
) -> int:  # fmt: skip
    """Run the graph until a node ends it, Ctrl-C, or ``timeout_s``; returns the exit code.

    Args:
        specs: the nodes.
        domain_id: ROS_DOMAIN_ID (default: the environment's).
        timeout_s: stop the graph after this long (None: run until a node ends it).
        grace_s: how long nodes get to exit after Ctrl-C before SIGTERM.
        log: where launcher messages go.
        mode: ``process`` or ``single`` (default :data:`DEFAULT_MODE`).
        env_extra: extra environment variables for the node processes.
        on_start: called with ``{label: pid}`` once every process runs, and again after each
            restart (benchmarks).
        dds_profile: load the shipped shared-memory Fast DDS profile (False: Fast DDS defaults).
        restarts: filled with ``{label: restarts}`` of the respawned processes.
    """
    mode = mode or DEFAULT_MODE
    if mode not in MODES:
        raise GraphConfigError("<run_graph>", "mode", f"must be one of {MODES}, got {mode!r}")
    env = ros_env(domain_id, profile=dds_profile)
    env.update(env_extra or {})
    clean_stale_shm()
    procs: dict[str, subprocess.Popen[bytes]] = {}
    code, stop = 0, False
    old = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

    def on_stop_signal(signum: int, frame: object) -> None:
        nonlocal stop
        stop = True

    # SIGTERM (systemd, a supervisor, `kill`) stops the graph like Ctrl-C: with the default
    # action the launcher died and its node processes ran on, orphaned (seven perception
    # processes found still running after a test terminated its `hrc launch`, 2026-12-17).
    for sig in old:
        signal.signal(sig, on_stop_signal)
    try:
        with tempfile.TemporaryDirectory(prefix="hrc-launch-") as tmp:
            # cwd outside the source tree: `python -m` puts cwd on sys.path, and /work/main/
            # hrc_kinematics would shadow the installed package as a namespace package.
            cmds: dict[str, list[str]] = {}
            envs: dict[str, dict[str, str]] = {}  # each process's environment

            def start(label: str) -> None:  # (again, for a respawn)
                procs[label] = subprocess.Popen(cmds[label], env=envs[label], cwd=tmp,
                                                preexec_fn=_die_with_parent)  # fmt: skip

            supervised = []
            for label, members in partition(specs, mode):
                d = Path(tmp) / label
                d.mkdir()
                if len(members) == 1 and mode != "single":
                    cmds[label] = node_command(members[0], d)
                else:
                    cmds[label] = single_process_command(members, d)
                prio = max(m.priority for m in members)
                rt = realtime_permitted(prio, label, log)  # raised by the node after warm-up
                envs[label] = {**env, "HRC_RT_PRIORITY": str(prio)} if rt else env
                start(label)
                names = ", ".join(m.name for m in members)
                log(f"[launch] started {label} (pid {procs[label].pid}): {names}")
                ends = any(m.on_exit == "shutdown" for m in members)
                respawn = [m for m in members if m.respawn]
                supervised.append(NodeSpec(label, "", on_exit="shutdown" if ends else "ignore",
                                           respawn=bool(respawn),
                                           respawn_delay=max((m.respawn_delay for m in respawn),
                                                             default=1.0)))  # fmt: skip
            specs = supervised
            if restarts is None:
                restarts = {}
            if on_start is not None:
                on_start({name: p.pid for name, p in procs.items()})
            t_end = None if timeout_s is None else time.monotonic() + timeout_s
            due: dict[str, float] = {}  # label → when a respawning process starts again
            while not stop:
                now = time.monotonic()
                for s in specs:
                    if s.name in due:
                        if now >= due[s.name]:
                            del due[s.name]
                            start(s.name)
                            restarts[s.name] = restarts.get(s.name, 0) + 1
                            log(f"[launch] restarted {s.name} (pid {procs[s.name].pid}), "
                                f"restart {restarts[s.name]}")  # fmt: skip
                            if on_start is not None:
                                on_start({name: p.pid for name, p in procs.items()})
                        continue
                    rc = procs[s.name].poll()
                    if rc is None:
                        continue
                    if rc != 0 and s.respawn:
                        log(f"[launch] {s.name} died with exit code {rc}: restarting in "
                            f"{s.respawn_delay:g} s")  # fmt: skip
                        due[s.name] = now + s.respawn_delay
                    elif rc != 0:
                        log(f"[launch] {s.name} died with exit code {rc}: stopping the graph")
                        code, stop = 1, True
                    elif s.on_exit == "shutdown":
                        log(f"[launch] {s.name} finished: stopping the graph")
                        stop = True
                if t_end is not None and time.monotonic() > t_end:
                    stop = True
                time.sleep(0.05)
            _stop_all(procs, grace_s, log)
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        clean_stale_shm()
    return code


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the launcher dies, even by SIGKILL (Linux)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: the SIGTERM/SIGINT handlers still stop it
        pass


def _stop_all(procs: dict[str, subprocess.Popen[bytes]], grace_s: float, log) -> None:
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    deadline = time.monotonic() + grace_s
    for name, p in procs.items():
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            log(f"[launch] {name} ignored Ctrl-C: terminating")
            p.terminate()
            try:
                p.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
