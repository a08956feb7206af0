"""``hrc bench clikfr``: CLIKFR step time on elfin5 (8 spheres + a plane + joint rows) and the guard's."""

from __future__ import annotations

import argparse
import itertools
from collections.abc import Iterator

GROUP = "bench"


def _bench(args: argparse.Namespace) -> int:
    import numpy as np
    from hrc_avoidance.clikfr import CLIKFR, CLIKFRParams
    from hrc_avoidance.interface import ArmState
    from hrc_kinematics.obstacles import HumanModel, Plane
    from hrc_kinematics.trajectory import LinePoseReference

    from hrc_bringup.bench import print_table, time_calls, write_report
    from hrc_kinematics import load_robot

    robot = load_robot("elfin5")
    q = np.radians([-90.0, -47.0, 55.0, 0.0, 78.0, 0.0])
    T0 = robot.fk(q)
    T1 = T0.copy()
    T1[:3, 3] += [0.6, 0.79, 0.0]
    ref = LinePoseReference(T0, T1, 3.33)
    rng = np.random.default_rng(0)
    tool = T0[:3, 3]
    # 8 spheres within 0.1–0.3 m of the tool/wrist (all rows active), moving; a torso plane.
    centers = tool + rng.uniform([-0.25, -0.25, 0.1], [0.25, 0.25, 0.4], (8, 3))
    human = HumanModel(
        centers=centers,
        radii=np.full(8, 0.05),
        velocities=rng.uniform(-0.2, 0.2, (8, 3)),
        planes=(Plane(np.array([0.0, 1.0, 0.0]), 0.9),),
    )
    # The same HumanModel every step (steady state), and a fresh one every step as from
    # perception (new objects, so the controller's plane packing cache misses).
    fresh = [
        HumanModel(
            centers=human.centers + 0.001 * i,
            radii=human.radii,
            velocities=human.velocities,
            planes=(Plane(np.array([0.0, 1.0, 0.0]), 0.9),),
            stamp=0.0,
        )
        for i in range(64)
    ]
    state = ArmState(q=q, dq=np.zeros(6), t=0.0)
    rows = []
    for backend, models, n in (
        ("numba", None, args.n),
        ("numba", fresh, args.n),
        ("numpy", None, max(200, args.n // 10)),
    ):
        ctrl = CLIKFR(
            robot,
            CLIKFRParams(),
            period=1 / 30,
            delay_samples=2,
            max_spheres=8,
            max_planes=1,
            backend=backend,
        )
        ctrl.reset(state)
        cmd = ctrl.step(state, human, ref)
        active = int((ctrl.w[6:] > 1e-3).sum())

        feed = itertools.cycle(models or [human])

        def step(ctrl: CLIKFR = ctrl, feed: Iterator[HumanModel] = feed) -> None:
            ctrl.step(state, next(feed), ref)

        label = "fused_kernel" if backend == "numba" else "numpy_reference"
        if models is not None:
            label += "_fresh_model_each_step"
        rows.append(
            time_calls(
                step,
                n,
                f"clikfr_step_elfin5_8spheres_plane_joints_{label}",
                warmup=50,
                backend=ctrl.backend,
                rows=int(ctrl.A.shape[0]),
                active_safety_rows=active,
                mode=str(cmd.mode),
                goal_median_s=50e-6,
                thesis_matlab_s=0.026,
            )
        )
    ratio = rows[2]["median_s"] / rows[0]["median_s"]
    for r in rows:
        r["numpy_over_fused_median"] = ratio
    # The controller as shipped, "clikfr" = the predictive guard (hrc_avoidance.guard) over
    # CLIKFR: one step from a reset (~1 rollout of 45 CLIKFR steps) with a sphere near but
    # moving away (only the plain behaviour is rolled out), and with spheres on the arm
    # (every behaviour and the brake). Beyond gate_m of the arm it is the fused step above.
    from hrc_avoidance.controllers import make_controller

    back = -np.array([0.6, 0.79, 0.0]) / np.hypot(0.6, 0.79)  # behind the start, receding
    away = HumanModel(centers=[tool + 0.35 * back], radii=[0.05], velocities=[0.3 * back])
    onto = HumanModel(centers=[tool, tool + np.array([0.0, 0.0, 0.15])], radii=[0.06, 0.06],
                      velocities=[[0.0, 0.0, -0.2], [0.0, 0.0, -0.2]])  # fmt: skip
    # A person as perception models one (~35 spheres, more than CLIKFR's 16 rows) around
    # the arm's tool and moving onto it: every behaviour rolled out, the worst tick.
    k = 35
    crowd = HumanModel(
        centers=tool + rng.uniform([-0.3, -0.3, -0.1], [0.3, 0.3, 0.4], (k, 3)),
        radii=rng.uniform(0.03, 0.1, k),
        velocities=np.tile([0.0, 0.0, -0.3], (k, 1)) + rng.uniform(-0.05, 0.05, (k, 3)),
        planes=(Plane(np.array([0.0, 1.0, 0.0]), 0.9),),
    )
    cases = (
        ("one_rollout", away, True),
        ("all_behaviours", onto, True),
        ("all_behaviours_35_spheres", crowd, True),
        ("all_behaviours_35_spheres_python_rollouts", crowd, False),
    )
    for label, model, compiled in cases:
        g = make_controller("clikfr", robot, {"recovery": False}, period=1 / 30, delay_samples=2)
        g.compiled = compiled  # type: ignore[attr-defined]
        g.reset(state)
        g.step(state, model, ref)
        per_step = int(g.rollouts)

        def gstep(g: object = g, model: HumanModel = model) -> None:
            g.reset(state)  # type: ignore[attr-defined]
            g.step(state, model, ref)  # type: ignore[attr-defined]

        row = time_calls(
            gstep,
            max(100, args.n // 20),
            f"clikfr_guarded_step_elfin5_{label}",
            warmup=10,
            rollouts_per_step=per_step,
            rollout_steps=int(g._steps),  # type: ignore[attr-defined]
            spheres=model.n_spheres,
            compiled_rollouts=compiled,
            budget_s=1 / 30,
        )
        row["over_fused_median"] = row["median_s"] / rows[0]["median_s"]
        rows.append(row)
    rows[-1]["python_over_compiled_median"] = rows[-1]["median_s"] / rows[-2]["median_s"]
    print_table(rows)
    r = rows[0]
    print(
        f"rows {r['rows']} (active safety rows {r['active_safety_rows']}); goal ≤ 50 µs "
        f"median: {'met' if r['median_s'] <= 50e-6 else 'NOT met'}; numpy reference "
        f"{ratio:.1f}× slower; thesis MATLAB 26 ms/step"
    )
    for g in rows[3:]:
        how = "compiled" if g["compiled_rollouts"] else "Python"
        print(
            f"guarded step, {g['spheres']} spheres, {g['rollouts_per_step']} {how} rollout(s) "
            f"of {g['rollout_steps']} steps: {g['median_s'] * 1e3:.2f} ms median, "
            f"{g['p99_s'] * 1e3:.2f} ms p99 ({g['over_fused_median']:.0f}× the fused step; "
            "period 33.3 ms)"
        )
    print(f"Python rollouts / compiled: {rows[-1]['python_over_compiled_median']:.1f}× (median)")
    write_report(rows, args.json, bench="clikfr")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``bench clikfr``."""
    p = sub.add_parser("clikfr", help="CLIKFR step time (elfin5, 8 spheres + plane + joint rows)")
    p.add_argument("--json", help="write the result here")
    p.add_argument("-n", type=int, default=2000, help="timed steps")
    p.set_defaults(func=_bench)
