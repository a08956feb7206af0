"""Summary, latency breakdown and plots of a recorded graph run (the MCAP bag of ``hrc demo``).

Latency components, all on the ROS (system) clock, per camera frame:

* ``transport``: camera stamp (= the replay's publish time, restamped) → perception callback;
* ``perception``: the perception callback (decode, pipeline, message build);
* ``model_transport``: perception done → the avoidance node has the model
  (``model_latency − transport − perception``: publish, DDS, the avoidance executor's wait);
* ``tick_wait``: model receipt → the control step that first used it (``model_age − model_latency``);
* ``camera_to_command``: camera stamp → the first command computed from it, as received by the
  recorder (a subscriber like the arm).

``model_age`` of every status (what ``max_model_age`` is compared with) is the age of the model
in use at that step.

``min_separation_m`` is measured independently of the controller (:func:`robot_separation`):
the recorded joint states against the recorded human models, so it is defined for every
controller (also ``none``); the controller's own ``AvoidanceStatus.min_distance`` is reported
as ``controller_min_distance_m``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from hrc_ros import topics

__all__ = [
    "RUN_TOPICS",
    "Separation",
    "command_timing",
    "first_uses",
    "load_run",
    "plot_run",
    "report_html",
    "robot_separation",
    "summarize_run",
]

RUN_TOPICS = ["/hrc/status", "/hrc/joint_command", "/joint_states", "/hrc/human_model"]
# Also recorded by hrc demo, for RViz/Foxglove replay (not read by the summary).
VIEW_TOPICS = ["/tf", "/tf_static", "/hrc/markers/human", "/hrc/markers/arm"]
# The camera cloud, recorded decimated (every CLOUD_EVERY-th frame: 3 Hz of the 30 Hz camera).
CLOUD_TOPIC = topics.absolute(topics.CLOUD)
CLOUD_EVERY = 10


def _sec(stamp: Any) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def load_run(bag: str | Path) -> dict[str, Any]:
    """Deserialize the recorded topics of a run into plain arrays."""
    from hrc_sim.ros.bags import read_bag
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState, PointCloud2

    from hrc_interfaces.msg import AvoidanceStatus, HumanModel

    types = {"/hrc/status": AvoidanceStatus, "/hrc/human_model": HumanModel,
             "/hrc/joint_command": JointState, "/joint_states": JointState,
             CLOUD_TOPIC: PointCloud2}  # fmt: skip
    rows: dict[str, list[tuple[float, Any]]] = {t: [] for t in types}
    for m in read_bag(bag):
        if m.topic in types:
            rows[m.topic].append((m.t_ns * 1e-9, deserialize_message(m.data, types[m.topic])))
    return rows


def _pct(a: Sequence[float] | np.ndarray, q: float) -> float:
    a = np.asarray(a, float)
    a = a[np.isfinite(a)]
    return float(np.percentile(a, q)) if a.size else float("nan")


def command_timing(
    command_t: Sequence[float] | np.ndarray, servo_t: Sequence[float] | np.ndarray, period: float
) -> dict[str, float]:
    """Regularity of a command stream as a fixed-rate servo sees it (times in s).

    Args:
        command_t: publish times of the commands (e.g. their stamps).
        servo_t: the servo's sampling times (e.g. the stamps of its joint states).
        period: nominal command period T.

    Returns:
        Interval p1/p50/p99 (s) and the p99 of ``|interval/T − 1|``; the number of servo
        periods (between consecutive ``servo_t`` inside the command span) with no new command
        (a repeated set-point) and with two or more (a skipped set-point).
    """
    c = np.sort(np.asarray(command_t, float))
    s = np.sort(np.asarray(servo_t, float))
    dt = np.diff(c)
    s = s[(s >= c[0]) & (s <= c[-1])] if c.size else s[:0]
    per = np.histogram(c, bins=s)[0] if s.size > 1 else np.zeros(0, int)
    return {
        "interval_p1_s": _pct(dt, 1),
        "interval_p50_s": _pct(dt, 50),
        "interval_p99_s": _pct(dt, 99),
        "interval_dev_p99": _pct(np.abs(dt / period - 1.0), 99),
        "servo_periods": float(per.size),
        "servo_periods_without_command": float(np.sum(per == 0)),
        "servo_periods_with_2_commands": float(np.sum(per >= 2)),
    }


class Separation(NamedTuple):
    """Smallest arm ↔ human-model surface distance over a run (m, s); NaN/-1 when undefined."""

    distance: float
    capsule: int
    capsule_name: str
    time: float
    samples: int


def _stamp_or(stamp: Any, fallback: float) -> float:
    t = _sec(stamp)
    return t if t > 0 else fallback


def robot_separation(rows: dict[str, Any], robot: str = "elfin5") -> Separation:
    """Min signed distance of the recorded arm to the recorded human model (4.16–4.19, 4.34).

    For every ``/joint_states`` sample, the newest ``/hrc/human_model`` *received* before it is
    taken, its spheres predicted to the joint-state stamp (``c + v·dt``, the message's own
    convention) and the robot capsules at that ``q`` compared with the spheres and planes.
    Stamps of 0 fall back to the receive time. Joint states before the first model are skipped.
    """
    from hrc_kinematics.obstacles import HumanModel, Plane
    from hrc_kinematics.separation import capsule_separations

    from hrc_kinematics import load_robot

    rob = load_robot(robot)
    names = list(rob.joint_names)
    models = sorted(rows["/hrc/human_model"], key=lambda r: r[0])
    model_rx = np.array([t for t, _ in models])
    cache: dict[int, HumanModel] = {}
    best = Separation(float("nan"), -1, "", float("nan"), 0)
    n = 0
    for t_rx, js in rows["/joint_states"]:
        k = int(np.searchsorted(model_rx, t_rx, side="left")) - 1
        if k < 0:
            continue
        if k not in cache:
            t_m, m = models[k]
            sph = m.spheres
            c = np.array([[s.center.x, s.center.y, s.center.z] for s in sph], float).reshape(-1, 3)
            v = np.array([[s.velocity.x, s.velocity.y, s.velocity.z] for s in sph], float)
            r = np.array([s.radius for s in sph], float)
            planes = [Plane(np.asarray(p.coef[:3], float), float(p.coef[3])) for p in m.planes]
            cache = {k: HumanModel(centers=c, radii=r, velocities=v.reshape(-1, 3),
                                   planes=tuple(planes), stamp=_stamp_or(m.header.stamp, t_m))}  # fmt: skip
        human = cache[k]
        if human.is_empty:
            continue
        pos = dict(zip(js.name, js.position, strict=True))
        try:
            q = [pos[j] for j in names]
        except KeyError as e:
            raise ValueError(f"/joint_states lacks joint {e} of {robot}") from None
        t_js = _stamp_or(js.header.stamp, t_rx)
        per_cap = capsule_separations(rob.state(q), human, t_js).min(axis=1)
        n += 1
        i = int(np.argmin(per_cap))
        if not per_cap[i] >= best.distance:  # also replaces the initial NaN
            best = Separation(float(per_cap[i]), i, rob.capsules[i].name, t_js, 0)
    return best._replace(samples=n)


def first_uses(status: Sequence[tuple[float, Any]]) -> dict[float, Any]:
    """Model stamp (s) → the first ``/hrc/status`` of the control step that used that model."""
    first: dict[float, Any] = {}
    for _, s in status:
        ms = _sec(s.model_stamp)
        if ms > 0 and ms not in first:
            first[ms] = s
    return first


def summarize_run(
    rows: dict[str, Any], period: float = 1 / 30, robot: str = "elfin5"
) -> dict[str, float]:
    """Goal reached, min separation, rates, command timing and latency components (s).

    ``min_separation_m`` is :func:`robot_separation` (``min_separation_capsule`` its capsule
    index, −1 if undefined); ``controller_min_distance_m`` the controller's own minimum.
    """
    st = rows["/hrc/status"]
    cmd_rx = {(_sec(c.header.stamp)): t for t, c in rows["/hrc/joint_command"]}
    models = {_sec(m.header.stamp): dict(zip(m.timing_names, m.timing_values, strict=True))
              for _, m in rows["/hrc/human_model"]}  # fmt: skip
    first = first_uses(st)
    comp: dict[str, list[float]] = {k: [] for k in (
        "transport", "perception", "model_transport", "tick_wait", "camera_to_command")}  # fmt: skip
    for ms, s in first.items():
        tm = models.get(ms)
        if tm is not None and "transport" in tm:
            comp["transport"].append(tm["transport"])
            comp["perception"].append(tm["node_total"])
            comp["model_transport"].append(s.model_latency - tm["transport"] - tm["node_total"])
        comp["tick_wait"].append(s.model_age - s.model_latency)
        rx = cmd_rx.get(_sec(s.header.stamp))
        if rx is not None:
            comp["camera_to_command"].append(rx - ms)
    # The command stream's timing from the stamps (the loop stamps a command with its step time
    # and publishes it ~1 ms later; the sim stamps a joint state with its servo tick): the
    # recorder's receive times carry its own callback latency (it shares the control process's
    # executor: 11 ms median, 21 ms p99 after the stamp in `hrc demo`, 2026-12-17), which made
    # a regular stream (stamp intervals p2.5–p97.5 30–36.5 ms) look like 26–41 ms.
    cmd_t = np.array(sorted(_stamp_or(c.header.stamp, t) for t, c in rows["/hrc/joint_command"]))
    dt = np.diff(cmd_t)
    rec_delay = [t - _stamp_or(c.header.stamp, t) for t, c in rows["/hrc/joint_command"]]
    dist = np.array([s.min_distance for _, s in st])
    ages = np.array([s.model_age for _, s in st])
    go = next((i for i, (_, s) in enumerate(st) if s.mode not in ("stopping", "stopped")), len(st))
    running = [s for _, s in st[go:]]
    solve = np.array([s.solve_time for _, s in st if s.mode not in ("stopping", "stopped")])
    model_t = np.array([t for t, _ in rows["/hrc/human_model"]])
    sep = robot_separation(rows, robot)
    out: dict[str, float] = {
        "goal_reached": float(any(s.goal_reached for _, s in st)),
        "min_separation_m": sep.distance,
        "min_separation_capsule": float(sep.capsule),
        "separation_samples": float(sep.samples),
        "controller_min_distance_m": float(np.min(dist[np.isfinite(dist)]))
        if np.isfinite(dist).any() else float("nan"),
        "command_rate_hz": float(1.0 / np.median(dt)) if dt.size else 0.0,
        "command_mean_rate_hz": float(dt.size / (cmd_t[-1] - cmd_t[0])) if dt.size else 0.0,
        "command_period_p99_s": _pct(dt, 99),
        "model_rate_hz": float((model_t.size - 1) / (model_t[-1] - model_t[0]))
        if model_t.size > 1 else 0.0,
        "model_age_median_s": _pct(ages, 50),
        "model_age_p99_s": _pct(ages, 99),
        # Braking steps after the first fresh model (before it the arm waits, stopped).
        "stale_model_stops": float(sum(s.mode in ("stopping", "stopped") for s in running)),
        "commands": float(cmd_t.size),
        "solve_time_median_s": _pct(solve, 50),
        "solve_time_p99_s": _pct(solve, 99),
    }  # fmt: skip
    # First start (issue 12): the first human model's receipt after the first camera frame's stamp
    # (the replay restamps frames with their publish time); NaN without a recorded cloud.
    clouds, models_rx = rows.get(CLOUD_TOPIC, []), rows["/hrc/human_model"]
    out["first_model_after_first_frame_s"] = (
        min(t for t, _ in models_rx) - min(_stamp_or(c.header.stamp, t) for t, c in clouds)
        if clouds and models_rx else float("nan"))  # fmt: skip
    servo = np.array([_stamp_or(js.header.stamp, t) for t, js in rows["/joint_states"]])
    out["command_recorder_delay_median_s"] = _pct(rec_delay, 50)
    out["command_recorder_delay_p99_s"] = _pct(rec_delay, 99)
    if dt.size:
        out.update({f"command_{k}": v for k, v in command_timing(cmd_t, servo, period).items()})
    for k, v in comp.items():
        out[f"{k}_median_s"] = _pct(v, 50)
        out[f"{k}_p99_s"] = _pct(v, 99)
    return out


def plot_run(rows: dict[str, Any], out_dir: str | Path, robot: str = "elfin5") -> list[Path]:
    """Write distance-vs-time and joints-vs-limits PNGs (matplotlib Agg) into ``out_dir``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hrc_kinematics import load_robot

    out_dir = Path(out_dir)
    st = rows["/hrc/status"]
    t0 = st[0][0] if st else 0.0
    t = np.array([x for x, _ in st]) - t0
    d = np.array([s.min_distance for _, s in st])
    age = np.array([s.model_age for _, s in st])
    stop = np.array([s.mode in ("stopping", "stopped") for _, s in st])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    a1.plot(t, d, lw=1.2, label="min separation arm ↔ human model")
    a1.axhline(0.0, color="r", lw=0.8, ls="--", label="contact")
    if stop.any():
        a1.fill_between(t, 0, 1, where=stop, color="orange", alpha=0.25,
                        transform=a1.get_xaxis_transform(), label="stopping / stopped")  # fmt: skip
    a1.set_ylabel("distance (m)")
    a1.legend(loc="upper right", fontsize=8)
    a1.set_title("Separation and model age per control step")
    a2.plot(t, np.where(np.isfinite(age), age, np.nan) * 1e3, lw=1.0, label="model age")
    a2.set_ylabel("model age (ms)")
    a2.set_xlabel("time (s)")
    a2.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    p1 = out_dir / "distance.png"
    fig.savefig(p1, dpi=110)
    plt.close(fig)

    rob = load_robot(robot)
    js = rows["/joint_states"]
    tj = np.array([x for x, _ in js]) - t0
    names = list(rob.joint_names)
    q = np.array([[dict(zip(m.name, m.position, strict=True))[n] for n in names] for _, m in js])
    cmd = rows["/hrc/joint_command"]
    tc = np.array([x for x, _ in cmd]) - t0
    qc = np.array([list(m.position) for _, m in cmd])
    fig, axs = plt.subplots(3, 2, figsize=(9, 7), sharex=True)
    for k, ax in enumerate(axs.flat):
        if q.size:
            ax.plot(tj, q[:, k], lw=1.2, label="joint state")
        if qc.size:
            ax.plot(tc, qc[:, k], lw=0.8, ls=":", label="command")
        for lim in (rob.limits.lower[k], rob.limits.upper[k]):
            ax.axhline(lim, color="r", lw=0.8, ls="--")
        ax.set_title(f"{names[k]} (limits ±{rob.limits.upper[k]:.2f} rad)", fontsize=9)
        ax.set_ylabel("rad")
    axs.flat[0].legend(fontsize=7)
    for ax in axs[-1]:
        ax.set_xlabel("time (s)")
    fig.tight_layout()
    p2 = out_dir / "joints.png"
    fig.savefig(p2, dpi=110)
    plt.close(fig)
    return [p1, p2]


def report_html(summary: dict[str, float], plots: Sequence[Path], out_dir: str | Path,
                title: str, verdict: str) -> Path:  # fmt: skip
    """``report.html`` in ``out_dir``: the verdict, the summary table and the plots (relative)."""
    import html

    out_dir = Path(out_dir)
    rows = "\n".join(f"<tr><td>{html.escape(k)}</td><td>{v:.4g}</td></tr>"
                     for k, v in summary.items())  # fmt: skip
    imgs = "\n".join(f'<figure><img src="{html.escape(Path(p).name)}" alt="{html.escape(Path(p).stem)}">'
                     f"<figcaption>{html.escape(Path(p).stem)}</figcaption></figure>"
                     for p in plots)  # fmt: skip
    text = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;margin:1.5em}} table{{border-collapse:collapse}}
td{{border:1px solid #bbb;padding:2px 8px}} img{{max-width:100%}}</style></head>
<body><h1>{html.escape(title)}</h1>
<p id="verdict"><b>{html.escape(verdict)}</b></p>
<h2>Plots</h2>
{imgs}
<h2>Summary (s, m, Hz)</h2>
<table id="summary">
{rows}
</table>
</body></html>
"""
    path = out_dir / "report.html"
    path.write_text(text)
    return path
