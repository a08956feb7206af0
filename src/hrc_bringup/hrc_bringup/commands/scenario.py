"""``hrc scenario list``, ``run NAME`` (one offline closed-loop run), ``generate crossings``, ``escape``.

``generate crossings`` writes random crossing scenario files (:mod:`hrc_sim.crossings`);
``escape FILE…`` searches each for a trajectory within the arm's limits that keeps clear of
every obstacle with their future known (:mod:`hrc_sim.escape`): is a collision there physics
or the controller's?
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

GROUP = "scenario"


def _list(args: argparse.Namespace) -> int:
    from hrc_sim.scenarios import list_scenarios, load_scenario

    for name in list_scenarios():
        print(f"{name:34s} {load_scenario(name).description}")
    return 0


def _run(args: argparse.Namespace) -> int:
    from hrc_avoidance.errors import AvoidanceError
    from hrc_sim.errors import SimError
    from hrc_sim.runner import run_scenario
    from hrc_sim.scenarios import load_scenario

    from hrc_kinematics import KinematicsError

    try:
        scn = load_scenario(args.file or args.name)
        scn = scn.with_overrides(
            speed_mm_s=args.speed, delay_samples=args.delay, max_time_s=args.max_time
        )
        if args.perception:
            from hrc_avoidance.shield import ShieldParams
            from hrc_sim.perceived import NEW_TRACK_S, CameraFamily, CellCameras, run_perceived

            sp = ShieldParams(mode=args.shield, new_track_s=NEW_TRACK_S)
            fam = CameraFamily() if args.single_camera else CellCameras()
            pr = run_perceived(scn, args.controller, shield=sp, camera_family=fam,
                               trace=bool(args.trace))  # fmt: skip
            run = pr.result
            print(f"perception: {pr.frames} frames ({pr.late} later than the lag, {pr.missed} "
                  f"models missed), {1e3 * pr.perception_p50_s:.1f} / "
                  f"{1e3 * pr.perception_p99_s:.1f} ms p50 / p99, model age "
                  f"{1e3 * pr.model_age_s:.0f} ms; scored against the true body")  # fmt: skip
        else:
            run = run_scenario(scn, args.controller, shield=args.shield, trace=bool(args.trace))
    except (SimError, AvoidanceError, KinematicsError) as exc:
        print(f"hrc scenario run: {exc}", file=sys.stderr)
        return 2
    m = run.metrics.to_dict()
    for k, v in m.items():
        print(f"{k:24s} {v}")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(m, indent=2) + "\n")
    if args.trace:
        from hrc_sim.trace import write_trace

        print(f"wrote {write_trace(run, args.trace)}")
    if args.plot:
        from hrc_sim.plots import plot_run

        for p in plot_run(run, args.plot):
            print(f"wrote {p}")
    if m["limit_violations"]:
        print(f"hrc scenario run: {m['limit_violations']} joint-limit violations", file=sys.stderr)
        return 1
    if not m["reached"]:
        print(f"hrc scenario run: goal not reached within {scn.max_time_s:g} s (position error "
              f"{m['position_error_m']:.4f} m)", file=sys.stderr)  # fmt: skip
        return 1
    return 0


def _generate(args: argparse.Namespace) -> int:
    from hrc_sim.crossings import CrossingConfig, iter_crossings, write

    if args.count < 1:
        print("hrc scenario generate: --count must be ≥ 1", file=sys.stderr)
        return 2
    it = iter_crossings(args.seed, CrossingConfig(avoid_table=not args.through_table))
    for i in range(args.count):
        raw = next(it)
        path = write(raw, args.out)
        sys.stderr.write(f"\r{i + 1}/{args.count} {path.name}")
        sys.stderr.flush()
    sys.stderr.write("\n")
    print(f"wrote {args.count} scenario(s) to {args.out}")
    return 0


def _escape(args: argparse.Namespace) -> int:
    from hrc_avoidance.errors import AvoidanceError
    from hrc_sim.errors import SimError
    from hrc_sim.escape import EscapeParams, find_escape
    from hrc_sim.scenarios import load_scenario

    from hrc_kinematics import KinematicsError, load_robot

    if args.random_starts < 0:
        print("hrc scenario escape: --random-starts must be ≥ 0", file=sys.stderr)
        return 2
    params = EscapeParams(random_starts=args.random_starts, seed=args.seed,
                          controller_starts=tuple(args.controller_starts))  # fmt: skip
    rows, failed, robots = [], 0, {}
    for name in args.files:
        try:
            scn = load_scenario(name)
            if scn.robot not in robots:
                robots[scn.robot] = load_robot(scn.robot)
            res = find_escape(scn, robots[scn.robot], params)
        except (SimError, AvoidanceError, KinematicsError, OSError) as exc:
            print(f"hrc scenario escape: {name}: {exc}", file=sys.stderr)
            failed += 1
            continue
        verdict = "escapable" if res.escapable else "no escape found"
        print(f"{Path(name).name:32s} {verdict:16s} best {1e3 * res.best_separation_m:+7.1f} mm "
              f"({res.start or '-'}, {res.starts_tried} start(s), window {res.window_s:.2f} s"
              f"{'' if res.covers_all else ' (cut: a sphere still in reach)'}, "
              f"{res.solve_s:.1f} s)")  # fmt: skip
        rows.append({"file": str(name), **res.to_dict()})
    n_ok = sum(r["escapable"] for r in rows)
    print(f"{n_ok} of {len(rows)} escapable" + (f", {failed} unreadable" if failed else ""))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        report = {"params": dataclasses.asdict(params), "rows": rows}
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    return 2 if failed else 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``scenario list``, ``run``, ``generate`` and ``escape``."""
    p = sub.add_parser("list", help="shipped scenario files")
    p.set_defaults(func=_list)
    p = sub.add_parser(
        "run", help="run one scenario closed-loop (controller + delayed arm + obstacles)"
    )
    p.add_argument(
        "name", nargs="?", default=None, help="shipped scenario name (see `hrc scenario list`)"
    )
    p.add_argument("--file", help="a scenario YAML file anywhere")
    p.add_argument("--controller", default="clikfr", help="clikfr | clikfr_thesis | none | nmpc")
    p.add_argument("--speed", type=float, default=None, help="obstacle speed (mm/s)")
    p.add_argument("--delay", type=int, default=None, help="arm delay τd (periods)")
    p.add_argument("--max-time", type=float, default=None, help="time-out (s)")
    p.add_argument("--json", help="write the metrics here")
    p.add_argument("--plot", help="write distance/joint/snapshot PNGs into this directory")
    p.add_argument("--shield", choices=("off", "tracked", "worst_case"), default="off",
                   help="safety shield of the avoidance loop (default off)")  # fmt: skip
    p.add_argument("--perception", action="store_true",
                   help="obstacles embodied by a synthetic person, seen by the synthetic D415 and "
                        "the real perception (hrc_sim.perceived); scored against the true body")  # fmt: skip
    p.add_argument("--single-camera", action="store_true",
                   help="--perception with one behind-beside D415 instead of the cell's three")  # fmt: skip
    p.add_argument("--trace", metavar="OUT.npz",
                   help="write every control sample (t, q, q_cmd, spheres, planes) here")  # fmt: skip

    def run(args: argparse.Namespace) -> int:
        if not (args.name or args.file):
            p.error("give a scenario NAME or --file PATH")
        return _run(args)

    p.set_defaults(func=run)

    p = sub.add_parser("generate", help="write generated scenario files (family: crossings)")
    p.add_argument("family", choices=["crossings"], help="scenario family")
    p.add_argument("--seed", type=int, default=0, help="generator seed")
    p.add_argument("--count", type=int, default=10, help="number of scenarios")
    p.add_argument("--out", required=True, help="directory for the YAML files")
    p.add_argument("--through-table", action="store_true",
                   help="family 1: spheres may pass through the table top (no rule (e))")  # fmt: skip
    p.set_defaults(func=_generate)

    p = sub.add_parser("escape", help="does an escape exist? offline search with the future known")
    p.add_argument("files", nargs="+", help="scenario names or YAML files")
    p.add_argument("--random-starts", type=int, default=6, help="random initial guesses")
    p.add_argument("--seed", type=int, default=0, help="seed of the random guesses")
    p.add_argument("--controller-starts", nargs="*", default=["nmpc", "clikfr"],
                   help="controllers whose runs are the last guesses (default nmpc clikfr)")  # fmt: skip
    p.add_argument("--json", help="write the results here")
    p.set_defaults(func=_escape)
