"""``hrc bench crossings``: every controller on random crossing scenarios (:mod:`hrc_sim.crossings`).

For each ``--seed`` the first ``--count`` scenarios of :func:`hrc_sim.crossings.iter_crossings`
are generated (or read back from ``--dir/seed<S>/`` when an earlier run cached them there)
and run with each controller through :func:`hrc_sim.runner.run_scenario` (extra keyword
options of :func:`run_crossings` pass straight through to it) in at most 2 worker
processes. Per controller and seed: collision-free fraction (between-samples separation
against the true obstacles ≥ 0), fraction ≥ 20 mm, min / p5 / median separation, goal
reached, median normalized time (of the reached runs), limit violations, step time
p50 / p99 (over every step of every run), split by the fastest sphere's speed band, the
number of spheres and plane / no plane, and the worst cases by file name.

Escape feasibility (per scenario, independent of the controller): for each sphere that
plain tracking hits, at the nominal closest sample the arm must move the hit capsule point
by at least the nominal penetration depth δ before the contact time t_c. An upper bound on
what the arm can do from rest of any extra motion: after the τ_d·T delay, a point with
Jacobian J can accelerate at most a = Σ_j a_max,j ‖J_j‖ and move at most
v = Σ_j v_max,j ‖J_j‖, so it covers at most s(t) = ½at² (t ≤ v/a), vt − v²/2a after. A
scenario is ``infeasible`` when s(t_c − τ_d·T) < δ for some sphere: no controller within the
joint limits can get out of the way, even knowing the future (the safety shield's case).
That bound is optimistic (it calls every generated file feasible); ``--escape`` answers the
question by search instead (:mod:`hrc_sim.escape`): on each file some run collided on, a
trajectory the arm can execute that keeps clear of everything, verified with this bench's
metric — or "no escape found".
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import multiprocessing as mp
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

GROUP = "bench"

CONTROLLERS = ("clikfr", "nmpc")
SPEED_BANDS = ((0.2, 0.6), (0.6, 1.0), (1.0, 1.6))
CLEAR_MM = 20.0
MAX_WORKERS = 2

_ROBOT: Any = None


def _robot() -> Any:
    global _ROBOT
    if _ROBOT is None:
        from hrc_kinematics import load_robot

        _ROBOT = load_robot("elfin5")
    return _ROBOT


def scenario_files(
    seed: int, count: int, cache: Path | None, *, through_table: bool = False
) -> list[Path]:
    """The first ``count`` crossing files of ``seed``, generated into ``cache/family<F>/seed<S>``.

    ``through_table``: family 1 (spheres may pass through the table top: no rule (e)).
    """
    from hrc_sim.crossings import FAMILY, CrossingConfig, iter_crossings, write

    family = 1 if through_table else FAMILY
    out = (cache or Path("out/crossings")) / f"family{family}" / f"seed{seed}"
    have = sorted(out.glob(f"crossing_s{seed}_*.yaml"))
    if len(have) >= count:
        return have[:count]
    it = iter_crossings(seed, CrossingConfig(avoid_table=not through_table), robot=_robot())
    files = []
    for i in range(count):
        raw = next(it)
        files.append(write(raw, out))
        sys.stderr.write(f"\rgenerating seed {seed}: {i + 1}/{count}")
        sys.stderr.flush()
    sys.stderr.write("\n")
    return files


def escape_bound(path: str | Path) -> dict[str, Any]:
    """The escape-feasibility bound of the module docstring for one scenario."""
    from hrc_kinematics.geometry import capsule_sphere
    from hrc_sim.runner import run_scenario
    from hrc_sim.scenarios import load_scenario

    robot = _robot()
    scn = load_scenario(path)
    run = run_scenario(scn, "none", max_time_s=scn.duration_s + 0.5, robot=robot)
    lim = run.limits
    delay = scn.delay_samples * scn.period_s
    worst_margin = math.inf
    for i in range(len(scn.spheres)):
        best = (math.inf, 0, 0, None)
        for k, q in enumerate(run.q):
            st = robot.state(q)
            obs = scn.obstacles_at(float(run.t[k]))
            segs = st.capsule_segments
            r = capsule_sphere(
                segs[:, 0],
                segs[:, 1],
                st.capsule_radii,
                obs.centers[i : i + 1],
                obs.radii[i : i + 1],
            )
            j = int(np.argmin(r.distance[:, 0]))
            d = float(r.distance[j, 0])
            if d < best[0]:
                best = (d, k, j, np.array(r.point_on_axis[j, 0]))
        depth, k, cap, point = best
        if depth >= 0 or point is None:
            continue
        t_first = next(
            float(run.t[kk])
            for kk in range(len(run.q))
            if _sphere_distance(robot, run.q[kk], scn, float(run.t[kk]), i) < 0
        )
        st = robot.state(run.q[k])
        jac = st.capsule_point_jacobian(cap, point)
        col = np.linalg.norm(jac, axis=0)
        a = float(np.sum(lim.acceleration * col))
        v = float(np.sum(lim.velocity * col))
        t = max(0.0, t_first - delay)
        s = 0.5 * a * t * t if t <= v / a else v * t - v * v / (2 * a)
        worst_margin = min(worst_margin, s - (-depth))
    return {
        "feasible": bool(worst_margin >= 0),
        "escape_margin_m": None if math.isinf(worst_margin) else worst_margin,
    }


def escape_search(path: str | Path) -> dict[str, Any]:
    """:func:`hrc_sim.escape.find_escape` on one file, as a JSON-able record."""
    from hrc_sim.escape import find_escape
    from hrc_sim.scenarios import load_scenario

    return find_escape(load_scenario(path), _robot()).to_dict()


def _sphere_distance(robot: Any, q: Any, scn: Any, t: float, i: int) -> float:
    from hrc_kinematics.geometry import capsule_sphere

    st = robot.state(q)
    obs = scn.obstacles_at(t)
    segs = st.capsule_segments
    r = capsule_sphere(
        segs[:, 0], segs[:, 1], st.capsule_radii, obs.centers[i : i + 1], obs.radii[i : i + 1]
    )
    return float(np.min(r.distance))


def parse_label(label: str) -> tuple[str, dict[str, Any]]:
    """``"clikfr"``, ``"clikfr:recovery=false,sphere_gain=2"``, ``"nmpc:recovery.stall_s=0.3"``.

    Returns (controller name, parameter overrides; a dotted key sets one field of a mapping).
    """
    import yaml

    name, _, rest = label.partition(":")
    over: dict[str, Any] = {}
    for item in filter(None, rest.split(",")):
        key, eq, val = item.partition("=")
        if not eq:
            raise ValueError(f"{label!r}: give key=value after the ':'")
        head, dot, sub = key.strip().partition(".")
        if dot:  # recovery.max_speed_m_s=0.5 → {"recovery": {"max_speed_m_s": 0.5}}
            over.setdefault(head, {})[sub] = yaml.safe_load(val)
        else:
            over[head] = yaml.safe_load(val)
    return name, over


def run_one(job: tuple[str, str, dict[str, Any]]) -> dict[str, Any]:
    """One (file, controller) run: the numbers the tables need."""
    from hrc_sim.runner import between_samples_min_distance, run_scenario
    from hrc_sim.scenarios import load_scenario

    path, label, options = job
    options = dict(options)
    obstacles = options.pop("obstacles", "exact")
    scn = load_scenario(path)
    spec, _, shield = label.partition("@")  # "nmpc@tracked": with the safety shield
    if shield:
        options = {**options, "shield": shield}
    controller, overrides = parse_label(spec)  # "nmpc:key=value": parameter overrides
    if overrides:
        merged = {**scn.controllers.get(controller, {}), **overrides}
        scn = dataclasses.replace(scn, controllers={**scn.controllers, controller: merged})
    seen: dict[str, Any] = {}
    if obstacles == "perceived":  # --perception: camera → perception, scored on the true body
        from hrc_sim.perceived import run_perceived

        pr = run_perceived(scn, controller, robot=_robot(), **options)
        run = pr.result
        seen = {"frames": pr.frames, "late": pr.late, "missed": pr.missed,
                "failed": pr.failed, "perception_p50_s": pr.perception_p50_s,
                "perception_p99_s": pr.perception_p99_s, "budget": pr.budget}  # fmt: skip
    elif obstacles == "delayed":  # the exact obstacles with the perceived runs' model age
        from hrc_sim.perceived import Timing, delayed_truth

        obs = delayed_truth(scn, Timing().lag_s, scn.period_s)
        run = run_scenario(scn, controller, robot=_robot(), observe=obs, **options)
    else:
        run = run_scenario(scn, controller, robot=_robot(), **options)
    m = run.metrics
    extra = scn.extra
    # Where the closest sample is: the capsule and joint position at that moment.
    i_min = int(np.argmin(run.distance))
    lim = run.limits
    margin = np.minimum(run.q - lim.lower, lim.upper - run.q)
    return {
        "file": Path(path).name,
        "controller": label,
        "min_separation_m": float(between_samples_min_distance(run)),
        "min_separation_samples_m": float(m.min_distance_m),
        "min_time_s": float(run.t[i_min]),
        "reached": bool(m.reached),
        "normalized_time": m.normalized_time,
        "position_error_m": float(m.position_error_m),
        "limit_violations": int(m.limit_violations),
        "fallbacks": int(m.fallbacks),
        "contact_while_moving": int(m.contact_while_moving),
        "contact_speed_m_s": float(m.contact_speed_m_s),
        "shield_interventions": int(m.shield_interventions),
        "time_stopped_s": float(m.time_stopped_s),
        "final_min_joint_margin_rad": float(margin[-1].min()),
        "final_joint_at_limit": int(np.argmin(margin[-1])) + 1,
        "step_times_s": [float(x) for x in run.step_time_s],
        "max_speed_m_s": float(extra.get("max_speed_m_s", np.nan)),
        "n_spheres": len(scn.spheres),
        "plane": bool(scn.planes),
        "model_drops": int(sum(n for _, n in run.drops)),
        **seen,
    }


def run_crossings(
    files: Sequence[Path],
    controllers: Sequence[str],
    *,
    workers: int = MAX_WORKERS,
    progress: Callable[[int, int, str], None] | None = None,
    **run_options: Any,
) -> list[dict[str, Any]]:
    """Every (file, controller) run; ``run_options`` go to ``run_scenario``."""
    jobs = [(str(f), c, dict(run_options)) for f in files for c in controllers]
    rows: list[dict[str, Any]] = []
    workers = max(1, min(MAX_WORKERS, workers))
    if workers == 1:
        for i, job in enumerate(jobs):
            rows.append(run_one(job))
            if progress:
                progress(i + 1, len(jobs), f"{job[1]} {Path(job[0]).name}")
        return rows
    ctx = mp.get_context("spawn")
    with ctx.Pool(workers) as pool:
        for i, row in enumerate(pool.imap_unordered(run_one, jobs)):
            rows.append(row)
            if progress:
                progress(i + 1, len(jobs), f"{row['controller']} {row['file']}")
    order = {(Path(f).name, c): k for k, (f, c, _) in enumerate(jobs)}
    rows.sort(key=lambda r: order[(r["file"], r["controller"])])
    return rows


def _band(v: float) -> str:
    for lo, hi in SPEED_BANDS:
        if v < hi + 1e-9:
            return f"{lo:.1f}-{hi:.1f}"
    return f">{SPEED_BANDS[-1][1]:.1f}"


def summarize(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The table numbers of a set of runs of one controller."""
    if not rows:
        return {"n": 0}
    d = np.array([r["min_separation_m"] for r in rows]) * 1e3
    nt = [r["normalized_time"] for r in rows if r["reached"]]
    steps = np.concatenate([np.asarray(r["step_times_s"]) for r in rows])
    return {
        "n": len(rows),
        "collision_free": float(np.mean(d >= 0)),
        "clear_20mm": float(np.mean(d >= CLEAR_MM)),
        "min_mm": float(d.min()),
        "p5_mm": float(np.percentile(d, 5)),
        "median_mm": float(np.median(d)),
        "goal_reached": float(np.mean([r["reached"] for r in rows])),
        "median_normalized_time": float(np.median(nt)) if nt else None,
        "limit_violations": int(sum(r["limit_violations"] for r in rows)),
        "fallbacks": int(sum(r["fallbacks"] for r in rows)),
        "contact_while_moving_runs": int(sum(r.get("contact_while_moving", 0) > 0 for r in rows)),
        "max_contact_speed_m_s": float(max(r.get("contact_speed_m_s", 0.0) for r in rows)),
        "shield_interventions": int(sum(r.get("shield_interventions", 0) for r in rows)),
        "median_time_stopped_s": float(np.median([r.get("time_stopped_s", 0.0) for r in rows])),
        "step_p50_s": float(np.median(steps)),
        "step_p99_s": float(np.percentile(steps, 99)),
    }


def splits(rows: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Summaries by speed band, sphere count and plane."""
    out: dict[str, dict[str, Any]] = {}
    for lo, hi in SPEED_BANDS:
        key = f"{lo:.1f}-{hi:.1f}"
        out[f"speed {key} m/s"] = summarize([r for r in rows if _band(r["max_speed_m_s"]) == key])
    for n in (1, 2, 3):
        out[f"{n} sphere(s)"] = summarize([r for r in rows if r["n_spheres"] == n])
    out["plane"] = summarize([r for r in rows if r["plane"]])
    out["no plane"] = summarize([r for r in rows if not r["plane"]])
    if any("feasible" in r for r in rows):
        out["escape feasible"] = summarize([r for r in rows if r.get("feasible", True)])
        out["escape infeasible"] = summarize([r for r in rows if not r.get("feasible", True)])
    return out


def _fmt(s: dict[str, Any]) -> str:
    if not s.get("n"):
        return "   —"
    nt = s["median_normalized_time"]
    return (
        f"{s['n']:4d} {100 * s['collision_free']:5.1f}% {100 * s['clear_20mm']:5.1f}% "
        f"{s['min_mm']:7.1f} {s['p5_mm']:7.1f} {s['median_mm']:6.1f} "
        f"{100 * s['goal_reached']:5.1f}% {f'{nt:.2f}' if nt else ' n/a':>5s} "
        f"{s['limit_violations']:3d} {1e6 * s['step_p50_s']:7.0f} {1e6 * s['step_p99_s']:7.0f} "
        f"{s['contact_while_moving_runs']:4d} {s['median_time_stopped_s']:6.2f}"
    )


HEADER = (
    f"{'':26s}{'n':>4s} {'free':>6s} {'≥20mm':>6s} {'min':>7s} {'p5':>7s} {'median':>6s} "
    f"{'goal':>6s} {'t/T':>5s} {'lim':>3s} {'p50 µs':>7s} {'p99 µs':>7s} {'cwm':>4s} {'stop s':>6s}"
)


def _bench(args: argparse.Namespace) -> int:
    from hrc_avoidance.controllers import available_controllers

    from hrc_bringup.bench import write_report

    try:
        names = {parse_label(c)[0] for c in args.controllers}
    except ValueError as exc:
        print(f"hrc bench crossings: {exc}", file=sys.stderr)
        return 2
    unknown = sorted(names - set(available_controllers()))
    if unknown:
        print(f"hrc bench crossings: unknown controller(s) {unknown}", file=sys.stderr)
        return 2
    if args.count < 1:
        print("hrc bench crossings: --count must be ≥ 1", file=sys.stderr)
        return 2
    # one label per (controller, shield mode): "nmpc" (shield off), "nmpc@tracked", …
    args.controllers = [
        c if m == "off" else f"{c}@{m}" for m in args.shield for c in args.controllers
    ]
    t0 = time.perf_counter()

    def progress(i: int, n: int, label: str) -> None:
        width = 30
        k = int(width * i / n)
        sys.stderr.write(
            f"\r[{'#' * k}{'.' * (width - k)}] {i}/{n} {time.perf_counter() - t0:6.1f}s "
            f"{label[:44]:44s}"
        )
        sys.stderr.flush()

    cache = Path(args.dir) if args.dir else None
    # --perception: per controller the exact obstacles, the exact ones with the perceived
    # model age, and the perceived person (all with the shield in tracked mode).
    variants: list[tuple[str, dict[str, Any]]] = [("", {})]
    if args.perception:
        from hrc_avoidance.shield import ShieldParams
        from hrc_sim.perceived import NEW_TRACK_S, CameraFamily, CellCameras

        sp = ShieldParams(mode="tracked", new_track_s=NEW_TRACK_S)
        family = CameraFamily() if args.single_camera else CellCameras()
        variants = [("/exact", {"shield": sp}),
                    ("/exact+age", {"shield": sp, "obstacles": "delayed"}),
                    ("/perceived", {"shield": sp, "obstacles": "perceived",
                                    "camera_family": family})]  # fmt: skip
        if args.no_age:
            variants = [v for v in variants if v[0] != "/exact+age"]
    labels = [c + v for c in args.controllers for v, _ in variants]
    all_rows: list[dict[str, Any]] = []
    results: list[dict[str, Any]] = []
    per_seed: dict[str, Any] = {}
    for seed in args.seed:
        files = scenario_files(seed, args.count, cache, through_table=args.through_table)
        feas = {}
        if args.feasibility:
            for i, f in enumerate(files):
                feas[f.name] = escape_bound(f)
                progress(i + 1, len(files), f"escape bound {f.name}")
            sys.stderr.write("\n")
        rows = []
        for v, opts in variants:
            for r in run_crossings(files, args.controllers, workers=args.workers,
                                   progress=progress, **opts):  # fmt: skip
                r["controller"] += v
                rows.append(r)
        sys.stderr.write("\n")
        escapes: dict[str, dict[str, Any]] = {}
        if args.escape:  # the files some run collided on: physics or the controller's?
            hit = sorted({r["file"] for r in rows if r["min_separation_m"] < 0})
            by_name = {f.name: f for f in files}
            for i, name in enumerate(hit):
                escapes[name] = escape_search(by_name[name])
                progress(i + 1, len(hit), f"escape search {name}")
            sys.stderr.write("\n")
        for r in rows:
            r["seed"] = seed
            r.update(feas.get(r["file"], {}))
            if r["file"] in escapes:
                r["escape"] = escapes[r["file"]]
        all_rows.extend(rows)
        per_seed[str(seed)] = {}
        print(f"\nseed {seed}: {len(files)} scenarios")
        if feas:
            n_inf = sum(not v["feasible"] for v in feas.values())
            print(
                f"  escape infeasible by the bound: {n_inf} ({', '.join(k for k, v in feas.items() if not v['feasible']) or '—'})"
            )
        if args.escape:
            ok = [k for k, v in escapes.items() if v["escapable"]]
            none = [k for k, v in escapes.items() if not v["escapable"]]
            print(f"  escape search on the {len(escapes)} file(s) with a collision: {len(ok)} "
                  f"escapable, no escape found on {len(none)} ({', '.join(none) or '—'})")  # fmt: skip
        print(HEADER)
        for c in labels:
            cr = [r for r in rows if r["controller"] == c]
            s = summarize(cr)
            sp = splits(cr)
            per_seed[str(seed)][c] = {"all": s, "splits": sp}
            print(f"{c:26s}{_fmt(s)}")
            for k, v in sp.items():
                print(f"  {k:24s}{_fmt(v)}")
            results.append(
                {
                    "name": f"crossings/seed{seed}/{c}",
                    "median_s": s["step_p50_s"],
                    "p99_s": s["step_p99_s"],
                    **{k: v for k, v in s.items() if k not in ("step_p50_s", "step_p99_s")},
                    "splits": sp,
                }
            )
    print("\nall seeds")
    print(HEADER)
    for c in labels:
        s = summarize([r for r in all_rows if r["controller"] == c])
        print(f"{c:26s}{_fmt(s)}")
    budget = perception_report([r for r in all_rows if "budget" in r])
    if budget:
        print("\nperception in the loop (all seeds):")
        for k, v in budget.items():
            print(f"  {k:44s} {v}")
    print("\nworst cases (separation mm, goal, final error mm, joint nearest its limit):")
    worst: dict[str, list[dict[str, Any]]] = {}
    for c in labels:
        cr = sorted(
            (r for r in all_rows if r["controller"] == c),
            key=lambda r: (r["min_separation_m"], r["reached"]),
        )
        bad = [r for r in cr if r["min_separation_m"] < 0][: args.worst]
        unreached = [r for r in cr if not r["reached"]][: args.worst]
        worst[c] = [_brief(r) for r in bad + [u for u in unreached if u not in bad]]
        for r in worst[c]:
            print(
                f"  {c:8s} {r['file']:26s} {r['min_separation_mm']:7.1f} mm at {r['min_time_s']:.2f}s "
                f"{'reached' if r['reached'] else 'NOT reached':11s} err {r['position_error_mm']:6.1f} "
                f"j{r['final_joint_at_limit']} {r['final_min_joint_margin_deg']:5.1f}° "
                f"v {r['max_speed_m_s']:.2f} n {r['n_spheres']} {'plane' if r['plane'] else ''}"
                + ({True: " escapable", False: " no escape found"}.get(r["escapable"], ""))
            )
    wall = time.perf_counter() - t0
    write_report(
        results,
        args.json,
        bench="crossings",
        seeds=list(args.seed),
        count=args.count,
        controllers=labels,
        per_seed=per_seed,
        perception=budget,
        worst=worst,
        runs=[{k: v for k, v in r.items() if k != "step_times_s"} for r in all_rows],
        wall_time_s=wall,
    )
    if args.json:
        print(f"wrote {args.json}")
    print(f"{len(all_rows)} runs in {wall:.0f} s")
    return 0 if all(r["limit_violations"] == 0 for r in all_rows) else 1


def perception_report(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Frames, drops, perception time and the closest-approach error budget (median, p5/p95)."""
    if not rows:
        return {}
    out: dict[str, Any] = {
        "runs": len(rows),
        "frames": int(sum(r["frames"] for r in rows)),
        "frames later than the lag": int(sum(r["late"] for r in rows)),
        "models missed (measured timing)": int(sum(r["missed"] for r in rows)),
        "frames perception rejected": int(sum(r["failed"] for r in rows)),
        "models dropped by the gates": int(sum(r["model_drops"] for r in rows)),
        "perception p50 / max p99 ms": (
            round(1e3 * float(np.median([r["perception_p50_s"] for r in rows])), 1),
            round(1e3 * float(np.max([r["perception_p99_s"] for r in rows])), 1),
        ),
    }
    for key in ("true", "seen", "latency", "velocity", "surface", "shield_margin", "age"):
        v = np.array([r["budget"].get(key, np.nan) for r in rows], dtype=float) * 1e3
        v = v[np.isfinite(v)]
        if v.size:
            unit = "ms" if key == "age" else "mm"
            out[f"closest approach {key} {unit} (median, p5, p95)"] = tuple(
                round(float(x), 1) for x in (np.median(v), *np.percentile(v, [5, 95]))
            )
    return out


def _brief(r: dict[str, Any]) -> dict[str, Any]:
    return {
        "file": r["file"],
        "seed": r.get("seed"),
        "min_separation_mm": 1e3 * r["min_separation_m"],
        "min_time_s": r["min_time_s"],
        "reached": r["reached"],
        "position_error_mm": 1e3 * r["position_error_m"],
        "final_joint_at_limit": r["final_joint_at_limit"],
        "final_min_joint_margin_deg": math.degrees(r["final_min_joint_margin_rad"]),
        "max_speed_m_s": r["max_speed_m_s"],
        "n_spheres": r["n_spheres"],
        "plane": r["plane"],
        "feasible": r.get("feasible"),
        "escapable": r["escape"]["escapable"] if "escape" in r else None,
    }


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``bench crossings``."""
    p = sub.add_parser("crossings", help="controllers on random crossing scenarios (per seed)")
    p.add_argument("--seed", type=int, nargs="+", default=[0], help="generator seed(s)")
    p.add_argument("--count", type=int, default=100, help="scenarios per seed")
    p.add_argument(
        "--controllers",
        nargs="+",
        default=list(CONTROLLERS),
        help="names, or NAME:key=value,... for a parameter variant (e.g. clikfr:recovery=false)",
    )
    p.add_argument("--json", help="write the report here")
    p.add_argument("--dir", help="scenario cache (default out/crossings)")
    p.add_argument("--through-table", action="store_true",
                   help="family 1: spheres may pass through the table top (no rule (e); the "
                   "figures before 2026-12-17 10:00 UTC)")  # fmt: skip
    p.add_argument("--workers", type=int, default=MAX_WORKERS, help="processes (≤ 2)")
    p.add_argument("--worst", type=int, default=5, help="worst cases listed per controller")
    p.add_argument(
        "--feasibility", action="store_true", help="also classify by the escape-feasibility bound"
    )
    p.add_argument(
        "--escape", action="store_true",
        help="search the files with a collision for an escape with the future known "
        "(hrc_sim.escape: a verified trajectory within the limits, or none found)",
    )  # fmt: skip
    p.add_argument(
        "--perception",
        action="store_true",
        help="also run through the synthetic camera and perception (hrc_sim.perceived), "
        "scored against the true body; every row then uses the shield in tracked mode",
    )
    p.add_argument(
        "--no-age",
        action="store_true",
        help="--perception without the exact+age rows (the exact obstacles 30 ms old)",
    )
    p.add_argument(
        "--single-camera",
        action="store_true",
        help="--perception with the one behind-beside mount (CameraFamily) instead of the cell's "
        "three fused cameras (CellCameras)",
    )
    p.add_argument("--shield", nargs="+", choices=("off", "tracked", "worst_case"), default=["off"],
                   help="safety shield mode(s); each controller runs in each (cwm: runs with a "
                   "contact while the arm moves; stop s: median time stopped)")  # fmt: skip
    p.set_defaults(func=_bench)
