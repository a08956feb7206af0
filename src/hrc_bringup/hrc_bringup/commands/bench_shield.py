"""``hrc bench shield``: the safety shield's work per control period on elfin5 (goal p99 ≤ 0.2 ms).

The check rows are timed twice: wall time (what the loop waits, preemption included: on a
shared, loaded machine its p99 is the scheduler's) and this thread's CPU time (the work
itself; the goal is judged on it, beside the wall-time figures and the baseline's).

Inputs: 8 spheres + 1 plane, τ_d = 2 commands in flight plus the lag history, the arm at
speed (every joint at 70 % of v_max, so the braking part is long), both modes. Baseline in
the same run: ``robot.state(q)`` (one FK + Jacobian + capsules, called from Python).

* ``shield_check_*``: one ``Shield.check`` of a candidate (the full minimum);
* ``shield_period_evading_*``: the loop's period when the controller's command fails and
  every evasive proposal fails too (``Shield.decide``, what ``AvoidanceLoop.tick`` calls:
  clamp, the failed check, the repel gradient, three proposals each clamped and checked,
  stopping at their first failing point): the people are grown until this holds with the
  proposals failing as late along their paths as found (an upper bound of the period);
* ``shield_period_evaded_*``: the same where a proposal is verified (the latest proposal
  found, then the most path points checked: the largest such period found).

The period rows repeat one period; as in the loop, the history's newest row is new to the
shield each time (its other rows' kinematics is known from the period before).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from hrc_bringup.bench import print_table, stats, time_calls, write_report

GROUP = "bench"

GOAL_P99_S = 2e-4
NOW = 0.02  # the period's time; the models are stamped 0


def _cpu_times(fn, n: int, warmup: int = 200, setup=None) -> list[float]:  # type: ignore[no-untyped-def]
    """``n`` samples of this thread's CPU time per call (s), after ``warmup`` calls.

    ``setup``: called (untimed) before every call.
    """
    for _ in range(warmup):
        fn()
    clock = time.thread_time
    out = []
    for _ in range(n):
        if setup is not None:
            setup()
        t0 = clock()
        fn()
        out.append(clock() - t0)
    return out


def composed_period(sh: Any, want: Any, q_last: Any, v_last: Any, hist: Any, model: Any):  # type: ignore[no-untyped-def]
    """The loop's shield period from the public pieces, as the loop composed it before.

    Clamp → check → the proposals, each clamped and checked with ``stop_below=0``; returns
    (verified, proposal index or −1, the path point each proposal stopped at).
    """
    from hrc_avoidance.shield import ShieldMode
    from hrc_kinematics.limits import clamp_command

    lim, T = sh.limits, sh.period
    q, v = clamp_command(want, q_last, v_last, lim, T)
    if sh.check(NOW, hist, q, v, model).verified:
        return True, -1, []
    t_model = NOW + (sh.delay + 1) * T if sh.params.mode == ShieldMode.TRACKED else None
    stops = []
    for i, vel in enumerate(sh.evasive_velocities(q_last, v_last, v, model, t_model)):
        qe, ve = clamp_command(q_last + vel * T, q_last, v_last, lim, T)
        verdict = sh.check(NOW, hist, qe, ve, model, stop_below=0.0)
        stops.append(verdict.point)
        if verdict.verified:
            return True, i, stops
    return False, -1, stops


def grown(model: Any, by: float) -> Any:
    """``model`` with every sphere radius grown and every plane moved toward the arm by ``by``."""
    from hrc_kinematics.obstacles import HumanModel, Plane

    return HumanModel(centers=model.centers, radii=model.radii + by, velocities=model.velocities,
                      planes=tuple(Plane(p.normal, p.offset - by) for p in model.planes),
                      stamp=model.stamp)  # fmt: skip


def scenarios(robot: Any, mode: str, seed: int) -> dict[str, Any]:
    """The arm at 70 % of v_max and the people of every row (see the module docstring)."""
    from hrc_avoidance.shield import Shield, ShieldParams
    from hrc_kinematics.limits import clamp_command
    from hrc_kinematics.obstacles import HumanModel, Plane

    lim, T = robot.limits, 1 / 30
    rng = np.random.default_rng(seed)
    q = np.array([-0.852, -0.3, 1.334, 0.0, 1.508, 0.719])
    v_goal = 0.7 * lim.velocity * np.sign(rng.normal(size=6))
    v = np.zeros(6)
    sent = []
    for _ in range(40):  # accelerate within the limits to 70 % of v_max
        q, v = clamp_command(q + v_goal * T, q, v, lim, T)
        sent.append(q)
    tool = robot.fk(q)[:3, 3]
    model = HumanModel(centers=tool + rng.uniform(-0.6, 0.6, (8, 3)), radii=np.full(8, 0.08),
                       velocities=rng.normal(0, 0.5, (8, 3)),
                       planes=(Plane(np.array([-1.0, 0.0, 0.0]), float(tool[0]) + 0.8),), stamp=0.0)  # fmt: skip
    sh = Shield(robot, lim, T, 2, ShieldParams(mode=mode))
    out: dict[str, Any] = {"shield": sh, "check": (sent[-sh.sent_needed - 1 : -1], q, v, model)}
    # the periods: the last command (q, v) sent, the controller wants to go on at v
    hist = np.array(sent[-sh.sent_needed :])
    want = q + v * T
    # a person ahead of the tool's motion (beyond the worst-case growth in that mode), 8
    # spheres within 0.2 m, walking at it, a torso plane behind them; a few people are drawn
    # until both periods are found
    ahead = robot.fk(q + v * T)[:3, 3] - tool
    ahead /= np.linalg.norm(ahead)
    d = 1.5 if mode == "tracked" else 2.5
    evading, evaded = None, None
    for _ in range(8):
        if evading is not None and evaded is not None:
            break
        far = HumanModel(centers=tool + d * ahead + rng.uniform(-0.2, 0.2, (8, 3)),
                         radii=np.zeros(8), velocities=-0.3 * ahead + rng.normal(0, 0.1, (8, 3)),
                         planes=(Plane(-ahead, float(ahead @ tool) + d + 0.3),), stamp=0.0)  # fmt: skip
        coarse = np.linspace(0.0, d, 301)  # then 0.5 mm steps from where the candidate fails
        first = next((b for b in coarse if not sh.check(NOW, hist, *clamp_command(
            want, q, v, lim, T), grown(far, float(b))).verified), 0.0)  # fmt: skip
        for by in np.concatenate([coarse, first - 0.01 + np.arange(0, 0.1, 5e-4)]):
            m = grown(far, float(by))
            ok, which, stops = composed_period(sh, want, q, v, hist, m)
            if not ok and len(stops) == 3 and (evading is None or sum(stops) > evading[1]):
                evading = (m, sum(stops), stops)
            if ok and which >= 0 and (evaded is None or (which, sum(stops)) > evaded[1]):
                evaded = (m, (which, sum(stops)), stops)
    for name, found in (("evading", evading), ("evaded", evaded)):
        if found is not None:
            out[name] = (want, q, v, hist, found[0], found[2])
    return out


def run(args: argparse.Namespace) -> int:
    """Time the check and the evading periods in both modes and write the JSON report."""
    from hrc_kinematics import load_robot

    robot = load_robot("elfin5")
    rows = []
    for mode in ("tracked", "worst_case"):
        sc = scenarios(robot, mode, args.seed)
        sh = sc["shield"]
        hist, q, v, model = sc["check"]
        verdict = sh.check(NOW, hist, q, v, model)

        def check(sh=sh, hist=hist, q=q, v=v, model=model) -> None:  # type: ignore[no-untyped-def]
            sh.check(NOW, hist, q, v, model)

        row = time_calls(check, args.n,
                         f"elfin5.shield_check_{mode}", warmup=200, spheres=8, planes=1,
                         path_points=int(sh.path(hist, q, v).shape[0]),
                         verified=verdict.verified)  # fmt: skip
        cpu = _cpu_times(check, args.n)
        row["goal_p99_s"] = GOAL_P99_S
        cpu_row = stats(cpu, f"elfin5.shield_check_{mode} (thread CPU)", goal_p99_s=GOAL_P99_S)
        cpu_row["meets_goal"] = cpu_row["p99_s"] <= GOAL_P99_S
        rows += [row, cpu_row]
        for name in ("evading", "evaded"):
            if name not in sc:
                print(f"{mode}: no {name} period found for seed {args.seed}")
                continue
            want, ql, vl, hist_p, m, stops = sc[name]
            res = sh.decide(NOW, want, ql, vl, hist_p, m)
            assert res.evaded == (name == "evaded") and res.verdict.verified == res.evaded

            def period(sh=sh, want=want, ql=ql, vl=vl, hist_p=hist_p, m=m) -> None:  # type: ignore[no-untyped-def]
                sh.decide(NOW, want, ql, vl, hist_p, m)

            def forget(sh=sh) -> None:  # type: ignore[no-untyped-def]
                # as in the loop: the history's newest row (the braking command sent after a
                # failed period) was never checked, so its kinematics is not known yet
                sh._fk_keys[-2] = np.nan

            ev_row = stats(_cpu_times(period, args.n, setup=forget),
                           f"elfin5.shield_period_{name}_{mode} (thread CPU)",
                           goal_p99_s=GOAL_P99_S, proposals=len(stops),
                           proposal_stop_points=stops,
                           path_points=int(sh.path(hist_p, res.q, res.v).shape[0]))  # fmt: skip
            ev_row["meets_goal"] = ev_row["p99_s"] <= GOAL_P99_S
            rows.append(ev_row)
    rows.append(time_calls(lambda: robot.state(q), args.n, "elfin5.state (baseline)", warmup=200))
    write_report(rows, args.json, benchmark="shield")
    print_table(rows)
    ok = all(r.get("meets_goal", True) for r in rows)
    print(f"shield p99 per period (thread CPU) {'≤' if ok else '>'} 0.2 ms (goal)")
    return 0 if ok else 1


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hrc bench shield``."""
    p = subparsers.add_parser("shield", help="safety-shield work per period (8 spheres + plane)")
    p.add_argument("--json", metavar="FILE", default=None, help="write the JSON report here")
    p.add_argument("--n", type=int, default=5000, help="timed calls per row")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=run)
