"""``hrc perceive FILE [RGB] [--json OUT] [--plot OUT]``: run the perception pipeline offline."""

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
    p.add_argument("inputs", nargs="+", metavar="FILE", help="a .pcd file, or depth.png [rgb.png]")
    p.add_argument("--config", default=None, help="preset name or YAML (default: by file name)")
    p.add_argument("--json", dest="json_out", default=None, help="write the model as JSON here")
    p.add_argument("--plot", dest="plot_out", default=None, help="write a PNG picture here")
    p.add_argument("--no-colour", action="store_true", help="drop colour: geometry-only seeding")
    p.add_argument("--intrinsics", nargs=4, type=float, metavar=("FX", "FY", "CX", "CY"),
                   default=None, help="depth PNG intrinsics (px)")  # fmt: skip
    p.add_argument("--depth-scale", type=float, default=None, help="m per depth count")
    p.set_defaults(func=run)


# Known captures (test/data/rgbd): preset and depth-PNG intrinsics by file name.
_KNOWN = {
    "five_people": ("five_people", (525.0, 525.0, 319.5, 239.5), 0.001),
    "tum": ("tum_desk", (535.4, 539.2, 320.1, 247.6), 1 / 5000),
}


def _guess(name: str) -> tuple[str | None, tuple[float, ...] | None, float | None]:
    low = name.lower()
    for key, val in _KNOWN.items():
        if key in low:
            return val
    return None, None, None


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
            {"id": int(i), "center": c.tolist(), "radius": float(r), "velocity": v.tolist()}
            for i, c, r, v in zip(
                model.ids, model.centers, model.radii, model.velocities, strict=True
            )
        ],
        "timings_s": model.timings_s,
    }


def run(args: argparse.Namespace) -> int:
    """Read the input, run one frame, write JSON / PNG, print a summary."""
    from hrc_perception.cloud import CameraIntrinsics
    from hrc_perception.config import load_config
    from hrc_perception.errors import EmptyCloud, PerceptionError
    from hrc_perception.files import read_pcd, read_rgbd_pngs
    from hrc_perception.pipeline import Perception

    first = Path(args.inputs[0])
    preset, K, scale = _guess(first.name)
    try:
        cfg = load_config(args.config or preset or "five_people")
        if first.suffix.lower() == ".pcd":
            if len(args.inputs) != 1:
                print("hrc perceive: a .pcd takes no second file", file=sys.stderr)
                return 2
            cloud = read_pcd(first)
        else:
            if len(args.inputs) > 2:
                print("hrc perceive: give depth.png [rgb.png]", file=sys.stderr)
                return 2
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
        perception = Perception(cfg)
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
    print(
        f"{first.name}: seeding={model.seeding.value} planes={len(model.planes)} "
        f"spheres={model.n_spheres} frame={model.frame} total={tm['total'] * 1e3:.1f} ms"
    )
    return 0
