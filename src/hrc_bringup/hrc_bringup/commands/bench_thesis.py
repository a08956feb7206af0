"""``hrc bench thesis``: every thesis scenario row, ours beside the thesis's numbers."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

GROUP = "bench"


def _progress(i: int, n: int, label: str, t0: float) -> None:
    width = 30
    done = int(width * i / n)
    sys.stderr.write(
        f"\r[{'#' * done}{'.' * (width - done)}] {i}/{n} {time.perf_counter() - t0:5.1f}s {label[:50]:50s}"
    )
    sys.stderr.flush()


def _bench(args: argparse.Namespace) -> int:
    from hrc_sim.report import COLUMNS, format_row, write_html
    from hrc_sim.runner import bench_plan, run_scenario
    from hrc_sim.scenarios import list_scenarios

    from hrc_bringup.bench import write_report

    # *_nmpc files belong to the NMPC bench (their controllers are not CLIKFR).
    names = [
        n
        for n in list_scenarios()
        if not n.endswith("_nmpc") and (not args.only or any(s in n for s in args.only))
    ]
    plan = bench_plan(names)
    rows, plots = [], {}
    t0 = time.perf_counter()
    plot_dir = Path(args.html).with_suffix("") if args.html else None
    for i, (scn, ctrl) in enumerate(plan):
        _progress(i, len(plan), f"{scn.name} {ctrl} v={scn.speed_mm_s} τd={scn.delay_samples}", t0)
        run = run_scenario(scn, ctrl, max_time_s=args.max_time)
        m = run.metrics.to_dict()
        m.update(
            name=f"{scn.name}/{ctrl}/v{scn.speed_mm_s or 0:g}/d{scn.delay_samples}",
            median_s=m["step_time_p50_s"],
            p99_s=m["step_time_p99_s"],
            n=m["steps"],
        )
        rows.append(m)
        first_of_scenario = all(
            r["scenario"] != scn.name or r["controller"] != ctrl for r in rows[:-1]
        )
        if plot_dir is not None and (first_of_scenario or scn.speed_mm_s in (60.0, 300.0)):
            from hrc_sim.plots import plot_run

            plots[i] = plot_run(run, plot_dir)
    _progress(len(plan), len(plan), "done", t0)
    sys.stderr.write("\n")
    head = f"{'scenario':30s} {'ctrl':13s} {'v':>5s} {'τd':>2s} {'viol':>4s} " + " ".join(
        f"{c[0]:>26s}" for c in COLUMNS
    )
    print(head)
    for m in rows:
        cells = format_row(m)
        print(
            f"{m['scenario']:30s} {m['controller']:13s} {m['speed_mm_s'] or 0:5.0f} {m['delay_samples']:2d} "
            f"{m['limit_violations']:4d} " + " ".join(f"{v:>26s}" for v in cells.values())
        )
    meta = {"wall_time_s": time.perf_counter() - t0, "runs": len(rows)}
    write_report(rows, args.json, bench="thesis", **meta)
    if args.html:
        write_html(rows, args.html, plots=plots, meta=meta)
        print(f"wrote {args.html}")
    return 0 if all(m["limit_violations"] == 0 for m in rows) else 1


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``bench thesis``."""
    p = sub.add_parser(
        "thesis", help="all thesis scenarios (both arm models) beside the thesis's numbers"
    )
    p.add_argument("--json", help="write all rows here")
    p.add_argument("--html", help="write an HTML report (table + plots) here")
    p.add_argument("--only", nargs="*", help="only scenarios whose name contains one of these")
    p.add_argument("--max-time", type=float, default=None, help="override every time-out (s)")
    p.set_defaults(func=_bench)
