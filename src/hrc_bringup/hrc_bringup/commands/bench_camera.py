"""``hrc bench camera``: render time of the synthetic D415 (compiled kernel vs numpy reference)."""

from __future__ import annotations

import argparse
from pathlib import Path

GROUP = "bench"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hrc bench camera``."""
    p = subparsers.add_parser("camera", help="synthetic D415 render time per frame")
    p.add_argument("--json", type=Path, default=None, help="write the report here")
    p.add_argument("-n", type=int, default=50, help="samples per row")
    p.set_defaults(func=_bench)


def _bench(args: argparse.Namespace) -> int:
    from hrc_sim.camera import CameraIntrinsics, SyntheticD415, default_scene

    from hrc_bringup.bench import print_table, time_calls, write_report

    scene = default_scene()
    rows = []
    for name, K in (
        ("640x480", CameraIntrinsics.d415_640x480()),
        ("1280x720", CameraIntrinsics.d415_1280x720()),
    ):
        cam = SyntheticD415(intrinsics=K, seed=0)
        t = iter(range(10**9))
        rows.append(
            time_calls(
                lambda cam=cam, t=t: cam.render(scene, 1.0 + next(t) / 30),
                args.n,
                f"render_{name}",
                warmup=3,
                pixels=K.width * K.height,
            )
        )
        rows.append(
            time_calls(
                lambda cam=cam: cam.ray_parameters(scene, 1.2),
                args.n,
                f"raycast_kernel_{name}",
                warmup=3,
                pixels=K.width * K.height,
            )
        )
        rows.append(
            time_calls(
                lambda cam=cam: cam.ray_parameters(scene, 1.2, reference=True),
                max(5, args.n // 5),
                f"raycast_numpy_reference_{name}",
                warmup=1,
                pixels=K.width * K.height,
            )
        )
    write_report(rows, args.json, benchmark="camera", scene="default_scene (reach 0.5 m/s)")
    print_table(rows)
    return 0
