"""``hrc bench nmpc``: NMPC solve time per step (N = 4, 9, 15) and the obstacle-speed sweep.

Timing: elfin5, τ_d = 2, a 0.63 m tool line in 2 s, 8 spheres (a forearm-and-hand chain
reaching across the path at 0.3 m/s for 1.3 s, then back) + a torso plane, closed loop with hrc_sim's
DelayedArm; the per-step number is the controller's solve time (QP data + QP), and the
whole ``step()`` is reported beside it. Goal at N = 9: ≤ 5 ms p50, ≤ 15 ms p99 (thesis:
1.9 s per step in MATLAB).

Sweep: ``elfin5_dynamic_headon`` at τ_d = 2 for increasing sphere speeds, NMPC beside
CLIKFR (min separation at and between samples, normalized time, fallbacks per kind),
``--repeats`` times (the table keeps the worst run per speed), plus the thesis's NMPC rows.
The NMPC times its budget on the thread's CPU clock by default here (``--budget-clock``),
as offline runs do; ``--budget-ms 2`` shows the fallback chain at a deliberately tight
budget.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from hrc_bringup.bench import print_table, stats, write_report

GROUP = "bench"

DEFAULT_SPEEDS_MM_S = (20, 60, 100, 150, 200, 300, 500, 750, 1000, 1500, 2000, 2500, 3000)
FALLBACK_KINDS = ("shifted_plan", "clikfr", "brake")
SUBSTEPS = 10  # interpolation points per sample for the between-sample minimum
THESIS_ROWS = ("planar3_dynamic_sphere_nmpc", "elfin5_dynamic_sphere_nmpc")


def _timing_world(seed: int) -> tuple[Any, Any, np.ndarray, Any]:
    """Robot, reference, start q and an obstacle function t → HumanModel (8 spheres + plane)."""
    from hrc_kinematics.transforms import homogeneous, rpy_to_matrix

    from hrc_kinematics import HumanModel, LinePoseReference, Plane, load_robot

    robot = load_robot("elfin5")
    T0 = homogeneous(rpy_to_matrix([np.pi, 0, 0]), [-0.45, -0.2, 0.3])
    T1 = homogeneous(rpy_to_matrix([np.pi, 0, 0]), [0.1, -0.5, 0.3])
    q0 = robot.ik(T0).q
    ref = LinePoseReference(T0, T1, 2.0)
    rng = np.random.default_rng(seed)
    mid = ref.sample(1.0).pose[:3, 3]
    # forearm + hand: 8 spheres on a 0.45 m segment, crossing the path from +x at 0.3 m/s
    along = np.linspace(0.0, 0.45, 8)[:, None] * np.array([0.0, -1.0, 0.3]) / np.hypot(1.0, 0.3)
    c0 = mid + np.array([0.35, 0.1, 0.05]) + along + rng.normal(0, 0.02, (8, 3))
    v = np.tile([-0.3, 0.0, 0.0], (8, 1))
    radii = np.linspace(0.06, 0.045, 8)
    torso = Plane(normal=np.array([-1.0, 0.0, 0.0]), offset=0.45)  # x ≤ 0.45 m is the robot side

    def obstacles(t: float) -> Any:  # reach in for 1.3 s, then pull back
        reach = min(t, 1.3)
        back = max(t - 1.3, 0.0)
        vel = v if t < 1.3 else -v
        c = c0 + v * reach - v * back
        return HumanModel(centers=c, radii=radii, velocities=vel, planes=(torso,), stamp=t)

    return robot, ref, q0, obstacles


def _time_horizon(
    horizon: int,
    steps: int,
    codegen: bool,
    delay: int,
    qp_solver: str = "daqp",
    nmpc_params: dict[str, Any] | None = None,
    coarse_steps: int | None = None,
) -> dict[str, Any]:
    from hrc_avoidance.nmpc import NmpcController, NmpcParams

    coarse = NmpcParams().coarse_steps if coarse_steps is None else coarse_steps

    t_build = time.perf_counter()
    robot = _timing_world(0)[0]
    prm = NmpcParams(
        horizon=horizon,
        delay_steps=delay,
        codegen=codegen,
        qp_solver=qp_solver,
        coarse_steps=coarse,
        **(nmpc_params or {}),
    )
    ctrl = NmpcController(robot, prm)
    build_s = time.perf_counter() - t_build
    solve, step_s, fb_s, d_min, fallbacks, episodes = [], [], [], np.inf, 0, 0
    while len(solve) < steps:
        for cmd, dt in _episode(ctrl, episodes, delay):
            step_s.append(dt)
            solve.append(cmd.solve_time_s)
            if cmd.info["fallback"]:
                fb_s.append(cmd.info["fallback_time_s"])
            d_min = min(d_min, cmd.min_distance)
        fallbacks += ctrl.fallbacks
        episodes += 1
    solve, step_s = solve[:steps], step_s[:steps]
    row = stats(
        solve,
        f"elfin5.nmpc_solve.N{horizon}"
        + (f"+{coarse}x{prm.coarse_factor}" if coarse else "")
        + ("" if qp_solver == "daqp" else f".{qp_solver}"),
        horizon=horizon,
        coarse_steps=coarse,
        coarse_factor=prm.coarse_factor,
        delay_steps=delay,
        spheres=8,
        planes=1,
        codegen=ctrl.problem.codegen_used,
        qp_solver=ctrl.params.qp_solver,
        build_s=build_s,
        step_median_s=float(np.median(step_s)),
        step_p99_s=float(np.percentile(step_s, 99)),
        step_max_s=float(np.max(step_s)),
        fallbacks=fallbacks,
        fallback_p50_s=float(np.median(fb_s)) if fb_s else None,
        budget_clock=ctrl.params.budget_clock,
        min_distance_m=float(d_min),
        episodes=episodes,
    )
    if horizon == 9 and coarse == NmpcParams().coarse_steps:  # the default controller
        row.update(goal_median_s=5e-3, goal_p99_s=15e-3)
        row["meets_goal"] = row["median_s"] <= 5e-3 and row["p99_s"] <= 15e-3
    return row


def _time_guarded(steps: int, delay: int) -> dict[str, Any]:
    """The whole step of ``nmpc`` as shipped (under the predictive guard), same world.

    The solve above plus the guard's plan check and rollouts.
    """
    from hrc_avoidance.controllers import make_controller

    robot = _timing_world(0)[0]
    ctrl = make_controller("nmpc", robot, {"recovery": False}, period=1 / 30, delay_samples=delay)
    step_s: list[float] = []
    picks: dict[str, int] = {}
    rollouts, episodes = 0, 0
    while len(step_s) < steps:
        step_s += [dt for _, dt in _episode(ctrl, episodes, delay)]
        rollouts += int(getattr(ctrl, "rollouts", 0))  # alternatives; reset per episode
        for name, k in getattr(ctrl, "picks", {}).items():
            picks[name] = picks.get(name, 0) + k
        episodes += 1
    row = stats(step_s[:steps], "elfin5.nmpc_guarded_step", spheres=8, planes=1,
                delay_steps=delay, episodes=episodes, rollouts_per_step=rollouts / len(step_s),
                guard_picks=picks)  # fmt: skip
    return row


def _episode(ctrl: Any, k: int, delay: int) -> list[tuple[Any, float]]:
    """(command, step time) of one 2.7 s run of ``ctrl`` in timing world ``k``, from a reset."""
    from hrc_sim.arm import ArmLimits, DelayedArm

    robot, ref, q0, obstacles = _timing_world(k)
    arm = DelayedArm(q0, ArmLimits.from_robot(robot), period=ctrl.period, delay=delay)
    ctrl.reset(arm.state)
    out = []
    for _ in range(round(2.7 / ctrl.period)):
        st = arm.state
        t0 = time.perf_counter()
        cmd = ctrl.step(st, obstacles(st.t), ref)
        out.append((cmd, time.perf_counter() - t0))
        arm.step(cmd.q)
    return out


def _run(
    scenario: Any, controller: str, nmpc_params: dict[str, Any] | None = None
) -> dict[str, Any]:
    from hrc_avoidance.controllers import make_controller
    from hrc_sim.runner import arm_limits, between_samples_min_distance, run_scenario

    from hrc_kinematics import load_robot

    robot = load_robot(scenario.robot)
    params = dict(scenario.controllers.get(controller, {}))
    params["joint_limits"] = arm_limits(robot, scenario)
    if controller == "nmpc":
        params.update(nmpc_params or {})
    ctrl = make_controller(
        controller, robot, params, period=scenario.period_s, delay_samples=scenario.delay_samples
    )
    res = run_scenario(scenario, ctrl, robot=robot)
    m = res.metrics.to_dict()
    m["controller"] = controller
    m["fallbacks"] = int(getattr(ctrl, "fallbacks", 0))
    counts = getattr(ctrl, "fallback_counts", {})
    m["fallback_counts"] = {k: int(counts.get(k, 0)) for k in FALLBACK_KINDS}
    m["min_distance_substep_m"] = between_samples_min_distance(res, SUBSTEPS)
    return m


def _sweep(
    name: str,
    speeds: list[float],
    delay: int,
    controllers: list[str],
    nmpc_params: dict[str, Any] | None = None,
    repeat: int = 0,
) -> list[dict[str, Any]]:
    from hrc_sim.scenarios import load_scenario

    base = load_scenario(name)
    rows = []
    for v in speeds:
        sc = base.with_overrides(speed_mm_s=float(v), delay_samples=delay)
        for c in controllers:
            m = _run(sc, c, nmpc_params)
            rows.append(
                {
                    "repeat": repeat,
                    "scenario": name,
                    "controller": c,
                    "speed_mm_s": float(v),
                    "delay_samples": delay,
                    "min_distance_mm": m["min_distance_m"] * 1e3,
                    "min_distance_substep_mm": m["min_distance_substep_m"] * 1e3,
                    "reached": m["reached"],
                    "normalized_time": m["normalized_time"],
                    "fallbacks": m["fallbacks"],
                    **{f"fallbacks_{k}": m["fallback_counts"][k] for k in FALLBACK_KINDS},
                    "step_p50_ms": m["step_time_p50_s"] * 1e3,
                    "step_p99_ms": m["step_time_p99_s"] * 1e3,
                    "limit_violations": m["limit_violations"],
                }
            )
            print(_fmt(rows[-1]), flush=True)
    return rows


def _fmt(r: dict[str, Any]) -> str:
    nt = "—" if r["normalized_time"] is None else f"{r['normalized_time']:.2f}"
    return (
        f"{r['scenario']:<28} {r['controller']:<7} v={r['speed_mm_s']:6.0f} mm/s  "
        f"d_min={r['min_distance_mm']:7.1f} mm (between samples "
        f"{r['min_distance_substep_mm']:7.1f})  t_norm={nt:>5}  fallbacks={r['fallbacks']:3d} "
        f"({'/'.join(str(r.get(f'fallbacks_{k}', 0)) for k in FALLBACK_KINDS)})  "
        f"step p50={r['step_p50_ms']:.2f} ms p99={r['step_p99_ms']:.2f} ms"
    )


def _worst_over_repeats(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (controller, speed): min separations, max normalized time and fallbacks over runs."""
    out: dict[tuple[str, float], dict[str, Any]] = {}
    for r in rows:
        key = (r["controller"], r["speed_mm_s"])
        if key not in out:
            out[key] = {**r, "repeats": 1}
            out[key].pop("repeat", None)
            continue
        w = out[key]
        w["repeats"] += 1
        for k in ("min_distance_mm", "min_distance_substep_mm"):
            w[k] = min(w[k], r[k])
        w["reached"] = w["reached"] and r["reached"]
        if r["normalized_time"] is None or w["normalized_time"] is None:
            w["normalized_time"] = None
        else:
            w["normalized_time"] = max(w["normalized_time"], r["normalized_time"])
        for k in ("fallbacks", *(f"fallbacks_{k}" for k in FALLBACK_KINDS)):
            w[k] = max(w[k], r[k])
        for k in ("step_p50_ms", "step_p99_ms", "limit_violations"):
            w[k] = max(w[k], r[k])
    return list(out.values())


def _highest_safe(rows: list[dict[str, Any]], controller: str) -> float | None:
    """Highest swept speed up to which every run kept min separation ≥ 0 (also between samples)."""
    best = None
    for r in sorted(
        (r for r in rows if r["controller"] == controller), key=lambda r: r["speed_mm_s"]
    ):
        if min(r["min_distance_mm"], r["min_distance_substep_mm"]) < 0.0:
            break
        best = r["speed_mm_s"]
    return best


def _thesis_rows(
    names: list[str], nmpc_params: dict[str, Any] | None = None
) -> list[dict[str, Any]]:
    from hrc_sim.scenarios import load_scenario

    out = []
    for name in names:
        sc = load_scenario(name)
        m = _run(sc, "nmpc", nmpc_params)
        out.append(
            {
                "scenario": name,
                "controller": "nmpc",
                "speed_mm_s": sc.speed_mm_s,
                "delay_samples": sc.delay_samples,
                "horizon": sc.controllers.get("nmpc", {}).get("horizon"),
                "pose_weights": sc.controllers.get("nmpc", {}).get("pose_weights"),
                "min_distance_mm": m["min_distance_m"] * 1e3,
                "min_distance_substep_mm": m["min_distance_substep_m"] * 1e3,
                "reached": m["reached"],
                "normalized_time": m["normalized_time"],
                "compute_time_s": m["compute_time_s"],
                "step_p50_ms": m["step_time_p50_s"] * 1e3,
                "step_p99_ms": m["step_time_p99_s"] * 1e3,
                "position_error_mm": m["position_error_m"] * 1e3,
                "orientation_error_deg": float(np.degrees(m["orientation_error_rad"])),
                "fallbacks": m["fallbacks"],
                "thesis": m["reference"],
            }
        )
        print(_fmt(out[-1]) + f"  compute={m['compute_time_s']:.2f} s", flush=True)
    return out


def run(args: argparse.Namespace) -> int:
    """Time the NMPC per horizon, then run the sweep and the thesis rows; write JSON."""
    nmpc_params: dict[str, Any] = {"budget_clock": args.budget_clock}
    if args.budget_ms is not None:
        nmpc_params["time_budget_s"] = args.budget_ms * 1e-3
    rows = [
        _time_horizon(
            N, args.steps, not args.no_codegen, args.delay, args.qp_solver, nmpc_params, c
        )
        for c in args.coarse_steps or [None]
        for N in args.horizons
    ]
    rows.append(_time_guarded(args.steps, args.delay))
    print_table(rows)
    g = rows[-1]
    print(f"nmpc as shipped (under the predictive guard): whole step p50 {g['median_s'] * 1e3:.2f} "
          f"ms, p99 {g['p99_s'] * 1e3:.2f} ms, {g['rollouts_per_step']:.2f} alternative rollouts per step")  # fmt: skip
    for r in rows[:-1]:
        print(
            f"N={r['horizon']:2d}+{r['coarse_steps']}: solve p50 {r['median_s'] * 1e3:.2f} ms, p99 {r['p99_s'] * 1e3:.2f} ms, "
            f"max {r['max_s'] * 1e3:.2f} ms; whole step p50 {r['step_median_s'] * 1e3:.2f} ms; "
            f"fallbacks {r['fallbacks']}; min distance {r['min_distance_m'] * 1e3:.1f} mm"
        )
    meta: dict[str, Any] = {"benchmark": "nmpc", "nmpc_params": nmpc_params}
    if not args.timing_only:
        runs: list[dict[str, Any]] = []
        for i in range(args.repeats):
            ctrls = args.controllers if i == 0 else [c for c in args.controllers if c == "nmpc"]
            runs += _sweep(args.scenario, args.speeds, args.delay, ctrls, nmpc_params, i)
        sweep = _worst_over_repeats(runs)
        meta["sweep_runs"] = runs
        meta["sweep"] = sweep
        meta["highest_safe_speed_mm_s"] = {c: _highest_safe(sweep, c) for c in args.controllers}
        print(
            f"worst of {args.repeats} run(s) per speed (NMPC; CLIKFR is deterministic, run once):"
        )
        for r in sorted(sweep, key=lambda r: (r["controller"], r["speed_mm_s"])):
            print(_fmt(r))
        print(f"highest swept speed with min separation ≥ 0: {meta['highest_safe_speed_mm_s']}")
        if not args.no_thesis_rows:
            meta["thesis_rows"] = _thesis_rows(list(THESIS_ROWS), nmpc_params)
    write_report(rows, args.json, **meta)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hrc bench nmpc``."""
    p = subparsers.add_parser(
        "nmpc", help="NMPC solve time per step (N = 4, 9, 15) and the obstacle-speed sweep"
    )
    p.add_argument("--json", metavar="FILE", default=None, help="write the JSON report here")
    p.add_argument("--steps", type=int, default=300, help="timed control steps per horizon")
    p.add_argument("--horizons", type=int, nargs="+", default=[4, 9, 15])
    p.add_argument("--delay", type=int, default=2, help="τ_d in samples (default 2)")
    p.add_argument(
        "--coarse-steps",
        type=int,
        nargs="+",
        default=None,
        help="NmpcParams.coarse_steps to time (default: the default; e.g. 0 4 for a baseline)",
    )
    p.add_argument("--qp-solver", default="daqp", choices=["daqp", "qpoases"])
    p.add_argument("--no-codegen", action="store_true", help="CasADi VM instead of compiled C")
    p.add_argument("--timing-only", action="store_true", help="skip the sweep and thesis rows")
    p.add_argument("--no-thesis-rows", action="store_true", help="skip the thesis NMPC rows")
    p.add_argument("--repeats", type=int, default=1, help="NMPC sweep runs (worst kept)")
    p.add_argument(
        "--controllers", nargs="+", default=["nmpc", "clikfr"], choices=["nmpc", "clikfr"]
    )
    p.add_argument(
        "--budget-clock",
        default="thread",
        choices=["wall", "thread"],
        help="NMPC budget clock (default thread: CPU time of the solving thread, as offline)",
    )
    p.add_argument(
        "--budget-ms", type=float, default=None, help="NMPC solve budget (default: the period)"
    )
    p.add_argument("--scenario", default="elfin5_dynamic_headon", help="sweep scenario")
    p.add_argument(
        "--speeds", type=float, nargs="+", default=list(DEFAULT_SPEEDS_MM_S), help="mm/s"
    )
    p.set_defaults(func=run)
