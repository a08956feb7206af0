"""Helpers of the perception tests (data paths, the synthetic cell, capsule geometry).

A module of its own (not conftest.py) so tests can import it under ``--import-mode=importlib``;
``conftest.py`` puts this folder on ``sys.path``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from hrc_perception.cloud import CameraIntrinsics
from hrc_perception.config import PerceptionConfig

DATA = Path(__file__).resolve().parents[1] / "data" / "rgbd"
TUM_K = CameraIntrinsics(535.4, 539.2, 320.1, 247.6, depth_scale=1 / 5000)
FIVE_K = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, depth_scale=0.001)
# The synthetic cell: robot on the table top at the origin, person across the table (hrc_sim).
CELL_MIN = np.array([-0.45, -0.85, 0.02])
CELL_MAX = np.array([1.10, 0.85, 1.20])


def cell_config(camera, **kw) -> PerceptionConfig:
    return PerceptionConfig(
        extrinsic=camera.T_base_camera, workspace_min=CELL_MIN, workspace_max=CELL_MAX, **kw
    )


def sample_capsule_surface(a, b, r, n, rng):
    """Uniform-ish points on a capsule's cylinder and its two hemispherical caps."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    ax = b - a
    L = np.linalg.norm(ax)
    u = ax / L
    e1 = np.cross(u, [1.0, 0, 0] if abs(u[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    n_cyl = int(n * L / (L + 2 * r))
    t = rng.uniform(0, 1, n_cyl)
    th = rng.uniform(0, 2 * np.pi, n_cyl)
    cyl = a + np.outer(t, ax) + r * (np.outer(np.cos(th), e1) + np.outer(np.sin(th), e2))
    d = rng.normal(size=(n - n_cyl, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    caps = np.where((d @ u)[:, None] > 0, b + r * d, a + r * d)
    return np.vstack([cyl, caps])


def point_capsule_distance(p, a, b, r):
    ab = b - a
    t = np.clip((p - a) @ ab / (ab @ ab), 0, 1)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1) - r
