"""``hrc bench thesis``: every thesis scenario row, ours beside the thesis's numbers.

Each scenario runs with the controllers its file names (``controller:``): the thesis rows
with ``clikfr_thesis`` (the thesis's method) and ``clikfr`` (ours), the NMPC rows with
``nmpc`` (and ``clikfr`` beside it), the head-on sweep with ``none`` / ``clikfr_thesis`` /
``clikfr`` / ``nmpc``. The head-on rows are also tabulated as one speed sweep (τ_d = 2):
``none``, ``clikfr`` and ``nmpc`` side by side, with the min separation at and between the
control samples, the normalized time and the fallbacks per speed, and per controller the
highest speed up to which the separation stayed ≥ 0.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

GROUP = "bench"

SWEEP_SCENARIO = "elfin5_dynamic_headon"
SWEEP_CONTROLLERS = ("none", "clikfr", "nmpc")


def _progress(i: int, n: int, label: str, t0: float) -> None:
    width = 30
    done = int(width * i / n)
    sys.stderr.write(
        f"\r[{'#' * done}{'.' * (width - done)}] {i}/{n} {time.perf_counter() - t0:5.1f}s "
        f"{label[:50]:50s}"
    )
    sys.stderr.flush()


def _print_sweep(sweep: dict[str, Any]) -> None:
    ctrls = sweep["controllers"]
    print(
        f"\nspeed sweep {sweep['scenario']}, τd = {sweep['delay_samples']}: min separation mm "
        "(between samples) / normalized time / fallbacks"
    )
    print(f"{'v mm/s':>7s} " + " ".join(f"{c:>34s}" for c in ctrls))
    for row in sweep["rows"]:
        cells = []
        for c in ctrls:
            r = row.get(c)
            if r is None:
                cells.append(f"{'—':>34s}")
                continue
            nt = "not reached" if r["normalized_time"] is None else f"{r['normalized_time']:.2f}"
            cells.append(
                f"{r['min_distance_mm']:7.1f} ({r['min_distance_between_samples_mm']:7.1f}) "
                f"{nt:>11s} {r['fallbacks']:3d}".rjust(34)
            )
        print(f"{row['speed_mm_s']:7.0f} " + " ".join(cells))
    print(
        "highest speed with min separation ≥ 0 (every slower speed too): "
        + ", ".join(f"{c} {v if v is not None else '—'}" for c, v in sweep["highest_safe"].items())
    )


def _bench(args: argparse.Namespace) -> int:
    from hrc_sim.report import COLUMNS, format_row, sweep_table, write_html
    from hrc_sim.runner import bench_plan, between_samples_min_distance, run_scenario
    from hrc_sim.scenarios import list_scenarios

    from hrc_bringup.bench import write_report

    names = [n for n in list_scenarios() if not args.only or any(s in n for s in args.only)]
    plan = bench_plan(names)
    rows, plots = [], {}
    t0 = time.perf_counter()
    plot_dir = Path(args.html).with_suffix("") if args.html else None
    for i, (scn, ctrl) in enumerate(plan):
        _progress(i, len(plan), f"{scn.name} {ctrl} v={scn.speed_mm_s} τd={scn.delay_samples}", t0)
        run = run_scenario(scn, ctrl, max_time_s=args.max_time, shield=args.shield)
        m = run.metrics.to_dict()
        m.update(
            name=f"{scn.name}/{ctrl}/v{scn.speed_mm_s or 0:g}/d{scn.delay_samples}",
            median_s=m["step_time_p50_s"],
            p99_s=m["step_time_p99_s"],
            n=m["steps"],
        )
        if scn.name == SWEEP_SCENARIO:
            m["min_distance_between_samples_m"] = between_samples_min_distance(run)
        rows.append(m)
        first_of_scenario = all(
            r["scenario"] != scn.name or r["controller"] != ctrl for r in rows[:-1]
        )
        if plot_dir is not None and (first_of_scenario or scn.speed_mm_s in (60.0, 300.0)):
            from hrc_sim.plots import plot_run

            plots[i] = plot_run(run, plot_dir)
    _progress(len(plan), len(plan), "done", t0)
    sys.stderr.write("\n")
    head = (
        f"{'scenario':30s} {'ctrl':13s} {'v':>5s} {'τd':>2s} {'viol':>4s} {'fb':>3s} "
        + " ".join(f"{c[0]:>26s}" for c in COLUMNS)
    )
    print(head)
    for m in rows:
        cells = format_row(m)
        print(
            f"{m['scenario']:30s} {m['controller']:13s} {m['speed_mm_s'] or 0:5.0f} "
            f"{m['delay_samples']:2d} {m['limit_violations']:4d} {m['fallbacks']:3d} "
            + " ".join(f"{v:>26s}" for v in cells.values())
        )
    sweep = sweep_table(rows, SWEEP_SCENARIO, SWEEP_CONTROLLERS)
    if sweep["rows"]:
        _print_sweep(sweep)
    meta = {"wall_time_s": time.perf_counter() - t0, "runs": len(rows), "headon_sweep": sweep,
            "shield": args.shield}  # fmt: skip
    write_report(rows, args.json, bench="thesis", **meta)
    if args.html:
        write_html(rows, args.html, plots=plots, meta=meta, sweep=sweep)
        print(f"wrote {args.html}")
    print(f"{len(rows)} runs in {meta['wall_time_s']:.0f} s")
    return 0 if all(m["limit_violations"] == 0 for m in rows) else 1


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``bench thesis``."""
    p = sub.add_parser(
        "thesis",
        help="all thesis scenarios (both arm models, CLIKFR and NMPC) beside the thesis's "
        "numbers, and the head-on speed sweep",
    )
    p.add_argument("--json", help="write all rows here")
    p.add_argument("--html", help="write an HTML report (table + plots) here")
    p.add_argument("--only", nargs="*", help="only scenarios whose name contains one of these")
    p.add_argument("--max-time", type=float, default=None, help="override every time-out (s)")
    p.add_argument("--shield", choices=("off", "tracked", "worst_case"), default="off",
                   help="safety shield of the avoidance loop (default off: the thesis's setting)")  # fmt: skip
    p.set_defaults(func=_bench)
