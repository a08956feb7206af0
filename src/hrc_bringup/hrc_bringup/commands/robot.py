"""``hrc robot list`` and ``hrc robot show NAME``: the shipped robot models at a glance."""

from __future__ import annotations

import argparse
import sys

import numpy as np

GROUP = "robot"


def _list(args: argparse.Namespace) -> int:
    from hrc_kinematics import load_robot, shipped_models

    for name in shipped_models():
        r = load_robot(name)
        print(f"{name:<16} {r.n} joints, {len(r.capsules)} capsules, base {r.base_frame}")
    return 0


def _show(args: argparse.Namespace) -> int:
    from hrc_kinematics.transforms import matrix_to_rpy

    from hrc_kinematics import KinematicsError, load_robot

    try:
        r = load_robot(args.name)
    except KinematicsError as exc:
        print(f"hrc robot show: {exc}", file=sys.stderr)
        return 2
    st = r.state(np.zeros(r.n))
    lim = r.limits
    print(f"{r.name}: {r.n} joints, base frame {r.base_frame}, tool frame {r.tool_frame}")
    print(f"source: {r.model.source}  (convention: {r.model.convention})")
    print(f"{'joint':<14} {'lower°':>8} {'upper°':>8} {'vel°/s':>8} {'acc°/s²':>8}")
    for i, jn in enumerate(r.joint_names):
        vals = np.rad2deg([lim.lower[i], lim.upper[i], lim.velocity[i], lim.acceleration[i]])
        print(f"{jn:<14} " + " ".join(f"{v:8.2f}" for v in vals))
    print("capsules (frames a→b, rigid on frame, radius):")
    for c, seg in zip(r.capsules, st.capsule_segments, strict=True):
        print(
            f"  {c.name:<12} {c.frame_a}→{c.frame_b} ({r.frame_names[c.frame_a]}→{r.frame_names[c.frame_b]}), "
            f"link {c.link}, r = {c.radius * 1e3:.1f} mm, at q=0: {np.round(seg[0], 4)} → {np.round(seg[1], 4)}"
        )
    t = st.tool
    rpy = matrix_to_rpy(t[:3, :3])
    print(f"tool (flange→tool) xyz {np.round(r.tool[:3, 3], 4)}")
    print(f"tool pose at q=0: xyz {np.round(t[:3, 3], 4)} m, rpy {np.round(rpy, 4)} rad")
    ik = (
        "analytic (spherical wrist)"
        if r.has_analytic_ik
        else f"numeric DLS on rows {r.task_space}"
    )
    print(f"inverse kinematics: {ik}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hrc robot list`` and ``hrc robot show NAME``."""
    p = subparsers.add_parser("list", help="shipped robot models")
    p.set_defaults(func=_list)
    p = subparsers.add_parser("show", help="joints, limits, capsules and tool pose at q = 0")
    p.add_argument("name", help="shipped model name or a .yaml/.urdf path")
    p.set_defaults(func=_show)
