"""``hrc camera render``: synthetic D415 frames of the shared-workspace scene, written to disk."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hrc camera render``."""
    p = subparsers.add_parser("camera", help="synthetic RealSense D415 frames")
    sub = p.add_subparsers(dest="camera_command", metavar="SUBCOMMAND")
    sub.required = True
    r = sub.add_parser(
        "render",
        help="render a scripted reach: PCD + RGB/depth PNG + truth JSON per frame, and a preview",
    )
    r.add_argument("--out", required=True, type=Path, help="output directory")
    r.add_argument("--frames", type=int, default=1, help="number of frames (default 1)")
    r.add_argument("--fps", type=float, default=30.0, help="frame rate (Hz)")
    r.add_argument("--start", type=float, default=0.4, help="time of the first frame (s)")
    r.add_argument("--resolution", choices=("640x480", "1280x720"), default="640x480")
    r.add_argument("--speed", type=float, default=0.5, help="wrist speed of the reach (m/s)")
    r.add_argument("--reach-start", type=float, default=0.5, help="time the reach starts (s)")
    r.add_argument(
        "--target",
        type=float,
        nargs=3,
        default=(0.40, 0.0, 0.22),
        metavar=("X", "Y", "Z"),
        help="wrist target in the robot base frame (m)",
    )
    r.add_argument("--arm", choices=("left", "right"), default="right")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--no-noise", action="store_true", help="no depth or colour noise")
    r.add_argument("--no-holes", action="store_true", help="no holes (range limits still apply)")
    r.add_argument("--distractor", action="store_true", help="add a skin-coloured cardboard box")
    r.add_argument("--no-person", action="store_true", help="empty workspace")
    r.add_argument(
        "--preview", type=Path, default=None, help="preview PNG (default OUT/preview.png)"
    )
    r.set_defaults(func=_render)


def _render(args: argparse.Namespace) -> int:
    from hrc_sim.camera import (
        CameraError,
        CameraIntrinsics,
        Scene,
        SyntheticD415,
        default_scene,
        reaching_person,
    )
    from hrc_sim.camera.io import write_frame
    from hrc_sim.camera.preview import plot_frames

    if args.frames < 1 or args.fps <= 0:
        print("hrc camera render: --frames must be ≥ 1 and --fps > 0")
        return 2
    K = (
        CameraIntrinsics.d415_640x480()
        if args.resolution == "640x480"
        else CameraIntrinsics.d415_1280x720()
    )
    try:
        if args.no_person:
            base = default_scene(distractor=args.distractor)
            scene = Scene(table_height_m=base.table_height_m, objects=base.objects)
        else:
            person = reaching_person(
                start_s=args.reach_start, speed_m_s=args.speed, target=args.target, arm=args.arm
            )
            scene = default_scene(person, distractor=args.distractor)
        cam = SyntheticD415(
            intrinsics=K, noise=not args.no_noise, holes=not args.no_holes, seed=args.seed
        )
        times = args.start + np.arange(args.frames) / args.fps
        frames = []
        keep = {0, args.frames // 2, args.frames - 1}
        for i, t in enumerate(times):
            f = cam.render(scene, float(t))
            write_frame(f, args.out, f"frame_{i:04d}")
            if i in keep:
                frames.append(f)
        preview = plot_frames(frames, args.preview or args.out / "preview.png")
    except CameraError as e:
        print(f"hrc camera render: {e}")
        return 1
    print(f"wrote {args.frames} frame(s) to {args.out} (t = {times[0]:.3f}…{times[-1]:.3f} s)")
    print(f"preview: {preview}")
    return 0
