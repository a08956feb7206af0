"""CasADi expressions for the NMPC: forward kinematics, capsule geometry and smooth distances.

The forward kinematics is built from the same chain data that :mod:`hrc_kinematics` loads
(joint ``i`` maps frame ``i−1`` to frame ``i`` by ``pre_i · Rot(axis_i, q_i) · post_i``;
frame ``n+1`` = frame ``n`` · tool), so there is one source of truth for the robot model; a
test checks it against ``robot.fk_all`` at random ``q``.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

__all__ = [
    "Chain",
    "capsule_endpoints",
    "capsule_plane_rows",
    "fk_all",
    "orientation_residual",
    "rotation_weights",
    "segment_sphere_sq_distance",
]


@dataclass(frozen=True)
class Chain:
    """The kinematic data the symbolic model needs (read from a robot model).

    Attributes:
        pre: (n, 4, 4) fixed transform before each joint rotation.
        axes: (n, 3) unit joint axes in the frame after ``pre``.
        post: (n, 4, 4) fixed transform after each joint rotation.
        tool: (4, 4) last joint frame → tool point.
        capsule_frames: (m, 2) frame indices (as in ``fk_all``) of each capsule's endpoints.
        capsule_offsets: (m, 2, 3) endpoint positions in those frames (m).
        capsule_radii: (m,) capsule radii (m).
        capsule_names: capsule names, for diagnostics.
    """

    pre: FloatArray
    axes: FloatArray
    post: FloatArray
    tool: FloatArray
    capsule_frames: NDArray[np.int64]
    capsule_offsets: FloatArray
    capsule_radii: FloatArray
    capsule_names: tuple[str, ...]

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.axes.shape[0])

    @property
    def m(self) -> int:
        """Number of capsules."""
        return int(self.capsule_radii.shape[0])

    @classmethod
    def from_robot(cls, robot: object) -> Chain:
        """Read the chain from an ``hrc_kinematics`` robot (or its ``RobotModel``)."""
        model = getattr(robot, "model", robot)
        caps = tuple(getattr(robot, "capsules", getattr(model, "capsules", ())))
        moving = getattr(robot, "moving_capsules", None)
        if moving is not None:  # a link-0 capsule: no joint moves it, no distance row
            caps = tuple(caps[i] for i in moving)
        return cls(
            pre=np.asarray(model.pre, dtype=float),
            axes=np.asarray(model.axes, dtype=float),
            post=np.asarray(model.post, dtype=float),
            tool=np.asarray(getattr(robot, "tool", model.tool), dtype=float),
            capsule_frames=np.array(
                [[c.frame_a, c.frame_b] for c in caps], dtype=np.int64
            ).reshape(-1, 2),
            capsule_offsets=np.array(
                [[c.offset_a, c.offset_b] for c in caps], dtype=float
            ).reshape(-1, 2, 3),
            capsule_radii=np.array([c.radius for c in caps], dtype=float),
            capsule_names=tuple(c.name for c in caps),
        )

    def digest(self) -> bytes:
        """Bytes that identify the chain (for the code-generation cache key)."""
        parts = (
            self.pre,
            self.axes,
            self.post,
            self.tool,
            self.capsule_frames,
            self.capsule_offsets,
            self.capsule_radii,
        )
        return (
            b"".join(np.ascontiguousarray(p).tobytes() for p in parts)
            + "|".join(self.capsule_names).encode()
        )


def _rot_axis(axis: FloatArray, q: ca.SX) -> ca.SX:
    """Symbolic 4×4 rotation by ``q`` about a constant unit ``axis`` (Rodrigues)."""
    k = np.asarray(axis, dtype=float)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    R = ca.DM(np.eye(3)) + ca.sin(q) * ca.DM(K) + (1.0 - ca.cos(q)) * ca.DM(K @ K)
    T = ca.SX.eye(4)
    T[:3, :3] = R
    return T


def fk_all(chain: Chain, q: ca.SX) -> list[ca.SX]:
    """Frames 0..n+1 (4×4 each) as CasADi expressions of ``q`` (n,), same indexing as ``fk_all``."""
    frames = [ca.SX.eye(4)]
    T = ca.SX.eye(4)
    for i in range(chain.n):
        T = ca.mtimes(
            [T, ca.DM(chain.pre[i]), _rot_axis(chain.axes[i], q[i]), ca.DM(chain.post[i])]
        )
        frames.append(T)
    frames.append(ca.mtimes(T, ca.DM(chain.tool)))
    return frames


def capsule_endpoints(chain: Chain, frames: list[ca.SX]) -> list[tuple[ca.SX, ca.SX]]:
    """Segment endpoints (a, b) of every capsule from the symbolic frames."""
    ends = []
    for (fa, fb), (oa, ob) in zip(chain.capsule_frames, chain.capsule_offsets, strict=True):
        Ta, Tb = frames[int(fa)], frames[int(fb)]
        a = Ta[:3, 3] + ca.mtimes(Ta[:3, :3], ca.DM(oa))
        b = Tb[:3, 3] + ca.mtimes(Tb[:3, :3], ca.DM(ob))
        ends.append((a, b))
    return ends


def segment_sphere_sq_distance(a: ca.SX, b: ca.SX, c: ca.SX) -> ca.SX:
    r"""Squared distance from point ``c`` to segment ``[a, b]``; C¹ in a, b, c.

    .. math::
        t = \mathrm{clamp}\big((c − a)·(b − a) / |b − a|^2, 0, 1\big),\quad
        d^2 = |a + t (b − a) − c|^2

    The clamp uses fmin/fmax; by the envelope theorem ``d²`` has a continuous gradient
    (∂d²/∂t = 0 at an interior minimizer), so gradient-based solvers can use it.
    """
    ab = b - a
    den = ca.fmax(ca.dot(ab, ab), 1e-12)  # degenerate capsule → point
    t = ca.fmin(ca.fmax(ca.dot(c - a, ab) / den, 0.0), 1.0)
    diff = a + t * ab - c
    return ca.dot(diff, diff)


def capsule_plane_rows(a: ca.SX, b: ca.SX, normal: ca.SX, offset: ca.SX) -> ca.SX:
    """Signed distances ``n·a + d`` and ``n·b + d`` of both segment endpoints (2,).

    A capsule is the Minkowski sum of a segment and a ball, so its distance to a half-space
    is the smaller endpoint distance minus the radius: requiring both endpoints ≥ r + d_p is
    exact (thesis 4.64 with a linear-in-endpoint, smooth row).
    """
    return ca.vertcat(ca.dot(normal, a) + offset, ca.dot(normal, b) + offset)


def rotation_weights(w_rot: FloatArray) -> FloatArray:
    r"""Column weights ``D`` so that ``‖(R_dᵀR − I) D‖²_F ≈ Σ w_i θ_i²`` for small errors.

    With ``E ≈ [θ]_×``, ``‖E D‖² = Σ_i θ_i² (S − d_i²)`` where ``S = Σ d_j²``; solving gives
    ``d_i² = Σw/2 − w_i``. Exact when every ``w_i ≤ Σw/2`` (always for equal weights);
    otherwise negative ``d_i²`` are clipped to 0, which raises the weights of the other axes
    (e.g. a planar arm with only ``w_rz``: rotations about x and y cannot occur there anyway).
    """
    w = np.asarray(w_rot, dtype=float).reshape(3)
    d2 = np.clip(0.5 * w.sum() - w, 0.0, None)
    return np.sqrt(d2)


def orientation_residual(R: ca.SX, R_des: ca.SX, col_weights: FloatArray) -> ca.SX:
    r"""Smooth orientation residual ``vec((R_dᵀ R − I) D)`` (9,), used instead of RPY.

    For equal weights ``w``: ``‖·‖² = (w/2) ‖R − R_d‖²_F = 2 w (1 − cos θ)`` — equal to
    ``w θ²`` to second order, smooth everywhere and monotone in θ on [0, π] (unlike the
    rotation vector, whose log map is not smooth at θ = π, or sin θ from the skew part).
    The error is expressed in the desired tool frame.
    """
    E = ca.mtimes(R_des.T, R) - ca.SX.eye(3)
    return ca.vec(ca.mtimes(E, ca.DM(np.diag(col_weights))))
