"""``hrc bags make``: regenerate the shipped bags in bags/ (synthetic reach, real five_people)."""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

GROUP = "bags"

FIVE_PEOPLE_PCD = Path("test/data/rgbd/pcl_five_people.pcd")


def _make_scenario(args: argparse.Namespace) -> int:
    from hrc_sim.errors import SimError
    from hrc_sim.ros.make_bags import make_scenario_bag, scenario_task
    from hrc_sim.scenarios import load_scenario

    try:
        scn = load_scenario(args.scenario)
        task = scenario_task(scn)
    except SimError as exc:
        print(f"hrc bags make: {exc}")
        return 2
    out = Path(args.out) / scn.name
    if out.exists():
        if not args.force:
            print(f"{out} exists (use --force to replace it)")
            return 1
        shutil.rmtree(out)
    counts = make_scenario_bag(out, scn)
    print(f"wrote {out}: {counts}; replay it with avoidance poses={task['poses']} "
          f"duration={task['duration']} and sim q0={task['q0']}")  # fmt: skip
    return 0


def _make(args: argparse.Namespace) -> int:
    from hrc_sim.ros.make_bags import make_five_people_bag, make_synthetic_bag

    if args.scenario:
        return _make_scenario(args)

    jobs = {
        "synthetic_reach": lambda out: make_synthetic_bag(
            out, duration_s=args.duration, step_back_m=args.step_back, rest_s=args.rest
        ),
        "five_people": lambda out: make_five_people_bag(out, args.pcd),
    }
    for name in args.only or list(jobs):
        out = Path(args.out) / name
        if out.exists():
            if not args.force:
                print(f"{out} exists (use --force to replace it)")
                return 1
            shutil.rmtree(out)
        if name == "five_people" and not Path(args.pcd).is_file():
            print(f"error: {args.pcd} not found (the PCL five_people capture; see bags/README.md)")
            return 1
        counts = jobs[name](out)
        size = sum(f.stat().st_size for f in out.iterdir()) / 1e6
        print(f"wrote {out}: {counts}, {size:.1f} MB")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``hrc bags make``."""
    p = sub.add_parser("make", help="regenerate bags/synthetic_reach and bags/five_people (MCAP)")
    p.add_argument("--out", default="bags", help="output folder (default bags/)")
    p.add_argument("--only", nargs="+", choices=("synthetic_reach", "five_people"), default=None)
    p.add_argument(
        "--duration",
        type=float,
        default=1.6,
        help="seconds of the synthetic reach before it plays back (30 Hz)",
    )
    p.add_argument("--step-back", type=float, default=0.35,
                   help="synthetic: after the reach the person steps back this far (m, 0.5 m/s)")  # fmt: skip
    p.add_argument("--rest", type=float, default=3.5,
                   help="synthetic: and stands there this long (s) before stepping in again")  # fmt: skip
    p.add_argument("--pcd", default=str(FIVE_PEOPLE_PCD), help="five_people PCD file")
    p.add_argument("--force", action="store_true", help="replace existing bags")
    p.add_argument("--scenario", metavar="FILE",
                   help="render this scenario (e.g. a generated crossing) into OUT/<name> "
                        "instead (its spheres embodied, hrc_sim.perceived)")  # fmt: skip
    p.set_defaults(func=_make)
