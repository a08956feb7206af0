"""``hrc launch CONFIG``: start a node graph from YAML (one process, or one per node; SHM Fast DDS)."""

from __future__ import annotations

import argparse
import sys


def _run(args: argparse.Namespace) -> int:
    from hrc_bringup.launcher import GraphConfigError, load_graph, run_graph

    try:
        specs, dom = load_graph(args.config)
    except GraphConfigError as exc:
        print(f"hrc launch: {exc}", file=sys.stderr)
        return 2
    return run_graph(specs, domain_id=args.domain_id if args.domain_id is not None else dom,
                     timeout_s=args.timeout, mode=args.mode)  # fmt: skip


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``hrc launch``."""
    p = sub.add_parser("launch", help="start a node graph from a YAML config")
    p.add_argument("config", help="graph YAML (nodes: module, params, remap, on_exit)")
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID")
    p.add_argument("--timeout", type=float, default=None, help="stop after this many seconds")
    p.add_argument("--mode", choices=("grouped", "single", "process"), default=None,
                   help="grouped (default: one process per group), single (one), process (one per node)")  # fmt: skip
    p.set_defaults(func=_run)
