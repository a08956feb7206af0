"""Robot self-filter: drop the camera points on the robot's own (inflated) link capsules.

The camera sees the arm too; without this its links become part of the person's cluster as
soon as a hand comes near the tool, and get spheres (measured on the synthetic cell with the
Elfin's tool at the reaching hand: 10 of 22 spheres on the robot without the filter, none with
it). The capsules come from the kinematics at the latest joint state,
``hrc_kinematics`` ``robot.state(q).capsule_segments`` / ``.capsule_radii`` (base frame), and
are inflated by a margin that must cover the joint-state latency (1 m/s × 30 ms = 3 cm) and
the camera calibration error. The cost: human points within the margin of the robot's surface
are removed too (a hand touching the robot loses its touching rim; the rest of the hand keeps
its spheres).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numba
import numpy as np
from hrc_kinematics._numba_cache import flush_stale_caches
from numpy.typing import ArrayLike, NDArray

from hrc_perception.errors import InvalidRobotBody

__all__ = ["RobotBody", "points_off_robot"]

FloatArray = NDArray[np.float64]


class _HasCapsules(Protocol):
    """Anything with the capsules of ``hrc_kinematics.robot.KinematicState``."""

    @property
    def capsule_segments(self) -> FloatArray: ...

    @property
    def capsule_radii(self) -> FloatArray: ...


def _readonly(a: FloatArray) -> FloatArray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class RobotBody:
    """The robot's link capsules in the base frame, inflated for the self-filter.

    Attributes:
        segments: (m, 2, 3) capsule end points a, b in the base frame (m).
        radii: (m,) capsule radii (m).
        margin_m: inflation added to every radius (m).
        stamp: time (s) of the joint state the capsules were computed from (None: unknown).
    """

    segments: FloatArray
    radii: FloatArray
    margin_m: float = 0.03
    stamp: float | None = None

    def __post_init__(self) -> None:
        seg = np.array(self.segments, dtype=float)
        rad = np.array(self.radii, dtype=float).reshape(-1)
        if seg.ndim != 3 or seg.shape[1:] != (2, 3):
            raise InvalidRobotBody(f"segments must be (m, 2, 3), got {seg.shape}")
        if rad.shape[0] != seg.shape[0]:
            raise InvalidRobotBody(f"radii {rad.shape} do not match segments {seg.shape}")
        if not (np.all(np.isfinite(seg)) and np.all(np.isfinite(rad))):
            raise InvalidRobotBody("segments and radii must be finite")
        if np.any(rad < 0):
            raise InvalidRobotBody(f"radii must be >= 0, got {rad.min()}")
        if not (np.isfinite(self.margin_m) and self.margin_m >= 0):
            raise InvalidRobotBody(f"margin_m must be >= 0, got {self.margin_m}")
        object.__setattr__(self, "segments", _readonly(seg))
        object.__setattr__(self, "radii", _readonly(rad))
        object.__setattr__(self, "margin_m", float(self.margin_m))

    @classmethod
    def from_state(
        cls, state: _HasCapsules, margin_m: float = 0.03, stamp: float | None = None
    ) -> RobotBody:
        """From ``hrc_kinematics`` ``robot.state(q)`` (its capsules are in the base frame)."""
        return cls(state.capsule_segments, state.capsule_radii, margin_m, stamp)

    @classmethod
    def from_arrays(
        cls, segments: ArrayLike, radii: ArrayLike, margin_m: float = 0.03
    ) -> RobotBody:
        """From plain (m, 2, 3) end points and (m,) radii."""
        return cls(
            np.asarray(segments, dtype=float).reshape(-1, 2, 3), np.asarray(radii), margin_m
        )

    @property
    def n(self) -> int:
        """Number of capsules."""
        return int(self.radii.shape[0])


@numba.njit(cache=True)
def _off_kernel(points, a, ab, ab2, r2):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Per point: outside every inflated capsule (numba, one pass, no (N, m) temporaries)."""
    n, m = points.shape[0], a.shape[0]
    keep = np.ones(n, dtype=np.bool_)
    for i in range(n):
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        for j in range(m):
            dx, dy, dz = px - a[j, 0], py - a[j, 1], pz - a[j, 2]
            t = (dx * ab[j, 0] + dy * ab[j, 1] + dz * ab[j, 2]) / ab2[j]
            t = min(max(t, 0.0), 1.0)
            ex, ey, ez = dx - t * ab[j, 0], dy - t * ab[j, 1], dz - t * ab[j, 2]
            if ex * ex + ey * ey + ez * ez <= r2[j]:
                keep[i] = False
                break
    return keep


def points_off_robot(points: FloatArray, body: RobotBody) -> NDArray[np.bool_]:
    """(N,) True for points farther than radius + margin from every robot capsule.

    One numba pass (15k points × 3 capsules: 0.15 ms median; the vectorized numpy version with a
    bounding-box prefilter took 2.7 ms on the synthetic cell with the arm in view).
    """
    if points.shape[0] == 0 or body.n == 0:
        return np.ones(points.shape[0], dtype=bool)
    seg = body.segments
    ab = seg[:, 1] - seg[:, 0]
    ab2 = np.maximum((ab * ab).sum(axis=1), 1e-12)
    r = body.radii + body.margin_m
    p = np.ascontiguousarray(points, dtype=np.float64)
    return _off_kernel(p, np.ascontiguousarray(seg[:, 0]), ab, ab2, r * r)


flush_stale_caches(__name__)  # numba checks only this file (hrc_kinematics._numba_cache)
