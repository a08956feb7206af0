"""Write frames to disk: binary PCD, colour PNG, 16-bit depth PNG (mm) and ground-truth JSON.

The PCD layout (``x y z rgba``, F F F U, organized H×W, NaN for invalid points, alpha 255)
matches the captures in the project's test data, so one reader serves both. The depth PNG
follows the RealSense convention: uint16 millimetres, 0 where invalid.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from hrc_sim.camera.errors import CameraError
from hrc_sim.camera.render import Frame

__all__ = ["frame_truth", "write_depth_png", "write_frame", "write_pcd", "write_rgb_png"]


def write_pcd(frame: Frame, path: str | Path) -> Path:
    """Write the organized cloud (camera optical frame, m) as a binary PCD v0.7 file."""
    H, W = frame.depth_m.shape
    pts = np.zeros(H * W, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgba", "<u4")])
    xyz = frame.xyz.reshape(-1, 3)
    c = frame.rgb.reshape(-1, 3).astype(np.uint32)
    pts["x"], pts["y"], pts["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    pts["rgba"] = (np.uint32(255) << 24) | (c[:, 0] << 16) | (c[:, 1] << 8) | c[:, 2]
    header = (
        "# .PCD v0.7 - hrc_sim synthetic D415 frame (camera optical frame, m; "
        f"t = {frame.stamp:.6f} s)\n"
        "VERSION 0.7\nFIELDS x y z rgba\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
        f"WIDTH {W}\nHEIGHT {H}\n"
        "VIEWPOINT 0 0 0 1 0 0 0\n"
        f"POINTS {H * W}\nDATA binary\n"
    )
    p = Path(path)
    try:
        p.write_bytes(header.encode("ascii") + pts.tobytes())
    except OSError as e:
        raise CameraError(f"cannot write {p}: {e.strerror}") from None
    return p


def write_rgb_png(frame: Frame, path: str | Path) -> Path:
    """Write the colour image as an 8-bit RGB PNG."""
    return _save(Image.fromarray(np.ascontiguousarray(frame.rgb)), path)


def write_depth_png(frame: Frame, path: str | Path) -> Path:
    """Write depth as a 16-bit PNG in millimetres (0 = invalid), as the RealSense driver does."""
    mm = np.where(frame.valid, np.rint(frame.depth_m * 1000.0), 0.0)
    mm = np.clip(mm, 0, 65535).astype(np.uint16)
    return _save(Image.fromarray(mm), path)


def frame_truth(frame: Frame) -> dict[str, Any]:
    """Ground truth and camera model of a frame as a JSON-ready dict (SI units, base frame)."""
    K = frame.intrinsics
    return {
        "stamp": frame.stamp,
        "frame": "base_link",
        "camera_frame": "camera_depth_optical_frame",
        "T_base_camera": frame.T_base_camera.tolist(),
        "intrinsics": {
            "width": K.width,
            "height": K.height,
            "fx": K.fx,
            "fy": K.fy,
            "cx": K.cx,
            "cy": K.cy,
            "min_range_m": K.min_range_m,
            "max_range_m": K.max_range_m,
            "baseline_m": K.baseline_m,
            "subpixel": K.subpixel,
        },
        "capsules": [
            {
                "name": c.name,
                "a": c.a.tolist(),
                "b": c.b.tolist(),
                "radius": c.radius,
                "velocity_a": c.velocity_a.tolist(),
                "velocity_b": c.velocity_b.tolist(),
            }
            for c in frame.truth
        ],
        "planes": [
            {"name": "torso", "normal": p.normal.tolist(), "offset": p.offset}
            for p in frame.truth_planes
        ],
        "table_plane": None
        if frame.table_plane is None
        else {"normal": frame.table_plane.normal.tolist(), "offset": frame.table_plane.offset},
        "valid_fraction": float(frame.valid.mean()),
        "person_pixels": int(frame.label_mask("person/").sum()),
        "skin_pixels": int(frame.skin_mask.sum()),
    }


def write_frame(frame: Frame, out_dir: str | Path, stem: str) -> dict[str, Path]:
    """Write ``stem.pcd``, ``stem_rgb.png``, ``stem_depth.png`` and ``stem_truth.json``."""
    d = Path(out_dir)
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CameraError(f"cannot create {d}: {e.strerror}") from None
    paths = {
        "pcd": write_pcd(frame, d / f"{stem}.pcd"),
        "rgb": write_rgb_png(frame, d / f"{stem}_rgb.png"),
        "depth": write_depth_png(frame, d / f"{stem}_depth.png"),
        "truth": d / f"{stem}_truth.json",
    }
    try:
        paths["truth"].write_text(json.dumps(frame_truth(frame), indent=1) + "\n")
    except OSError as e:
        raise CameraError(f"cannot write {paths['truth']}: {e.strerror}") from None
    return paths


def _save(img: Image.Image, path: str | Path) -> Path:
    p = Path(path)
    try:
        img.save(p, format="PNG")
    except OSError as e:
        raise CameraError(f"cannot write {p}: {e}") from None
    return p
