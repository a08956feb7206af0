"""``hrc bench shield``: one safety-shield check per control period on elfin5 (goal p99 ≤ 0.2 ms).

Each mode is timed twice: wall time (what the loop waits, preemption included: on a shared,
loaded machine its p99 is the scheduler's) and this thread's CPU time (the work itself; the
goal is judged on it, beside the wall-time figures and the baseline's).

Inputs per check: 8 spheres + 1 plane, τ_d = 2 commands in flight plus the lag history, a
candidate at speed (every joint at 70 % of v_max, so the braking part is long), both modes.
Baseline in the same run: ``robot.state(q)`` (one FK + Jacobian + capsules), the kernel the
check calls once per path point.

``shield_period_evading_*``: the worst period with evasion on (the loop's ``_evade``): the
failed check, the evasive proposals (one separation + Jacobian) and every proposal clamped and
checked in full (no early stop: an upper bound on what the loop spends when all fail).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hrc_bringup.bench import print_table, stats, time_calls, write_report

GROUP = "bench"

GOAL_P99_S = 2e-4


def _cpu_times(fn, n: int) -> list[float]:  # type: ignore[no-untyped-def]
    """``n`` samples of this thread's CPU time per call (s)."""
    clock = time.thread_time
    out = []
    for _ in range(n):
        t0 = clock()
        fn()
        out.append(clock() - t0)
    return out


def run(args: argparse.Namespace) -> int:
    """Time the check in both modes and write the JSON report."""
    from hrc_avoidance.shield import Shield, ShieldParams
    from hrc_kinematics.limits import clamp_command
    from hrc_kinematics.obstacles import HumanModel, Plane

    from hrc_kinematics import load_robot

    robot = load_robot("elfin5")
    lim, T = robot.limits, 1 / 30
    rng = np.random.default_rng(args.seed)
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
    rows = []
    for mode in ("tracked", "worst_case"):
        sh = Shield(robot, lim, T, 2, ShieldParams(mode=mode))
        hist = sent[-sh.sent_needed - 1 : -1]
        verdict = sh.check(0.02, hist, q, v, model)
        row = time_calls(lambda sh=sh, hist=hist: sh.check(0.02, hist, q, v, model), args.n,
                         f"elfin5.shield_check_{mode}", warmup=200, spheres=8, planes=1,
                         path_points=int(sh.path(hist, q, v).shape[0]),
                         verified=verdict.verified)  # fmt: skip
        cpu = _cpu_times(lambda sh=sh, hist=hist: sh.check(0.02, hist, q, v, model), args.n)
        row["goal_p99_s"] = GOAL_P99_S
        cpu_row = stats(cpu, f"elfin5.shield_check_{mode} (thread CPU)", goal_p99_s=GOAL_P99_S)
        cpu_row["meets_goal"] = cpu_row["p99_s"] <= GOAL_P99_S
        rows += [row, cpu_row]

        def evading(sh=sh, hist=hist) -> None:  # type: ignore[no-untyped-def]
            sh.check(0.02, hist, q, v, model)
            for vel in sh.evasive_velocities(hist[-1], v, 0.5 * v, model, 0.1):
                qe, ve = clamp_command(hist[-1] + vel * T, hist[-1], v, lim, T)
                sh.check(0.02, hist, qe, ve, model)

        ev = _cpu_times(evading, args.n)
        ev_row = stats(ev, f"elfin5.shield_period_evading_{mode} (thread CPU)",
                       goal_p99_s=GOAL_P99_S, checks=1 + len(sh.evasive_velocities(hist[-1], v, 0.5 * v, model, 0.1)))  # fmt: skip
        ev_row["meets_goal"] = ev_row["p99_s"] <= GOAL_P99_S
        rows.append(ev_row)
    rows.append(time_calls(lambda: robot.state(q), args.n, "elfin5.state (baseline)", warmup=200))
    write_report(rows, args.json, benchmark="shield")
    print_table(rows)
    ok = all(r.get("meets_goal", True) for r in rows)
    print(f"shield check p99 (thread CPU) {'≤' if ok else '>'} 0.2 ms (goal)")
    return 0 if ok else 1


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hrc bench shield``."""
    p = subparsers.add_parser("shield", help="safety-shield check per period (8 spheres + plane)")
    p.add_argument("--json", metavar="FILE", default=None, help="write the JSON report here")
    p.add_argument("--n", type=int, default=5000, help="timed calls per row")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=run)
