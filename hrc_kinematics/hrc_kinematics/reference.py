"""Plain-numpy versions of the compiled kernels: the benchmark baseline and a test cross-check.

Same maths as :mod:`hrc_kinematics._kernels`, written the straightforward numpy way
(matrix products per joint, broadcasting for distances). ``hrc bench kinematics``
measures both in one run to justify the numba kernels.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from hrc_kinematics.transforms import rot_axis

if TYPE_CHECKING:
    from hrc_kinematics.robot import Robot

FloatArray = NDArray[np.float64]

__all__ = ["capsule_sphere_numpy", "point_jacobian_numpy", "state_numpy"]


def state_numpy(
    robot: Robot, q: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """(frames, tool Jacobian, joint axes, joint origins, capsule segments) with numpy (4.8)."""
    m = robot.model
    n = m.n
    frames = np.empty((n + 2, 4, 4))
    frames[0] = np.eye(4)
    axes = np.empty((n, 3))
    origins = np.empty((n, 3))
    for i in range(n):
        Tj = frames[i] @ m.pre[i]
        axes[i] = Tj[:3, :3] @ m.axes[i]
        origins[i] = Tj[:3, 3]
        R = np.eye(4)
        R[:3, :3] = rot_axis(m.axes[i], q[i])
        frames[i + 1] = Tj @ R @ m.post[i]
    frames[n + 1] = frames[n] @ m.tool
    J = np.vstack([np.cross(axes, frames[n + 1, :3, 3] - origins).T, axes.T])
    segs = np.array(
        [
            [
                frames[c.frame_a] @ np.append(c.offset_a, 1.0),
                frames[c.frame_b] @ np.append(c.offset_b, 1.0),
            ]
            for c in robot.capsules
        ]
    ).reshape(-1, 2, 4)[:, :, :3]
    return frames, J, axes, origins, segs


def point_jacobian_numpy(
    axes: FloatArray, origins: FloatArray, link: int, p: FloatArray
) -> FloatArray:
    """(3, n) linear Jacobian of a point rigid on frame ``link`` (4.8, 4.20)."""
    J = np.cross(axes, p - origins).T
    J[:, min(link, axes.shape[0]) :] = 0.0
    return J


def capsule_sphere_numpy(
    a: FloatArray, b: FloatArray, r: FloatArray, c: FloatArray, rs: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(distance (m,k), t (m,k), point on axis (m,k,3)) by broadcasting (4.16–4.19)."""
    u = b - a
    uu = np.einsum("ij,ij->i", u, u)
    w = c[None, :, :] - a[:, None, :]
    t = np.einsum("mkj,mj->mk", w, u) / np.where(uu > 1e-24, uu, 1.0)[:, None]
    t = np.where(uu[:, None] > 1e-24, np.clip(t, 0.0, 1.0), 0.0)
    p = a[:, None, :] + t[..., None] * u[:, None, :]
    d = np.linalg.norm(p - c[None, :, :], axis=-1) - r[:, None] - rs[None, :]
    return d, t, p
