"""``hrc bench perception``: per-frame and per-stage cost of the perception pipeline.

Frames: the synthetic D415 (hrc_sim.camera) at 640×480 and 1280×720 over a 0.5 m/s reach, plus
the real five_people capture (Kinect, 5 people, 12k voxels) as a heavy case. Cost growth: the
same frames with pixel strides 1–4 (points in the volume ∝ 1/stride²). Unorganized rows:
realsense2_camera's default output (height 1, dense, ~296k points at 640×480), as PointCloud2
messages decoded in the timed loop (``decode``). One core, one process.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from hrc_bringup.bench import print_table, stats, write_report

GROUP = "bench"
STAGES = (
    "decode", "crop", "voxelize", "skin", "cluster", "seed", "plane", "spheres", "obstacles",
    "track", "total",
)  # fmt: skip


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench perception``."""
    p = subparsers.add_parser("perception", help="perception pipeline ms per frame, by stage")
    p.add_argument("--json", dest="json_out", default=None, help="write the report here")
    p.add_argument("--frames", type=int, default=20, help="distinct synthetic frames")
    p.add_argument("--repeat", type=int, default=5, help="passes over the frames")
    p.add_argument("--standing", type=int, default=12,
                   help="standing-person cases (hrc_sim.standing; 0: none)")  # fmt: skip
    p.add_argument("--standing-seed", type=int, default=11, help="their seed")
    p.set_defaults(func=run)


# Elfin 5 pose with the tool at the reaching hand (as in test/perception/test_robot_filter.py).
_Q_AT_HAND = np.array([-0.095, 1.326, 2.959, 0.0, 0.239, 0.0])


def _synthetic(intr_name: str, n: int, robot_state: Any = None) -> tuple[list[Any], Any]:
    from hrc_perception.cloud import Cloud
    from hrc_sim.camera import CameraIntrinsics, Scene, SyntheticD415, default_scene

    cam = SyntheticD415(intrinsics=getattr(CameraIntrinsics, intr_name)(), seed=0)
    scene = default_scene(distractor=True)
    if robot_state is not None:
        caps = tuple(
            (a, b, float(r))
            for (a, b), r in zip(
                robot_state.capsule_segments, robot_state.capsule_radii, strict=True
            )
        )
        scene = Scene(
            table_height_m=scene.table_height_m, objects=scene.objects, person=scene.person,
            robot_capsules=caps,
        )  # fmt: skip
    times = np.linspace(0.3, 1.8, n)
    clouds = []
    for t in times:
        fr = cam.render(scene, t=float(t))
        clouds.append(Cloud(fr.xyz, fr.rgb, stamp=float(t)))
    return clouds, cam.T_base_camera


def _messages(clouds: list[Any]) -> list[Any]:
    """The clouds as unorganized dense PointCloud2 (x, y, z, rgb; realsense2_camera's layout)."""
    from hrc_ros.conversions import arrays_to_pointcloud2
    from hrc_ros.stamps import sec_to_stamp

    out = []
    for c in clouds:
        ok = c.valid_mask()
        out.append(
            arrays_to_pointcloud2(
                c.xyz[ok], None if c.rgb is None else c.rgb[ok],
                frame_id="camera_color_optical_frame", stamp=sec_to_stamp(c.stamp),
            )
        )  # fmt: skip
    return out


def _run_frames(
    clouds: list[Any], cfg: Any, repeat: int, name: str, robot_state: Any = None
) -> list[dict[str, Any]]:
    """Time the pipeline on clouds, or on PointCloud2 messages (decode timed too)."""
    import time

    from hrc_perception.pipeline import Perception

    samples: dict[str, list[float]] = {s: [] for s in STAGES}
    pts, vox, sph = [], [], []
    perc = Perception(cfg)
    if robot_state is not None:
        perc.set_robot_state(robot_state)
    decode = None
    if not hasattr(clouds[0], "xyz"):
        from hrc_perception.ros.conversions import cloud_from_msg as decode
    for _ in range(2):  # warm-up (numba, caches)
        perc.process(clouds[0] if decode is None else decode(clouds[0]))
    for r in range(repeat):
        perc.reset()
        for k, c in enumerate(clouds):
            t0 = time.perf_counter()
            if decode is not None:
                c = decode(c)
            t_dec = time.perf_counter() - t0
            m = perc.process(c)
            tm = dict(m.timings_s, decode=t_dec)
            tm["total"] += t_dec
            for s in STAGES:
                samples[s].append(tm.get(s, 0.0))
            if r == 0 and perc.last is not None:
                pts.append(perc.last.debug.points.shape[0])
                vox.append(perc.last.debug.grid.n)
                sph.append(m.n_spheres)
            _ = k
    extra = {
        "points_in_volume_median": float(np.median(pts)),
        "voxels_median": float(np.median(vox)),
        "spheres_median": float(np.median(sph)),
        "stride": cfg.pixel_stride,
    }
    rows = [stats(samples["total"], f"{name}/total", **extra)]
    rows += [stats(samples[s], f"{name}/{s}") for s in STAGES if s != "total"]
    return rows


def run(args: argparse.Namespace) -> int:
    """Time the pipeline and write the report."""
    from hrc_perception.config import PerceptionConfig, load_config
    from hrc_perception.files import read_pcd
    from hrc_sim.camera.obstacle_scenes import CELL_WORKSPACE  # robot at the origin

    cell = {
        "workspace_min": np.array(CELL_WORKSPACE[0]),
        "workspace_max": np.array(CELL_WORKSPACE[1]),
    }
    results: list[dict[str, Any]] = []
    growth: list[dict[str, Any]] = []
    for intr, label in (
        ("d415_640x480", "synthetic_640x480"),
        ("d415_1280x720", "synthetic_1280x720"),
    ):
        clouds, T = _synthetic(intr, args.frames)
        base = PerceptionConfig(extrinsic=T, **cell)
        default_stride = base.pixel_stride if intr == "d415_640x480" else 3
        for stride in (1, 2, 3, 4):
            rows = _run_frames(
                clouds, base.replace(pixel_stride=stride), args.repeat, f"{label}/stride{stride}"
            )
            tot = rows[0]
            growth.append(
                {
                    "frames": label,
                    "stride": stride,
                    "points_in_volume": tot["points_in_volume_median"],
                    "voxels": tot["voxels_median"],
                    "median_s": tot["median_s"],
                    "p99_s": tot["p99_s"],
                }
            )
            if stride == default_stride:
                results += rows
            else:
                results.append(tot)
        # realsense2_camera's default: unorganized, dense, decoded from PointCloud2 each frame.
        msgs = _messages(clouds)
        results += _run_frames(msgs, base, args.repeat, f"{label}/unorganized")
    from hrc_kinematics.robot import load_robot

    state = load_robot("elfin5").state(_Q_AT_HAND)
    clouds, T = _synthetic("d415_640x480", args.frames, robot_state=state)
    base = PerceptionConfig(extrinsic=T, **cell)
    results += _run_frames(
        clouds, base, args.repeat, "synthetic_640x480_robot_selffilter/stride2", state
    )
    data = Path(__file__).resolve().parents[4] / "test" / "data" / "rgbd" / "pcl_five_people.pcd"
    if data.exists():
        cloud = read_pcd(data)
        results += _run_frames(
            [cloud] * 5, load_config("five_people"), args.repeat, "five_people_kinect"
        )[:1]
    standing = _standing(args.standing, args.standing_seed)
    pts = np.array([g["points_in_volume"] for g in growth])
    tms = np.array([g["median_s"] for g in growth])
    slope, icpt = np.polyfit(pts, tms, 1)
    report = write_report(
        results,
        args.json_out,
        goal={
            "median_s": 0.010,
            "p99_s": 0.020,
            "frames": ["synthetic_640x480/stride2", "synthetic_640x480/unorganized"],
        },
        growth=growth,
        growth_fit={"seconds_per_point": float(slope), "intercept_s": float(icpt)},
        standing_person=standing,
    )
    print_table(report["results"])
    print(f"cost growth: {slope * 1e9:.1f} ns per point in the volume + {icpt * 1e3:.2f} ms")
    if standing["cases"]:
        print(f"standing person ({len(standing['cases'])} cases, seed {args.standing_seed}): "
              f"sphere speed p90 median {standing['speed_p90_median']:.3f}, worst "
              f"{standing['speed_p90_worst']:.3f} m/s, <= 0.05 in {standing['speed_p90_ok']}; "
              f"plane step max {standing['plane_step_max_m'] * 1e3:.0f} mm")  # fmt: skip
    return 0


def _standing(n: int, seed: int) -> dict[str, Any]:
    """Standing-person stillness (issue 11's goal: sphere speed p90 <= 0.05 m/s)."""
    from dataclasses import asdict

    from hrc_sim.standing import standing_person_cases

    cases = standing_person_cases(n, seed) if n > 0 else []
    p90 = np.array([c.speed_p90 for c in cases])
    return {
        "seed": seed,
        "cases": [asdict(c) for c in cases],
        "speed_p90_median": float(np.median(p90)) if cases else float("nan"),
        "speed_p90_worst": float(p90.max()) if cases else float("nan"),
        "speed_p90_ok": int((p90 <= 0.05).sum()),
        "plane_step_max_m": max((c.plane_step_max_m for c in cases), default=float("nan")),
        "goal_speed_p90_m_s": 0.05,
    }
