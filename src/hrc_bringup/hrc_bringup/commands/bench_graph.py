"""``hrc bench graph [--json FILE]``: camera → command latency, drops and CPU per launch mode."""

from __future__ import annotations

import argparse
import os
import random
import tempfile
from pathlib import Path

GROUP = "bench"


def _run(args: argparse.Namespace) -> int:
    from hrc_bringup.bench import write_report
    from hrc_bringup.graph_bench import (
        CONFIG_DIR,
        GraphCase,
        bag_read_rows,
        make_full_res_bag,
        run_case,
    )

    dom = (
        args.domain_id
        if args.domain_id is not None
        else random.Random(os.getpid()).randrange(1, 100)
    )
    rows, meta = [], {}
    with tempfile.TemporaryDirectory(prefix="hrc-bench-bags-") as tmp:
        full = {"640x480_zstd": Path(tmp) / "full_zstd", "640x480_none": Path(tmp) / "full_none"}
        for name, path in full.items():
            meta[f"bag_{name}"] = make_full_res_bag(path, compress=name.endswith("zstd"))
        rows += bag_read_rows({"160x120_zstd": Path(args.bag), **full})
        small = CONFIG_DIR / "perception_synthetic.yaml"
        big = CONFIG_DIR / "perception_synthetic_640.yaml"
        cases = []  # cloud-major, so the modes of one cloud size run close together
        for size, bag, cfg in (("160x120", Path(args.bag).resolve(), small),
                               ("640x480", full["640x480_none"], big)):  # fmt: skip
            if size in args.sizes:
                cases += [GraphCase(f"{mode}_{size}", mode, bag, cfg) for mode in args.modes]
        if "process" in args.modes and not args.quick:
            cases.append(GraphCase("process_640x480_no_shm_profile", "process",
                                   full["640x480_none"], big, dds_profile=False))  # fmt: skip
        if "single" in args.modes and not args.quick:
            cases.append(GraphCase("single_160x120_single_threaded", "single",
                                   Path(args.bag).resolve(), small, executor="single"))  # fmt: skip
        for c in cases:
            print(f"[bench graph] {c.name} ({args.seconds:.0f} s)")
            row = run_case(c, seconds=args.seconds, warmup_s=args.warmup, domain_id=dom,
                           log=lambda *_: None, keep=args.keep)  # fmt: skip
            rows.append(row)
            cpu = ", ".join(f"{k} {v:.0f}%" for k, v in row["cpu_percent"].items())
            print(f"  latency p50 {row['median_s'] * 1e3:.1f} ms  p99 {row['p99_s'] * 1e3:.1f} ms"
                  f"  drops {row['dropped_frames']} of {row['frames_used'] + row['dropped_frames']}"
                  f"  commands {row['command_rate_hz']:.1f} Hz  CPU {cpu}")  # fmt: skip
            print(f"  perception callback p50 {row['perception_median_s'] * 1e3:.1f} ms"
                  f" (pipeline {row['pipeline_median_s'] * 1e3:.1f} ms)"
                  f"  transport p50 {row['transport_median_s'] * 1e3:.1f} ms"
                  f"  tick wait p50 {row['tick_wait_median_s'] * 1e3:.1f} ms")  # fmt: skip
            print(f"  command interval p1 {row['command_interval_p1_s'] * 1e3:.1f} ms"
                  f"  p99 {row['command_interval_p99_s'] * 1e3:.1f} ms"
                  f"  servo periods without / with 2 commands "
                  f"{row['command_servo_periods_without_command']:.0f} / "
                  f"{row['command_servo_periods_with_2_commands']:.0f}"
                  f" of {row['command_servo_periods']:.0f}")  # fmt: skip
    write_report(rows, args.json, goal={"p99_s": 0.040, "dropped_frames": 0}, **meta)
    if args.json:
        print(f"wrote {args.json}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``hrc bench graph``."""
    p = sub.add_parser("graph", help="node graph: camera→command latency, drops, CPU per node")
    p.add_argument("--json", default=None, help="write the report here")
    p.add_argument("--bag", default="bags/synthetic_reach", help="decimated camera bag")
    p.add_argument("--modes", nargs="+", choices=("grouped", "single", "process"),
                   default=["grouped", "single", "process"])  # fmt: skip
    p.add_argument("--sizes", nargs="+", choices=("160x120", "640x480"),
                   default=["160x120", "640x480"], help="cloud sizes")  # fmt: skip
    p.add_argument("--seconds", type=float, default=16.0, help="run time per case (s)")
    p.add_argument("--warmup", type=float, default=6.0, help="not measured at the start (s)")
    p.add_argument("--quick", action="store_true", help="only the four mode × cloud cases")
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID")
    p.add_argument(
        "--keep",
        type=Path,
        default=None,
        help="keep each case's recorded run in this directory (DIR/<case>)",
    )
    p.set_defaults(func=_run)
