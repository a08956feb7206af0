"""Obstacle types shared by perception, the controllers and the simulator (SI units, robot base frame).

The human is a union of spheres plus torso planes (thesis 3.2). A plane is stored as a unit
normal ``n`` and offset ``d`` with signed distance ``s(p) = n·p + d``; ``n`` points toward the
robot, so ``s > 0`` on the robot's side (thesis 4.34 with the side made explicit).
Spheres are kept as stacked arrays so every consumer can vectorize over them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class Seeding(StrEnum):
    """How perception found the person (reported with every model)."""

    SKIN = "skin"  # skin-colour seeds confirmed by geometry
    GEOMETRY = "geometry"  # no colour: largest foreground cluster in the workspace
    NONE = "none"  # nothing found
    GROUND_TRUTH = "ground_truth"  # scenario / synthetic ground truth, not perceived


UNKNOWN_OBJECT = (
    -1
)  # HumanModel.person of a sphere on a foreground object not known to be a person


def _readonly(a: FloatArray) -> FloatArray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Plane:
    """A plane ``n·p + d = 0``; ``n`` is a unit normal toward the robot side (m)."""

    normal: FloatArray
    offset: float
    inliers: int = 0

    def __post_init__(self) -> None:
        n = np.asarray(self.normal, dtype=float).reshape(3)
        norm = float(np.linalg.norm(n))
        if not np.isfinite(norm) or norm < 1e-9 or not np.isfinite(self.offset):
            raise ValueError(
                f"plane needs a finite non-zero normal and offset, got {n}, {self.offset}"
            )
        object.__setattr__(self, "normal", _readonly(n / norm))
        object.__setattr__(self, "offset", float(self.offset) / norm)

    def signed_distance(self, points: FloatArray) -> FloatArray:
        """Signed distance of points (…, 3) to the plane, positive on the robot side (m)."""
        return np.asarray(points, dtype=float) @ self.normal + self.offset


@dataclass(frozen=True)
class HumanModel:
    """The person as planes plus a union of spheres, in the robot base frame (m, m/s, s).

    Attributes:
        centers: (k, 3) sphere centres.
        radii: (k,) sphere radii.
        velocities: (k, 3) sphere centre velocities (estimated by tracking, or scripted).
        ids: (k,) track ids, stable across frames.
        planes: torso (and other) planes.
        stamp: time (s) at which the centres were observed; consumers predict
            ``c(t) = c + v·(t − stamp)``.
        frame: frame id of the coordinates (the robot base frame).
        seeding: how the person was found.
        timings_s: per-stage compute times of perception.
        person: (k,) index of the detected person each sphere belongs to, or ``UNKNOWN_OBJECT``
            (-1) for a sphere on a foreground object that is not known to be a person (a
            carried box, a head with no torso in view); both are obstacles. Default: every
            sphere belongs to person 0 (scripted and ground-truth models).
    """

    centers: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    radii: FloatArray = field(default_factory=lambda: np.zeros(0))
    velocities: FloatArray | None = None
    ids: NDArray[np.int64] | None = None
    planes: tuple[Plane, ...] = ()
    stamp: float = 0.0
    frame: str = "base_link"
    seeding: Seeding = Seeding.NONE
    timings_s: dict[str, float] = field(default_factory=dict)
    person: NDArray[np.int64] | None = None

    def __post_init__(self) -> None:
        c = np.asarray(self.centers, dtype=float).reshape(-1, 3)
        r = np.asarray(self.radii, dtype=float).reshape(-1)
        k = c.shape[0]
        v = np.zeros((k, 3)) if self.velocities is None else np.asarray(self.velocities, float)
        ids = np.arange(k) if self.ids is None else np.asarray(self.ids, dtype=np.int64)
        who = np.zeros(k, np.int64) if self.person is None else np.asarray(self.person, np.int64)
        if r.shape != (k,) or v.shape != (k, 3) or ids.shape != (k,) or who.shape != (k,):
            raise ValueError(
                f"human model arrays disagree: centers {c.shape}, radii {r.shape}, "
                f"velocities {v.shape}, ids {ids.shape}, person {who.shape}"
            )
        if np.any(who < UNKNOWN_OBJECT):
            raise ValueError(f"human model person indices must be >= -1, got {who[who < -1]}")
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(r)) and np.all(np.isfinite(v))):
            raise ValueError("human model has non-finite sphere centres, radii or velocities")
        if np.any(r < 0):
            raise ValueError(f"human model has negative sphere radii: {r[r < 0]}")
        arrays = (("centers", c), ("radii", r), ("velocities", v), ("ids", ids), ("person", who))
        for name, arr in arrays:
            object.__setattr__(self, name, _readonly(arr))
        object.__setattr__(self, "planes", tuple(self.planes))
        object.__setattr__(self, "seeding", Seeding(self.seeding))

    @property
    def n_spheres(self) -> int:
        """Number of spheres."""
        return int(self.centers.shape[0])

    @cached_property
    def plane_array(self) -> FloatArray:
        """(P, 4) unit normals and offsets of :attr:`planes`: the compiled kernels' input.

        Built once per model; contiguous and writable, as the kernels were compiled for (not
        to be written).
        """
        return np.ascontiguousarray(
            [[*p.normal, p.offset] for p in self.planes], dtype=np.float64
        ).reshape(-1, 4)

    def predicted_centers(self, t: float) -> FloatArray:
        """Sphere centres predicted at time ``t`` with constant velocity (k, 3)."""
        return self.centers + self.velocities * (t - self.stamp)

    @property
    def is_person(self) -> NDArray[np.bool_]:
        """(k,) True for the spheres of a detected person, False for unknown objects."""
        return self.person >= 0

    @property
    def is_empty(self) -> bool:
        """True when there is nothing to avoid."""
        return self.n_spheres == 0 and not self.planes
