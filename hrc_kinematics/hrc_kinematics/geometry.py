"""Signed surface distances between capsules, spheres and planes (thesis 4.16–4.20, 4.34–4.35).

All functions are vectorized and return the two closest points. Distances are between
*surfaces*: negative means penetration. A capsule (swept sphere line, SSL) is the segment
``a``–``b`` grown by ``r``; ``a == b`` (a degenerate capsule) is a sphere and is handled.

Deviation from the thesis: 4.16–4.19 give centre-to-axis distances compared with
``d_s ≥ r1 + r2``; here the radii are subtracted so every distance has one meaning
(surface gap), and the plane distance 4.35 is signed (``n`` toward the robot) instead of
``|…|`` so a capsule behind the torso plane reads negative.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hrc_kinematics._kernels import capsule_capsule_kernel, capsule_sphere_kernel
from hrc_kinematics.obstacles import Plane

FloatArray = NDArray[np.float64]

__all__ = [
    "CapsuleCapsule",
    "CapsulePlane",
    "CapsuleSphere",
    "capsule_capsule",
    "capsule_plane",
    "capsule_sphere",
    "capsule_sphere_numba",
    "closest_point_on_segment",
    "point_plane",
]


class CapsuleSphere(NamedTuple):
    """Capsule–sphere result, shapes (m, k[, 3]) for m capsules and k spheres.

    Attributes:
        distance: signed surface distance (m), ``‖p_axis − c‖ − r_cap − r_sphere``.
        t: segment parameter of the closest axis point, in [0, 1] (thesis l_par, 4.17–4.18).
        point_on_axis: closest point on the capsule axis (the thesis p_c, 4.18).
        point_on_capsule: closest point on the capsule surface.
        point_on_sphere: closest point on the sphere surface.
        normal: unit vector from the sphere centre toward the capsule axis point.
    """

    distance: FloatArray
    t: FloatArray
    point_on_axis: FloatArray
    point_on_capsule: FloatArray
    point_on_sphere: FloatArray
    normal: FloatArray


class CapsulePlane(NamedTuple):
    """Capsule–plane result, shapes (m[, 3])."""

    distance: FloatArray
    point_on_capsule: FloatArray
    point_on_plane: FloatArray


class CapsuleCapsule(NamedTuple):
    """Pairwise capsule–capsule result, shapes (m1, m2[, 3])."""

    distance: FloatArray
    point_1: FloatArray
    point_2: FloatArray


def _f64(x: ArrayLike, shape: tuple[int, ...], name: str) -> FloatArray:
    arr = np.ascontiguousarray(x, dtype=np.float64)
    try:
        return arr.reshape(shape)
    except ValueError:
        raise ValueError(f"{name} has shape {arr.shape}, expected {shape}") from None


def _caps(a: ArrayLike, b: ArrayLike, r: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    a_ = np.ascontiguousarray(a, dtype=np.float64).reshape(-1, 3)
    m = a_.shape[0]
    b_ = _f64(b, (m, 3), "b")
    r_ = np.ascontiguousarray(np.broadcast_to(np.asarray(r, dtype=np.float64), (m,)))
    return a_, b_, r_


def capsule_sphere_numba(
    a: FloatArray, b: FloatArray, r_cap: FloatArray, centers: FloatArray, radii: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Compiled capsule–sphere kernel without checks: C-contiguous float64 (m,3),(m,3),(m,),(k,3),(k,).

    Returns the fields of :class:`CapsuleSphere` as a plain tuple (for hot loops).
    """
    return capsule_sphere_kernel(a, b, r_cap, centers, radii)


def capsule_sphere(
    a: ArrayLike, b: ArrayLike, r_cap: ArrayLike, centers: ArrayLike, radii: ArrayLike
) -> CapsuleSphere:
    """Distance between m capsules ``a``–``b`` (radius ``r_cap``) and k spheres (4.16–4.19).

    Args:
        a: (m, 3) first segment endpoints (m).
        b: (m, 3) second endpoints.
        r_cap: (m,) capsule radii (or a scalar).
        centers: (k, 3) sphere centres.
        radii: (k,) sphere radii (or a scalar).

    Returns:
        :class:`CapsuleSphere` with (m, k) arrays.
    """
    a_, b_, r_ = _caps(a, b, r_cap)
    c = np.ascontiguousarray(centers, dtype=np.float64).reshape(-1, 3)
    rs = np.ascontiguousarray(np.broadcast_to(np.asarray(radii, dtype=np.float64), (c.shape[0],)))
    return CapsuleSphere(*capsule_sphere_kernel(a_, b_, r_, c, rs))


def closest_point_on_segment(
    a: ArrayLike, b: ArrayLike, p: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Closest point on segments ``a``–``b`` to points ``p`` (broadcast over leading axes) (4.16–4.18).

    Returns:
        ``(t, point)``: parameter in [0, 1] and the point ``a + t (b − a)``.
    """
    a_, b_, p_ = (np.asarray(x, dtype=float) for x in (a, b, p))
    u = b_ - a_
    uu = np.einsum("...i,...i->...", u, u)
    w = np.einsum("...i,...i->...", p_ - a_, u)
    t = np.clip(
        np.divide(w, uu, out=np.zeros(np.broadcast(w, uu).shape), where=uu > 1e-24), 0.0, 1.0
    )
    return t, a_ + t[..., None] * u


def point_plane(points: ArrayLike, plane: Plane) -> FloatArray:
    """Signed distance of points (…, 3) to ``plane``, positive on the robot side (4.35, signed)."""
    return plane.signed_distance(np.asarray(points, dtype=float))


def capsule_plane(a: ArrayLike, b: ArrayLike, r_cap: ArrayLike, plane: Plane) -> CapsulePlane:
    """Signed surface distance of m capsules to a plane, with closest points (4.34–4.35).

    The distance of a segment to a plane is attained at an endpoint (or along the whole
    segment when parallel; then the midpoint is reported).
    """
    a_, b_, r_ = _caps(a, b, r_cap)
    sa = plane.signed_distance(a_)
    sb = plane.signed_distance(b_)
    parallel = np.abs(sa - sb) <= 1e-12
    tsel = np.where(parallel, 0.5, np.where(sa < sb, 0.0, 1.0))
    p = a_ + tsel[:, None] * (b_ - a_)
    s = plane.signed_distance(p)
    n = plane.normal
    return CapsulePlane(
        distance=s - r_,
        point_on_capsule=p - r_[:, None] * n,
        point_on_plane=p - s[:, None] * n,
    )


def capsule_capsule(
    a1: ArrayLike, b1: ArrayLike, r1: ArrayLike, a2: ArrayLike, b2: ArrayLike, r2: ArrayLike
) -> CapsuleCapsule:
    """Pairwise signed surface distance between capsule sets 1 (m1) and 2 (m2)."""
    a1_, b1_, r1_ = _caps(a1, b1, r1)
    a2_, b2_, r2_ = _caps(a2, b2, r2)
    dist, p1, p2, _, _ = capsule_capsule_kernel(a1_, b1_, r1_, a2_, b2_, r2_)
    return CapsuleCapsule(dist, p1, p2)
