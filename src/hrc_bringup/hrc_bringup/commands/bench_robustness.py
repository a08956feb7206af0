"""``hrc bench robustness``: head-on sweep under arm and perception mismatch.

On ``elfin5_dynamic_headon`` (the controllers assume the scenario's τ_d = 2) each
controller runs at each obstacle speed under each :data:`hrc_sim.robustness.CASES` entry
(nominal; true delay 3; 50 ms servo lag; obstacle velocity −20 % + 0.04 m/s noise; all of
them + joint noise). Cases with noise run over several seeds and report medians (and the
worst seed). Variant rows (:data:`VARIANTS`) run a controller with other parameters beside
the defaults: ``nmpc:ds`` is the NMPC with the constant 20 mm margin (no speed-dependent
pad: the NMPC before the pad), ``*+smith`` with the measured-state feedback on,
``clikfr:present`` CLIKFR before the looked-ahead sphere rows (present rows only, no pad).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

GROUP = "bench"

SCENARIO = "elfin5_dynamic_headon"
CONTROLLERS = ("none", "clikfr", "nmpc")
SPEEDS = (100.0, 300.0, 500.0, 1000.0, 2000.0, 3000.0)
#: label -> (controller, parameter overrides)
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "nmpc:ds": ("nmpc", {"pad_time_s": 0.0, "pad_velocity_error": 0.0}),
    "nmpc+smith": ("nmpc", {"measured_feedback": True}),
    "clikfr+smith": ("clikfr", {"measured_feedback": True}),
    # CLIKFR as before the looked-ahead sphere rows (present rows only, no pad)
    "clikfr:present": (
        "clikfr",
        {"lookahead_s": 0.0, "pad_time_s": 0.0, "pad_velocity_error": 0.0},
    ),
}


def _git_state() -> dict[str, Any]:
    """Commit and whether the controller sources had local edits (runs use the tree)."""
    root = Path(__file__).resolve().parents[4]
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--", "hrc_avoidance", "hrc_sim"],
            capture_output=True,
            text=True,
        ).stdout.split("\n")
    except OSError:
        return {}
    return {"commit": head, "uncommitted": [d[3:] for d in dirty if d.strip()]}


def _highest_safe(rows: list[dict[str, Any]], ctrl: str, case: str) -> float | None:
    """Highest speed up to which every seed kept ≥ 0 between samples (every slower too)."""
    best = None
    for r in sorted(
        (r for r in rows if r["controller"] == ctrl and r["case"] == case),
        key=lambda r: r["speed_mm_s"],
    ):
        if r["worst_min_distance_between_samples_mm"] < 0:
            break
        best = r["speed_mm_s"]
    return best


def _print(rows: list[dict[str, Any]], ctrls: list[str], cases: list[str]) -> None:
    w = 27
    for case in cases:
        print(
            f"\n{case}: min separation mm between samples, median (worst seed) / "
            "normalized time / runs with contact while moving"
        )
        print(f"{'v mm/s':>7s} " + " ".join(f"{c:>{w}s}" for c in ctrls))
        speeds = sorted({r["speed_mm_s"] for r in rows})
        for v in speeds:
            cells = []
            for c in ctrls:
                r = next(
                    (
                        x
                        for x in rows
                        if (x["controller"], x["case"], x["speed_mm_s"]) == (c, case, v)
                    ),
                    None,
                )
                if r is None:
                    cells.append(f"{'—':>{w}s}")
                    continue
                nt = "n/r" if r["normalized_time"] is None else f"{r['normalized_time']:.2f}"
                cells.append(
                    f"{r['min_distance_between_samples_mm']:6.1f} "
                    f"({r['worst_min_distance_between_samples_mm']:6.1f}) {nt:>4s} "
                    f"{r['contact_while_moving_runs']:2d}".rjust(w)
                )
            print(f"{v:7.0f} " + " ".join(cells))


def _bench(args: argparse.Namespace) -> int:
    from hrc_sim.robustness import CASES, case_by_name, explain_closest, sweep, variant
    from hrc_sim.scenarios import load_scenario

    from hrc_bringup.bench import write_report

    scn = load_scenario(args.scenario)
    cases = [case_by_name(n) for n in args.cases] if args.cases else list(CASES)
    unknown = sorted(set(args.variants) - set(VARIANTS))
    if unknown:
        print(f"unknown variant(s) {unknown}; known: {sorted(VARIANTS)}", file=sys.stderr)
        return 2
    variants = {v: variant(*VARIANTS[v]) for v in args.variants}
    n_cells = len(args.speeds) * len(cases) * (len(args.controllers) + len(variants))
    t0 = time.perf_counter()
    done = [0]

    def progress(label: str) -> None:
        width = 30
        k = int(width * done[0] / n_cells)
        sys.stderr.write(
            f"\r[{'#' * k}{'.' * (width - k)}] {done[0]}/{n_cells} "
            f"{time.perf_counter() - t0:5.1f}s {label[:40]:40s}"
        )
        sys.stderr.flush()
        done[0] += 1

    rows = sweep(
        scn,
        args.controllers,
        args.speeds,
        cases,
        seeds=tuple(range(args.seeds)),
        max_time_s=args.max_time,
        progress=progress,
        variants=variants,
        shield=args.shield,
    )
    sys.stderr.write("\n")
    for r in rows:
        r.update(
            name=f"{r['controller']}/v{r['speed_mm_s']:g}/{r['case']}",
            median_s=r["step_time_p50_s"],
            p99_s=r["step_time_p99_s"],
            n=r["runs"],
        )
    labels = list(args.controllers) + list(variants)
    _print(rows, labels, [c.name for c in cases])
    highest = {c: {k.name: _highest_safe(rows, c, k.name) for k in cases} for c in labels}
    print("\nhighest speed with min separation ≥ 0 for every seed (and every slower speed):")
    for c, per in highest.items():
        print(
            f"  {c:12s} " + ", ".join(f"{k} {v if v is not None else '—'}" for k, v in per.items())
        )
    print(
        "\nwhy: at the first colliding speed, closest sample of the worst seed: separation the "
        "controller planned, lost to the arm (lag/delay) and to the obstacle prediction, mm"
    )
    why = []
    for c in args.controllers:
        for case in cases:
            hit = sorted(
                (
                    r
                    for r in rows
                    if r["controller"] == c
                    and r["case"] == case.name
                    and r["worst_min_distance_between_samples_mm"] < 0
                ),
                key=lambda r: r["speed_mm_s"],
            )
            if not hit or c == "none":
                continue
            r = hit[0]
            e = explain_closest(
                scn.with_overrides(speed_mm_s=r["speed_mm_s"]), c, case, seed=r["worst_seed"]
            )
            why.append(e)
            print(
                f"  {c:7s} {case.name:9s} {r['speed_mm_s']:5.0f} mm/s t={e['time_s']:.2f} s "
                f"{e['closest_link']:10s} actual {e['actual_mm']:6.1f} planned {e['planned_mm']:6.1f}"
                f" lost to arm {e['lost_to_arm_mm']:5.1f} (offset {e['arm_error_mm']:4.1f}) "
                f"to obstacle {e['lost_to_obstacle_mm']:5.1f} (offset {e['obstacle_error_mm']:4.1f})"
            )
    wall = time.perf_counter() - t0
    write_report(
        rows,
        args.json,
        bench="robustness",
        scenario=scn.name,
        assumed_delay_samples=scn.delay_samples,
        cases=[c.to_dict() for c in cases],
        seeds=list(range(args.seeds)),
        variants={v: {"controller": VARIANTS[v][0], **VARIANTS[v][1]} for v in variants},
        highest_safe_mm_s=highest,
        why=why,
        wall_time_s=wall,
        git=_git_state(),
    )
    if args.json:
        print(f"wrote {args.json}")
    print(f"{len(rows)} cells in {wall:.0f} s")
    return 0 if all(r["limit_violations"] == 0 for r in rows) else 1


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``bench robustness``."""
    p = sub.add_parser(
        "robustness",
        help="head-on sweep with servo lag, unknown delay and obstacle-velocity error",
    )
    p.add_argument("--json", help="write all cells here")
    p.add_argument("--scenario", default=SCENARIO, help="scenario name or file")
    p.add_argument("--controllers", nargs="*", default=list(CONTROLLERS))
    p.add_argument("--speeds", nargs="*", type=float, default=list(SPEEDS), help="mm/s")
    p.add_argument("--cases", nargs="*", help="case names (default: all)")
    p.add_argument("--seeds", type=int, default=5, help="seeds per noisy case")
    p.add_argument("--shield", choices=("off", "tracked", "worst_case"), default="off",
                   help="safety shield of the avoidance loop (default off)")  # fmt: skip
    p.add_argument("--max-time", type=float, default=None, help="override the time-out (s)")
    p.add_argument(
        "--variants",
        nargs="*",
        default=list(VARIANTS),
        help=f"parameter variants also run (none: give the flag alone); {sorted(VARIANTS)}",
    )
    p.set_defaults(func=_bench)
