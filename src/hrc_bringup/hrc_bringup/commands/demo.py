"""``hrc demo`` (``make demo``): bag → perception → avoidance → simulated Elfin, recorded and summarized."""

from __future__ import annotations

import argparse
import os
import sys
import time
from importlib import resources
from pathlib import Path

import yaml

from hrc_bringup.share import data_path

# Installed with hrc_bringup (share/hrc_bringup/bags); the checkout's bags/ for an editable install.
DEFAULT_BAG = data_path("hrc_bringup", "bags/synthetic_reach", checkout="bags/synthetic_reach")


# The node's default, ``tracked``. Until 2026-12-17 the demo ran with ``off``: the bag's person
# kept their forearms ~0.1 m from the arm's path between reaches, inside the shield's standoff
# from a standing person (margin + 0.15 m/s over the ~0.7 s braking horizon), and the arm never
# got past; without the shield CLIKFR alone kept −60…+24 mm in the graph tests. The shipped bag
# now has the person step back 0.35 m between reaches (bags/README.md); ``SHIELD=off`` still
# runs the controller alone.
DEMO_SHIELD = "tracked"


def _graph(bag: Path, controller: str, out: Path, mode: str, shield: str = "tracked") -> list:
    from hrc_bringup.launcher import NodeSpec, load_graph
    from hrc_bringup.run_report import CLOUD_EVERY, CLOUD_TOPIC, RUN_TOPICS, VIEW_TOPICS

    cfg_dir = Path(str(resources.files("hrc_bringup") / "config"))
    text = (Path(str(resources.files("hrc_bringup") / "graphs" / "demo.yaml"))).read_text()
    text = text.replace("BAG", str(bag)).replace("CONFIG_DIR", str(cfg_dir))
    data = yaml.safe_load(text)
    for n in data["nodes"]:
        if n["name"] == "avoidance_node":
            n["params"]["controller"] = controller
            n["params"]["shield"] = shield
    specs, _ = load_graph(data, "demo.yaml")
    rec = NodeSpec("bag_record", "hrc_sim.ros.recorder",
                   {"output": str(out), "topics": [*RUN_TOPICS, *VIEW_TOPICS, CLOUD_TOPIC],
                    "decimate": [f"{CLOUD_TOPIC}:{CLOUD_EVERY}"]}, on_exit="ignore",
                   group="control")  # fmt: skip
    return [rec, *specs]


def _run(args: argparse.Namespace) -> int:
    from hrc_bringup.launcher import run_graph
    from hrc_bringup.run_report import load_run, plot_run, report_html, summarize_run
    from hrc_kinematics import load_robot

    controller = args.controller or os.environ.get("CONTROLLER", "clikfr")
    shield = args.shield or os.environ.get("SHIELD", DEMO_SHIELD)
    if shield not in ("off", "tracked", "worst_case"):
        print(f"[demo] shield must be off, tracked or worst_case, got {shield!r}", file=sys.stderr)
        return 2
    bag = Path(args.bag).expanduser().resolve()
    if not bag.exists():
        print(f"[demo] bag not found: {bag} (pass --bag PATH; the default is {DEFAULT_BAG})")
        return 2
    out = Path(args.out) / time.strftime(f"demo-{controller}-%Y%m%d-%H%M%S")
    out.parent.mkdir(parents=True, exist_ok=True)
    print(
        f"[demo] {controller}, shield {shield}: {bag} → perception → avoidance → sim, recording to {out}"
    )
    t0 = time.monotonic()
    code = run_graph(_graph(bag, controller, out.resolve(), args.mode, shield),
                     timeout_s=args.seconds, mode=args.mode)  # fmt: skip
    if code != 0:
        print("[demo] a node died: see the log above")
        return code
    rows = load_run(out)
    s = summarize_run(rows)
    plots = plot_run(rows, out)
    print(f"[demo] run took {time.monotonic() - t0:.1f} s; summary (s, m, Hz):")
    for k, v in s.items():
        print(f"[demo]   {k:<28} {v:.4g}")
    print(f"[demo] recorded {out}; plots {', '.join(str(p) for p in plots)}")
    cap = int(s["min_separation_capsule"])
    where = load_robot("elfin5").capsules[cap].name if cap >= 0 else "none"
    print(f"[demo] min separation (recorded arm ↔ recorded human model) "
          f"{s['min_separation_m']:.3f} m on capsule {where}; the controller's own minimum "
          f"{s['controller_min_distance_m']:.3f} m")  # fmt: skip
    print(f"[demo] first human model {s['first_model_after_first_frame_s']:.2f} s after the "
          "first camera frame (goal: within 1 s)")  # fmt: skip
    if controller != "none":
        print(
            "[demo] compare: SHIELD=off (the controller alone), "
            "CONTROLLER=none SHIELD=off (neither)"
        )
    rate_ok = abs(s["command_rate_hz"] - 30.0) <= 3.0
    ok = s["goal_reached"] == 1.0 and s["min_separation_m"] >= 0 and rate_ok
    verdict = (f"{'PASS' if ok else 'FAIL'}: goal reached {bool(s['goal_reached'])}, "
               f"min separation {s['min_separation_m']:.3f} m >= 0, "
               f"commands {s['command_rate_hz']:.1f} Hz (30 ± 3)")  # fmt: skip
    page = report_html(s, plots, out, f"hrc demo: {controller}, shield {shield}", verdict)
    print(f"[demo] report {page}")
    print(f"[demo] {verdict}")
    return 0 if ok else 1


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``hrc demo``."""
    p = sub.add_parser("demo", help="run the replay → perception → avoidance → sim demo")
    p.add_argument("--bag", default=str(DEFAULT_BAG), help="camera bag to replay (looped)")
    p.add_argument("--controller", default=None,
                   help="clikfr (default), nmpc or none (no avoidance); env CONTROLLER")  # fmt: skip
    p.add_argument("--shield", default=None, choices=("off", "tracked", "worst_case"),
                   help="safety shield of the avoidance node (default tracked: see DEMO_SHIELD; env SHIELD)")  # fmt: skip
    p.add_argument(
        "--seconds",
        type=float,
        default=20.0,
        help="longest run time (s); the run ends 1 s after the goal is reached",
    )
    p.add_argument("--mode", choices=("grouped", "single", "process"), default=None,
                   help="launch mode (default: the launcher's default)")  # fmt: skip
    p.add_argument("--out", default="out", help="folder for the recorded run")
    p.set_defaults(func=_run)
