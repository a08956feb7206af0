"""``hrc record OUT TOPIC...``: record topics of the running graph to a zstd MCAP bag."""

from __future__ import annotations

import argparse
import json


def _run(args: argparse.Namespace) -> int:
    from hrc_bringup.ros_env import apply_ros_env

    apply_ros_env(args.domain_id, localhost=not args.network)
    from hrc_sim.ros import recorder

    return recorder.main(
        ["--ros-args", "-p", f"output:={args.output}", "-p", f"topics:={json.dumps(args.topics)}"]
    )


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``hrc record``."""
    p = sub.add_parser("record", help="record topics to an MCAP bag until Ctrl-C")
    p.add_argument("output", help="bag directory to create")
    p.add_argument("topics", nargs="+", help="topics to record")
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: env)")
    p.add_argument("--network", action="store_true", help="discover beyond localhost")
    p.set_defaults(func=_run)
