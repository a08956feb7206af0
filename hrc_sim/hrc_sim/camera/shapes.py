"""Scene shapes and their analytic ray intersections, vectorized over pixels.

Shapes are given in the robot base frame (m). For rendering each shape is moved into the
camera's optical frame, where every ray starts at the origin with a unit direction ``rd``;
``intersect`` returns the ray parameter ``t`` (m along the ray, ``inf`` on a miss) and
``normal`` the outward unit normal at given surface points. Formulas follow the classic
closed forms (ray–capsule and ray–capped-cylinder as in Inigo Quilez's notes, slab test for
boxes).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hrc_sim.camera.colours import Material
from hrc_sim.camera.errors import InvalidScene

FloatArray = NDArray[np.float64]

__all__ = ["Box", "Capsule", "Cylinder", "HalfSpacePlane", "Shape", "transform_shape"]


def _vec3(name: str, v: ArrayLike) -> FloatArray:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InvalidScene(name, f"needs a finite 3-vector, got {v!r}")
    return a


def _positive(name: str, what: str, v: float) -> float:
    if not np.isfinite(v) or v <= 0:
        raise InvalidScene(name, f"{what} must be finite and > 0, got {v}")
    return float(v)


@dataclass(frozen=True)
class Capsule:
    """Segment a–b swept by a sphere of ``radius`` (m)."""

    name: str
    a: FloatArray
    b: FloatArray
    radius: float
    material: Material

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", _vec3(self.name, self.a))
        object.__setattr__(self, "b", _vec3(self.name, self.b))
        object.__setattr__(self, "radius", _positive(self.name, "radius", self.radius))

    def corners(self) -> FloatArray:
        """Corners (8, 3) of an axis-aligned box enclosing the shape."""
        lo = np.minimum(self.a, self.b) - self.radius
        hi = np.maximum(self.a, self.b) + self.radius
        return _box_corners(lo, hi)

    def intersect(self, rd: FloatArray) -> FloatArray:
        """Ray parameter of the first hit (…,) for unit rays (…, 3) from the origin."""
        a, b, r = self.a, self.b, self.radius
        ba = b - a
        oa = -a
        baba = float(ba @ ba)
        baoa = float(ba @ oa)
        oaoa = float(oa @ oa)
        bard = rd @ ba
        rdoa = rd @ oa
        qa = baba - bard * bard
        qb = baba * rdoa - baoa * bard
        qc = baba * oaoa - baoa * baoa - r * r * baba
        h = qb * qb - qa * qc
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (-qb - np.sqrt(h)) / qa
            y = baoa + t * bard
            body = (h >= 0) & (y > 0) & (y < baba) & (t > 0)
            # End caps: the sphere at a when the cylinder hit is below a, at b otherwise.
            below = y <= 0
            cb = np.where(below, rdoa, -(rd @ b))
            cc = np.where(below, oaoa, float(b @ b)) - r * r
            hs = cb * cb - cc
            ts = -cb - np.sqrt(hs)
            cap = (h >= 0) & ~body & (hs > 0) & (ts > 0)
        return np.where(body, t, np.where(cap, ts, np.inf))

    def normal(self, p: FloatArray) -> FloatArray:
        """Outward unit normals (…, 3) at surface points (…, 3)."""
        ba = self.b - self.a
        s = np.clip(((p - self.a) @ ba) / float(ba @ ba), 0.0, 1.0)
        n = p - (self.a + s[..., None] * ba)
        return n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)


@dataclass(frozen=True)
class Box:
    """Oriented box: centre, full ``size`` (m) along its axes, rotation R (columns = axes)."""

    name: str
    center: FloatArray
    size: FloatArray
    material: Material
    rotation: FloatArray = field(default_factory=lambda: np.eye(3))

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec3(self.name, self.center))
        s = _vec3(self.name, self.size)
        if np.any(s <= 0):
            raise InvalidScene(self.name, f"box size must be > 0, got {s}")
        object.__setattr__(self, "size", s)
        R = np.asarray(self.rotation, dtype=float)
        if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-6):
            raise InvalidScene(self.name, "rotation must be a 3×3 rotation matrix")
        object.__setattr__(self, "rotation", R)

    @classmethod
    def from_bounds(cls, name: str, lo: ArrayLike, hi: ArrayLike, material: Material) -> Box:
        """Axis-aligned box between corners ``lo`` and ``hi`` (m)."""
        lo_, hi_ = _vec3(name, lo), _vec3(name, hi)
        return cls(name, (lo_ + hi_) / 2, hi_ - lo_, material)

    def corners(self) -> FloatArray:
        """The box's 8 corners (8, 3)."""
        h = self.size / 2
        return self.center + _box_corners(-h, h) @ self.rotation.T

    def intersect(self, rd: FloatArray) -> FloatArray:
        """Ray parameter of the first hit (…,) for unit rays (…, 3) from the origin."""
        h = self.size / 2
        o = -(self.rotation.T @ self.center)  # ray origin in box coordinates
        d = rd @ self.rotation
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / d
            t1 = (-h - o) * inv
            t2 = (h - o) * inv
        tmin = np.minimum(t1, t2)
        tmax = np.maximum(t1, t2)
        # A ray parallel to a slab gives ±inf or nan there; nan means "inside that slab".
        tmin = np.where(np.isnan(tmin), -np.inf, tmin).max(axis=-1)
        tmax = np.where(np.isnan(tmax), np.inf, tmax).min(axis=-1)
        hit = (tmax >= tmin) & (tmin > 0)
        return np.where(hit, tmin, np.inf)

    def normal(self, p: FloatArray) -> FloatArray:
        """Outward unit normals (…, 3) at surface points (…, 3): the face nearest each point."""
        q = (p - self.center) @ self.rotation / (self.size / 2)
        aq = np.abs(q)
        n_local = np.where(aq >= aq.max(axis=-1, keepdims=True), np.sign(q), 0.0)
        n = n_local @ self.rotation.T
        return n / np.linalg.norm(n, axis=-1, keepdims=True)  # ties (corners) average


@dataclass(frozen=True)
class Cylinder:
    """Capped cylinder with axis a–b and ``radius`` (m) (cans, bottles, posts)."""

    name: str
    a: FloatArray
    b: FloatArray
    radius: float
    material: Material

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", _vec3(self.name, self.a))
        object.__setattr__(self, "b", _vec3(self.name, self.b))
        object.__setattr__(self, "radius", _positive(self.name, "radius", self.radius))
        if np.linalg.norm(self.b - self.a) < 1e-9:
            raise InvalidScene(self.name, "cylinder axis has zero length")

    @classmethod
    def standing(
        cls, name: str, base: ArrayLike, radius: float, height: float, material: Material
    ) -> Cylinder:
        """Vertical cylinder standing on ``base`` (m)."""
        b0 = _vec3(name, base)
        top = b0 + np.array([0.0, 0.0, _positive(name, "height", height)])
        return cls(name, b0, top, radius, material)

    def corners(self) -> FloatArray:
        """Corners (8, 3) of an axis-aligned box enclosing the shape."""
        lo = np.minimum(self.a, self.b) - self.radius
        hi = np.maximum(self.a, self.b) + self.radius
        return _box_corners(lo, hi)

    def intersect(self, rd: FloatArray) -> FloatArray:
        """Ray parameter of the first hit (…,) for unit rays (…, 3) from the origin."""
        a, b, r = self.a, self.b, self.radius
        ba = b - a
        oc = -a
        baba = float(ba @ ba)
        baoc = float(ba @ oc)
        bard = rd @ ba
        k2 = baba - bard * bard
        k1 = baba * (rd @ oc) - baoc * bard
        k0 = baba * float(oc @ oc) - baoc * baoc - r * r * baba
        h = k1 * k1 - k2 * k0
        with np.errstate(divide="ignore", invalid="ignore"):
            sh = np.sqrt(h)
            t = (-k1 - sh) / k2
            y = baoc + t * bard
            body = (h >= 0) & (y > 0) & (y < baba) & (t > 0)
            tc = (np.where(y < 0, 0.0, baba) - baoc) / bard
            cap = (h >= 0) & ~body & (np.abs(k1 + k2 * tc) < sh) & (tc > 0)
        return np.where(body, t, np.where(cap, tc, np.inf))

    def normal(self, p: FloatArray) -> FloatArray:
        """Outward unit normals (…, 3) at surface points (…, 3)."""
        ba = self.b - self.a
        L = float(np.linalg.norm(ba))
        axis = ba / L
        s = (p - self.a) @ axis
        radial = p - self.a - s[..., None] * axis
        rn = np.linalg.norm(radial, axis=-1)
        # A point is on a cap when it is closer (relative) to a cap plane than to the side.
        on_cap = np.minimum(np.abs(s), np.abs(L - s)) < np.abs(self.radius - rn)
        cap_n = np.where((s < L / 2)[..., None], -axis, axis)
        side_n = radial / np.maximum(rn, 1e-12)[..., None]
        return np.where(on_cap[..., None], cap_n, side_n)


@dataclass(frozen=True)
class HalfSpacePlane:
    """Infinite plane n·p + d = 0 (floor, walls), visible from the side n points to."""

    name: str
    normal_vec: FloatArray
    offset: float
    material: Material

    def __post_init__(self) -> None:
        n = _vec3(self.name, self.normal_vec)
        nn = float(np.linalg.norm(n))
        if nn < 1e-9:
            raise InvalidScene(self.name, "plane normal is zero")
        object.__setattr__(self, "normal_vec", n / nn)
        object.__setattr__(self, "offset", float(self.offset) / nn)

    def corners(self) -> None:
        """Planes are unbounded: no culling box."""
        return None

    def intersect(self, rd: FloatArray) -> FloatArray:
        """Ray parameter of the hit (…,) for unit rays (…, 3) from the origin (front side only)."""
        dn = rd @ self.normal_vec
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -self.offset / dn
        return np.where((dn < 0) & (t > 0), t, np.inf)

    def normal(self, p: FloatArray) -> FloatArray:
        """The constant plane normal, broadcast to (…, 3)."""
        return np.broadcast_to(self.normal_vec, p.shape)


Shape = Capsule | Box | Cylinder | HalfSpacePlane


def _box_corners(lo: FloatArray, hi: FloatArray) -> FloatArray:
    idx = np.array([[i >> 2 & 1, i >> 1 & 1, i & 1] for i in range(8)], dtype=bool)
    return np.where(idx, hi, lo)


def transform_shape(shape: Shape, R: FloatArray, p: FloatArray) -> Shape:
    """The shape moved by x ↦ R x + p (used to go from the base to the optical frame)."""
    if isinstance(shape, Capsule | Cylinder):
        return type(shape)(
            shape.name, R @ shape.a + p, R @ shape.b + p, shape.radius, shape.material
        )
    if isinstance(shape, Box):
        return Box(
            shape.name, R @ shape.center + p, shape.size, shape.material, R @ shape.rotation
        )
    n = R @ shape.normal_vec
    return HalfSpacePlane(shape.name, n, shape.offset - float(n @ p), shape.material)
