"""Small SE(3)/SO(3) helpers on numpy arrays (rad, m): rpy, axis-angle, exp/log maps."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

__all__ = [
    "homogeneous",
    "matrix_to_rpy",
    "rot_axis",
    "rot_x",
    "rot_y",
    "rot_z",
    "rpy_to_matrix",
    "so3_exp",
    "so3_log",
]


def rot_x(a: float) -> FloatArray:
    """Rotation about x by ``a`` rad."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> FloatArray:
    """Rotation about y by ``a`` rad."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> FloatArray:
    """Rotation about z by ``a`` rad."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_to_matrix(rpy: ArrayLike) -> FloatArray:
    """URDF roll-pitch-yaw (fixed axes x, y, z) to a rotation: ``Rz(y) Ry(p) Rx(r)``."""
    r, p, y = np.asarray(rpy, dtype=float).reshape(3)
    return rot_z(y) @ rot_y(p) @ rot_x(r)


def matrix_to_rpy(R: ArrayLike) -> FloatArray:
    """Inverse of :func:`rpy_to_matrix` (pitch in [-π/2, π/2])."""
    R = np.asarray(R, dtype=float)
    pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    if abs(np.cos(pitch)) < 1e-12:  # gimbal lock: put everything into yaw
        return np.array([0.0, pitch, np.arctan2(-R[0, 1], R[1, 1])])
    return np.array([np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])])


def homogeneous(R: ArrayLike | None = None, p: ArrayLike | None = None) -> FloatArray:
    """4×4 transform from a rotation (3×3) and a translation (3,)."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = np.asarray(R, dtype=float)
    if p is not None:
        T[:3, 3] = np.asarray(p, dtype=float).reshape(3)
    return T


def _skew(w: FloatArray) -> FloatArray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rot_axis(axis: ArrayLike, angle: float) -> FloatArray:
    """Rotation by ``angle`` rad about the unit ``axis`` (Rodrigues)."""
    k = np.asarray(axis, dtype=float).reshape(3)
    return so3_exp(k / np.linalg.norm(k) * angle)


def so3_exp(w: ArrayLike) -> FloatArray:
    """Rotation matrix of the rotation vector ``w`` (rad)."""
    w = np.asarray(w, dtype=float).reshape(3)
    th = float(np.linalg.norm(w))
    K = _skew(w)
    if th < 1e-8:  # second-order Taylor keeps orthogonality to ~1e-16 here
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + np.sin(th) / th * K + (1.0 - np.cos(th)) / th**2 * K @ K


def so3_log(R: ArrayLike) -> FloatArray:
    """Rotation vector (axis·angle, rad, angle in [0, π]) of the rotation matrix ``R``.

    Accurate near 0 and near π (uses the symmetric part there).
    """
    R = np.asarray(R, dtype=float)
    v = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = float(np.linalg.norm(v))  # sin θ
    c = 0.5 * (np.trace(R) - 1.0)  # cos θ
    th = float(np.arctan2(s, c))
    if s < 1e-10 and c > 0.0:  # near identity: log ≈ v
        return v
    if c < -0.7:  # near π: axis from the symmetric part (stable), sign from v
        S = 0.5 * (R + R.T) - c * np.eye(3)  # = (1 − cos θ) k kᵀ
        i = int(np.argmax(np.diag(S)))
        k = S[:, i] / np.sqrt(max(S[i, i], 1e-300))
        k /= np.linalg.norm(k)
        if k @ v < 0.0:
            k = -k
        return k * th
    return v * (th / s)
