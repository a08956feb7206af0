"""``hrc replay BAG``: play a ROS 2 bag (MCAP or sqlite3) into the graph at its recorded rate."""

from __future__ import annotations

import argparse
import json


def _run(args: argparse.Namespace) -> int:
    from hrc_bringup.ros_env import apply_ros_env

    apply_ros_env(args.domain_id, localhost=not args.network)
    from hrc_sim.ros import bag_replay

    ros_args = ["--ros-args", "-p", f"bag:={args.bag}", "-p", f"rate:={args.rate}",
                "-p", f"loop:={str(args.loop).lower()}",
                "-p", f"restamp:={str(not args.keep_stamps).lower()}"]  # fmt: skip
    if args.topics:
        ros_args += ["-p", f"topics:={json.dumps(args.topics)}"]
    return bag_replay.main(ros_args)


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``hrc replay``."""
    p = sub.add_parser("replay", help="play a bag (MCAP/sqlite3) at its recorded rate")
    p.add_argument("bag", help="bag directory (or its .mcap/.db3 file)")
    p.add_argument("--topics", nargs="+", default=[], help="topics to play (default: all)")
    p.add_argument("--rate", type=float, default=1.0, help="speed factor (default 1)")
    p.add_argument("--loop", action="store_true", help="start again at the end")
    p.add_argument("--keep-stamps", action="store_true", help="publish the recorded stamps")
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: env)")
    p.add_argument("--network", action="store_true", help="discover beyond localhost")
    p.set_defaults(func=_run)
