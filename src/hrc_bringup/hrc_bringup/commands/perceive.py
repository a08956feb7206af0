"""``hrc perceive FILE [RGB] [--json OUT] [--plot OUT]``: run the perception pipeline offline.

``hrc perceive --learn-background BAG|PCD... --out FILE``: learn a background model (the static
scene) from empty-scene recordings, for the node's ``background`` parameter or ``--background``.
Without ``--config`` the generic camera-frame default is used (never a dataset's preset).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``perceive`` subcommand."""
    p = subparsers.add_parser(
        "perceive",
        help="point cloud (.pcd) or depth.png + rgb.png → torso planes + spheres (JSON, PNG)",
    )
    p.add_argument("inputs", nargs="*", metavar="FILE", help="a .pcd file, or depth.png [rgb.png]")
    p.add_argument(
        "--config",
        default=None,
        help="preset name or YAML (default: the generic camera-frame default)",
    )
    p.add_argument("--background", default=None, help="background model (.npz) to remove")
    p.add_argument(
        "--learn-background",
        nargs="+",
        default=None,
        metavar="BAG|PCD",
        help="learn a background model from empty-scene bags / PCD files",
    )
    p.add_argument("--out", default=None, help="where --learn-background writes the model")
    p.add_argument(
        "--topic",
        default="/camera/camera/depth/color/points",
        help="PointCloud2 topic of the bags (--learn-background)",
    )
    p.add_argument(
        "--max-frames",
        type=int,
        default=150,
        help="at most this many frames per bag (--learn-background)",
    )
    p.add_argument("--json", dest="json_out", default=None, help="write the model as JSON here")
    p.add_argument("--plot", dest="plot_out", default=None, help="write a PNG picture here")
    p.add_argument("--no-colour", action="store_true", help="drop colour: geometry-only seeding")
    p.add_argument("--intrinsics", nargs=4, type=float, metavar=("FX", "FY", "CX", "CY"),
                   default=None, help="depth PNG intrinsics (px)")  # fmt: skip
    p.add_argument("--depth-scale", type=float, default=None, help="m per depth count")
    p.set_defaults(func=run)


# Depth-PNG intrinsics of the known captures (test/data/rgbd), by preset. Only the camera
# model: the frame and workspace of a dataset are used only when its preset is asked for.
_INTRINSICS = {
    "five_people": ((525.0, 525.0, 319.5, 239.5), 0.001),
    "tum_desk": ((535.4, 539.2, 320.1, 247.6), 1 / 5000),
}


def model_to_json(model: Any) -> dict[str, Any]:
    """HumanModel → the JSON shape of ``hrc perceive``."""
    return {
        "frame": model.frame,
        "stamp": model.stamp,
        "seeding": model.seeding.value,
        "planes": [
            {"normal": p.normal.tolist(), "offset": p.offset, "inliers": p.inliers}
            for p in model.planes
        ],
        "spheres": [
            {
                "id": int(i),
                "center": c.tolist(),
                "radius": float(r),
                "velocity": v.tolist(),
                "person": int(who),
            }
            for i, c, r, v, who in zip(
                model.ids, model.centers, model.radii, model.velocities, model.person, strict=True
            )
        ],
        "timings_s": model.timings_s,
    }


def _config(args: argparse.Namespace) -> Any:
    from hrc_perception.config import PerceptionConfig, load_config

    if args.config:
        return load_config(args.config)
    print(
        "hrc perceive: no --config: generic camera-frame default (base frame camera_link, "
        "camera level, workspace 0.2-3 m ahead); give --config YAML for your camera",
        file=sys.stderr,
    )
    return PerceptionConfig()


def _learn(args: argparse.Namespace) -> int:
    """``--learn-background``: empty-scene bags / PCDs → background model file."""
    from hrc_perception.errors import PerceptionError
    from hrc_perception.files import read_pcd
    from hrc_perception.pipeline import BackgroundCounts, frame_voxel_ids

    if not args.out:
        print("hrc perceive: --learn-background needs --out FILE", file=sys.stderr)
        return 2
    if args.inputs:
        print("hrc perceive: --learn-background takes its files after it", file=sys.stderr)
        return 2
    try:
        cfg = _config(args)
        counts = BackgroundCounts(cfg)
        for name in args.learn_background:
            path = Path(name)
            if path.suffix.lower() == ".pcd":
                counts.add(frame_voxel_ids(read_pcd(path), cfg))
            else:
                for cloud in _bag_clouds(path, args.topic, args.max_frames):
                    counts.add(frame_voxel_ids(cloud, cfg))
        if counts.frames == 0:
            print("hrc perceive: no frames to learn from", file=sys.stderr)
            return 1
        bg = counts.model()
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        bg.save(args.out)
    except (PerceptionError, OSError, ValueError) as exc:
        print(f"hrc perceive: {exc}", file=sys.stderr)
        return 1
    print(f"{args.out}: background of {bg.ids.size} voxels from {bg.frames} frames ({cfg.source})")
    return 0


def _bag_clouds(path: Path, topic: str, max_frames: int) -> Any:
    """Clouds of one PointCloud2 topic of a bag (at most ``max_frames``)."""
    from hrc_perception.errors import InvalidCloud
    from hrc_perception.ros.conversions import cloud_from_msg
    from hrc_ros.conversions import pointcloud2_from_cdr
    from hrc_ros.errors import MessageError
    from hrc_sim.ros.bags import read_bag
    from hrc_sim.ros.errors import BagError

    try:
        for k, m in enumerate(read_bag(path, [topic])):
            if k >= max_frames:
                break
            try:
                yield cloud_from_msg(pointcloud2_from_cdr(m.data))
            except MessageError as exc:
                raise InvalidCloud(f"{path}: frame {k}: {exc}") from None
    except BagError as exc:
        raise InvalidCloud(str(exc)) from None


def run(args: argparse.Namespace) -> int:
    """Read the input, run one frame, write JSON / PNG, print a summary."""
    from hrc_perception.background import load_background
    from hrc_perception.cloud import CameraIntrinsics
    from hrc_perception.errors import EmptyCloud, PerceptionError
    from hrc_perception.files import read_pcd, read_rgbd_pngs
    from hrc_perception.pipeline import Perception

    if args.learn_background:
        return _learn(args)
    if not args.inputs:
        print("hrc perceive: give a FILE (or --learn-background BAG|PCD... --out FILE)",
              file=sys.stderr)  # fmt: skip
        return 2
    first = Path(args.inputs[0])
    try:
        cfg = _config(args)
        if first.suffix.lower() == ".pcd":
            if len(args.inputs) != 1:
                print("hrc perceive: a .pcd takes no second file", file=sys.stderr)
                return 2
            cloud = read_pcd(first)
        else:
            if len(args.inputs) > 2:
                print("hrc perceive: give depth.png [rgb.png]", file=sys.stderr)
                return 2
            K, scale = _INTRINSICS.get(str(args.config), (None, None))
            K = tuple(args.intrinsics) if args.intrinsics else K
            if K is None:
                print("hrc perceive: depth PNG needs --intrinsics FX FY CX CY", file=sys.stderr)
                return 2
            intr = CameraIntrinsics(*K, depth_scale=args.depth_scale or scale or 0.001)
            rgb = args.inputs[1] if len(args.inputs) == 2 else None
            cloud = read_rgbd_pngs(first, rgb, intr)
        if args.no_colour:
            cloud = cloud.without_colour()
        if not np.isfinite(cloud.xyz).all(axis=-1).any():  # as perception_node's door rejects it
            raise EmptyCloud(f"{first}: no finite point")
        bg = None if args.background is None else load_background(args.background, cfg)
        perception = Perception(cfg, bg)
        model = perception.process(cloud)
    except PerceptionError as exc:
        print(f"hrc perceive: {exc}", file=sys.stderr)
        return 1
    out = model_to_json(model)
    if args.json_out:
        Path(args.json_out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json_out).write_text(json.dumps(out, indent=1) + "\n")
    if args.plot_out:
        from hrc_perception.plot import plot_frame

        Path(args.plot_out).parent.mkdir(parents=True, exist_ok=True)
        assert perception.last is not None
        plot_frame(perception.last, cloud, cfg, args.plot_out, title=first.name)
    tm = model.timings_s
    n_person = int(model.is_person.sum())
    print(
        f"{first.name}: seeding={model.seeding.value} planes={len(model.planes)} "
        f"spheres={model.n_spheres} (person {n_person}, unknown objects "
        f"{model.n_spheres - n_person}) frame={model.frame} total={tm['total'] * 1e3:.1f} ms"
    )
    return 0
