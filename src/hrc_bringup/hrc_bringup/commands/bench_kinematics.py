"""``hrc bench kinematics``: one controller step's kinematic work on elfin5, compiled vs numpy.

The step = FK of every frame + tool Jacobian + point Jacobians at 3 critical points +
3 capsules × 8 spheres signed distances (what CLIKFR needs per period, thesis 4.8, 4.16–4.20).
"""

from __future__ import annotations

import argparse

import numpy as np

from hrc_bringup.bench import print_table, time_calls, write_report

GROUP = "bench"


def _workload(robot_name: str, seed: int):  # type: ignore[no-untyped-def]
    from hrc_kinematics.geometry import capsule_sphere_numba
    from hrc_kinematics.reference import capsule_sphere_numpy, point_jacobian_numpy, state_numpy

    from hrc_kinematics import load_robot

    robot = load_robot(robot_name)
    rng = np.random.default_rng(seed)
    qs = robot.random_q(rng, size=64)
    centers = np.ascontiguousarray(rng.uniform([-0.3, -0.8, 0.2], [0.6, 0.8, 1.4], size=(8, 3)))
    radii = np.full(8, 0.1)
    radii_caps = np.ascontiguousarray(robot.capsule_radii)
    links = np.array([c.link for c in robot.capsules], dtype=np.int64)

    def compiled_step(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        st = robot.state(q)
        segs = st.capsule_segments
        d, _, poa, _, _, _ = capsule_sphere_numba(
            np.ascontiguousarray(segs[:, 0]),
            np.ascontiguousarray(segs[:, 1]),
            radii_caps,
            centers,
            radii,
        )
        j = np.argmin(d, axis=1)  # critical sphere per capsule (4.19–4.20)
        Jp = st.point_jacobians(links, poa[np.arange(len(j)), j])
        return d, st.jacobian, Jp

    def numpy_step(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        _, J, axes, origins, segs = state_numpy(robot, q)
        d, _, poa = capsule_sphere_numpy(segs[:, 0], segs[:, 1], radii_caps, centers, radii)
        j = np.argmin(d, axis=1)
        Jp = np.array(
            [
                point_jacobian_numpy(axes, origins, int(links[c]), poa[c, j[c]])
                for c in range(len(j))
            ]
        )
        return d, J, Jp

    it = {"i": 0}

    def next_q() -> np.ndarray:
        it["i"] += 1
        return qs[it["i"] & 63]

    for q in qs[:8]:  # both versions must compute the same thing
        for x, y in zip(compiled_step(q), numpy_step(q), strict=True):
            if not np.allclose(x, y, atol=1e-12):
                raise RuntimeError("compiled and numpy kinematics disagree")
    return robot, (lambda: compiled_step(next_q())), (lambda: numpy_step(next_q()))


def run(args: argparse.Namespace) -> int:
    """Time the step both ways and write the JSON report."""
    robot, compiled, plain = _workload(args.robot, args.seed)
    rows = [
        time_calls(
            compiled,
            args.n,
            f"{args.robot}.step_compiled",
            warmup=200,
            robot=args.robot,
            work="fk_all + tool jacobian + 3 point jacobians + 3x8 capsule-sphere",
        ),
        time_calls(
            plain,
            max(args.n // 10, 50),
            f"{args.robot}.step_numpy",
            warmup=20,
            robot=args.robot,
            work="same, plain numpy (baseline)",
        ),
    ]
    r = robot
    st = r.state(np.zeros(r.n))
    q = np.zeros(r.n)
    rows.append(time_calls(lambda: r.state(q), args.n, f"{args.robot}.state", warmup=100))
    rows.append(
        time_calls(
            lambda: st.point_jacobian(r.n, st.tool[:3, 3]),
            args.n,
            f"{args.robot}.point_jacobian",
            warmup=100,
        )
    )
    ratio = rows[1]["median_s"] / rows[0]["median_s"]
    rows[0]["speedup_vs_numpy"] = ratio
    rows[0]["goal_median_s"] = 30e-6
    rows[0]["meets_goal"] = rows[0]["median_s"] <= 30e-6
    write_report(rows, args.json, benchmark="kinematics")
    print_table(rows)
    print(f"compiled step is {ratio:.0f}x faster than plain numpy (goal: median <= 30 µs)")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hrc bench kinematics``."""
    p = subparsers.add_parser(
        "kinematics", help="FK + Jacobians + capsule distances per control step"
    )
    p.add_argument("--json", metavar="FILE", default=None, help="write the JSON report here")
    p.add_argument("--robot", default="elfin5", help="robot model (default elfin5)")
    p.add_argument("-n", type=int, default=5000, help="timed calls of the compiled step")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=run)
