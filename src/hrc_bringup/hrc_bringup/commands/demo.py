"""``hrc demo`` (``make demo``): bag → perception → avoidance → simulated Elfin, recorded and summarized."""

from __future__ import annotations

import argparse
import os
import time
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

TOPICS = ["/hrc/status", "/hrc/joint_command", "/joint_states", "/hrc/human_model"]


def _graph(bag: Path, controller: str, out: Path) -> list:
    from hrc_bringup.launcher import NodeSpec, load_graph

    cfg_dir = Path(str(resources.files("hrc_bringup") / "config"))
    text = (Path(str(resources.files("hrc_bringup") / "graphs" / "demo.yaml"))).read_text()
    text = text.replace("BAG", str(bag)).replace("CONFIG_DIR", str(cfg_dir))
    data = yaml.safe_load(text)
    for n in data["nodes"]:
        if n["name"] == "avoidance_node":
            n["params"]["controller"] = controller
    specs, _ = load_graph(data, "demo.yaml")
    rec = NodeSpec("bag_record", "hrc_sim.ros.recorder",
                   {"output": str(out), "topics": TOPICS}, on_exit="ignore")  # fmt: skip
    return [rec, *specs]


def summarize(bag: Path) -> dict[str, float]:
    """Goal reached, min separation, command rate and model age from a recorded run."""
    from hrc_sim.ros.bags import read_bag
    from rclpy.serialization import deserialize_message

    from hrc_interfaces.msg import AvoidanceStatus

    st = [(m.t_ns * 1e-9, deserialize_message(m.data, AvoidanceStatus))
          for m in read_bag(bag, ["/hrc/status"])]  # fmt: skip
    cmd_t = np.array([m.t_ns * 1e-9 for m in read_bag(bag, ["/hrc/joint_command"])])
    dist = np.array([s.min_distance for _, s in st if np.isfinite(s.min_distance)])
    ages = np.array([s.model_age for _, s in st if np.isfinite(s.model_age)])
    dt = np.diff(cmd_t)
    return {
        "goal_reached": float(any(s.goal_reached for _, s in st)),
        "min_separation_m": float(dist.min()) if dist.size else float("nan"),
        "command_rate_hz": float(1.0 / np.median(dt)) if dt.size else 0.0,
        "command_period_p99_s": float(np.percentile(dt, 99)) if dt.size else float("nan"),
        "model_age_median_s": float(np.median(ages)) if ages.size else float("nan"),
        "model_age_p99_s": float(np.percentile(ages, 99)) if ages.size else float("nan"),
        "stopping_ticks": float(sum(s.mode in ("stopping", "stopped") for _, s in st)),
        "commands": float(cmd_t.size),
    }


def _run(args: argparse.Namespace) -> int:
    from hrc_bringup.launcher import run_graph

    controller = args.controller or os.environ.get("CONTROLLER", "clikfr")
    out = Path(args.out) / time.strftime(f"demo-{controller}-%Y%m%d-%H%M%S")
    out.parent.mkdir(parents=True, exist_ok=True)
    print(f"[demo] {controller}: {args.bag} → perception → avoidance → sim, recording to {out}")
    code = run_graph(
        _graph(Path(args.bag).resolve(), controller, out.resolve()), timeout_s=args.seconds
    )
    if code != 0:
        print("[demo] a node died: see the log above")
        return code
    s = summarize(out)
    for k, v in s.items():
        print(f"[demo] {k:<22} {v:.4g}")
    return 0 if s["goal_reached"] and s["min_separation_m"] >= 0 else 1


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``hrc demo``."""
    p = sub.add_parser("demo", help="run the replay → perception → avoidance → sim demo")
    p.add_argument("--bag", default="bags/synthetic_reach", help="camera bag to replay (looped)")
    p.add_argument("--controller", default=None, help="clikfr (default) or nmpc; env CONTROLLER")
    p.add_argument("--seconds", type=float, default=12.0, help="run time (s)")
    p.add_argument("--out", default="out", help="folder for the recorded run")
    p.set_defaults(func=_run)
