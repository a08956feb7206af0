"""The one arm ↔ human separation: signed surface distance of the capsules to spheres and planes.

Every metric, report and controller that needs "how far is the arm from the person" calls
:func:`separation` (thesis d_min, 5.2; 4.16–4.19 for capsule–sphere, 4.34 for capsule–plane).
Spheres are predicted to the time asked for with the model's own convention
``c(t) = c + v·(t − stamp)``; ``t = None`` takes the centres as they are.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from hrc_kinematics.geometry import capsule_plane, capsule_sphere
from hrc_kinematics.obstacles import HumanModel

__all__ = ["Separation", "capsule_separations", "separation"]

FloatArray = NDArray[np.float64]


class Separation(NamedTuple):
    """Smallest signed surface distance (m, negative = penetration) and where it is.

    Attributes:
        distance: the distance (``inf`` when the model is empty).
        capsule: index of the arm capsule (−1 when empty).
        obstacle: sphere index ≥ 0, or ``−1 − i`` for plane ``i`` (−1 − len(planes) when empty).
    """

    distance: float
    capsule: int
    obstacle: int


def _segments(arm: Any) -> tuple[FloatArray, FloatArray]:
    """(m, 2, 3) segments and (m,) radii of a kinematic state or a (segments, radii) pair."""
    if isinstance(arm, tuple):
        seg, radii = arm
    else:
        seg, radii = arm.capsule_segments, arm.capsule_radii
    return np.asarray(seg, dtype=float).reshape(-1, 2, 3), np.asarray(radii, dtype=float)


def capsule_separations(arm: Any, human: HumanModel, t: float | None = None) -> FloatArray:
    """(m, k + p) signed distances of every capsule to every sphere, then every plane (m)."""
    seg, radii = _segments(arm)
    a, b = seg[:, 0], seg[:, 1]
    cols = []
    if human.n_spheres:
        c = human.centers if t is None else human.predicted_centers(t)
        cols.append(capsule_sphere(a, b, radii, c, human.radii).distance.reshape(len(radii), -1))
    for plane in human.planes:
        cols.append(capsule_plane(a, b, radii, plane).distance.reshape(-1, 1))
    return np.concatenate(cols, axis=1) if cols else np.zeros((len(radii), 0))


def separation(arm: Any, human: HumanModel, t: float | None = None) -> Separation:
    """Closest signed surface distance between the arm and the human model.

    Args:
        arm: ``robot.state(q)`` (anything with ``capsule_segments`` and ``capsule_radii``)
            or a ``(segments (m, 2, 3), radii (m,))`` pair.
        human: the spheres and planes.
        t: time (s, the model's clock) to predict the spheres to; ``None``: as stored.
    """
    d = capsule_separations(arm, human, t)
    if d.size == 0:
        return Separation(float("inf"), -1, -1 - len(human.planes))
    i, j = np.unravel_index(int(np.argmin(d)), d.shape)
    k = human.n_spheres
    return Separation(float(d[i, j]), int(i), int(j) if j < k else -1 - int(j - k))
