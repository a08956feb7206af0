"""A person made of capsules who stands across the table and reaches into the robot's workspace.

Body frame: origin on the floor under the torso centre, x forward (the way the person faces),
y to the person's left, z up. The torso's front is a plane facing the robot, as the thesis
models it (section 3.2): it is rendered as a rounded box (a rectangle swept by a sphere), and
its ground truth is a row of vertical capsules inside that box (between columns they miss at
most r − √(r² − (s/2)²) ≈ 2 mm of it). Arms are two-link chains solved analytically for a
scripted wrist path; when the target is beyond the arm's reach the torso leans forward about
the hips, progressively with the reach. Ground-truth velocities of the capsule end points are
central differences of this (smooth) script.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, NamedTuple

import numpy as np
from hrc_kinematics.obstacles import Plane
from numpy.typing import ArrayLike, NDArray

from hrc_sim.camera.colours import SHIRT, SKIN, TROUSERS, Material
from hrc_sim.camera.errors import InvalidScene, UnreachableTarget
from hrc_sim.camera.shapes import Box, Capsule

FloatArray = NDArray[np.float64]

__all__ = ["BodyDims", "Person", "Reach", "TruthCapsule", "reaching_person", "static_arm_person"]

_FD_STEP_S = 1e-4  # central-difference step for ground-truth velocities


class TruthCapsule(NamedTuple):
    """A ground-truth body capsule in the robot base frame (m, m/s)."""

    name: str
    a: FloatArray
    b: FloatArray
    radius: float
    velocity_a: FloatArray
    velocity_b: FloatArray


@dataclass(frozen=True)
class BodyDims:
    """Body dimensions (m); heights are above the floor. Adult values, roughly 50th percentile."""

    hip_height_m: float = 0.95
    torso_bottom_m: float = 1.02  # lower end of the torso capsules' axes
    torso_top_m: float = 1.30
    torso_half_width_m: float = 0.12  # outermost torso column axis, ±y
    torso_radius_m: float = 0.10  # half the chest depth
    torso_columns: int = 7  # ground-truth columns filling the rounded-box torso
    shoulder_height_m: float = 1.38
    shoulder_half_width_m: float = 0.20
    neck_m: tuple[float, float] = (1.40, 1.50)
    neck_radius_m: float = 0.055
    head_m: tuple[float, float] = (1.60, 1.68)
    head_radius_m: float = 0.10
    upper_arm_m: float = 0.30
    upper_arm_radius_m: float = 0.05
    forearm_m: float = 0.27
    forearm_radius_m: float = 0.04
    hand_m: float = 0.08
    hand_radius_m: float = 0.045
    leg_half_width_m: float = 0.10
    leg_radius_m: float = 0.08
    # Rest wrist relative to the shoulder (forward, outward, up): forearm roughly level.
    rest_wrist_m: tuple[float, float, float] = (0.31, -0.03, -0.25)

    def __post_init__(self) -> None:
        for name, v in self.__dict__.items():
            vals = np.atleast_1d(np.asarray(v, dtype=float))
            if not np.all(np.isfinite(vals)):
                raise InvalidScene("person", f"body dimension {name} must be finite, got {v}")
        if self.torso_columns < 2:
            raise InvalidScene("person", "torso_columns must be ≥ 2")
        if self.torso_top_m <= self.torso_bottom_m:
            raise InvalidScene("person", "torso_top_m must exceed torso_bottom_m")

    @property
    def arm_reach_m(self) -> float:
        """Shoulder-to-wrist reach (m)."""
        return self.upper_arm_m + self.forearm_m


@dataclass(frozen=True)
class Reach:
    """Scripted straight-line wrist motion at constant speed, then a hold at the target.

    Attributes:
        arm: which arm reaches ("left" or "right", the person's own sides).
        start_s: time the reach starts (s).
        speed_m_s: wrist speed along the line (m/s).
        target: wrist target in the robot base frame (m); the hand extends ~0.12 m beyond.
        max_lean_rad: largest forward lean of the torso allowed to reach the target.
    """

    arm: Literal["left", "right"]
    start_s: float
    speed_m_s: float
    target: FloatArray
    max_lean_rad: float = 0.6

    def __post_init__(self) -> None:
        if self.arm not in ("left", "right"):
            raise InvalidScene("person", f"reach arm must be 'left' or 'right', got {self.arm!r}")
        if not np.isfinite(self.start_s):
            raise InvalidScene("person", f"reach start_s must be finite, got {self.start_s}")
        if not np.isfinite(self.speed_m_s) or self.speed_m_s < 0:
            raise InvalidScene("person", f"reach speed must be ≥ 0 m/s, got {self.speed_m_s}")
        tgt = np.asarray(self.target, dtype=float).reshape(-1)
        if tgt.shape != (3,) or not np.all(np.isfinite(tgt)):
            raise InvalidScene(
                "person", f"reach target must be a finite 3-vector, got {self.target}"
            )
        object.__setattr__(self, "target", tgt)
        if not 0 <= self.max_lean_rad <= 1.2:
            raise InvalidScene(
                "person", f"max_lean_rad must be in [0, 1.2], got {self.max_lean_rad}"
            )


def _rot_y(a: float) -> FloatArray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _elbow(S: FloatArray, W: FloatArray, L1: float, L2: float, pref: FloatArray) -> FloatArray:
    """Elbow of the two-link arm S–E–W, on the side of ``pref`` (law of cosines)."""
    d = W - S
    D = float(np.linalg.norm(d))
    u = d / D
    a = (L1 * L1 - L2 * L2 + D * D) / (2 * D)
    h = np.sqrt(max(L1 * L1 - a * a, 0.0))
    e = pref - (pref @ u) * u
    e /= np.linalg.norm(e)
    return S + a * u + h * e


@dataclass(frozen=True)
class Person:
    """A capsule person standing on the floor, optionally reaching with one arm.

    Attributes:
        position_xy: torso centre on the floor, base frame (m).
        yaw_rad: heading of the person's forward axis (π: facing −x, toward a robot at the origin).
        floor_z_m: floor height in the base frame (m).
        dims: body dimensions.
        reach: scripted reach, or None for a person standing still.
        clothes: torso and upper-arm material (a T-shirt).
        trousers: leg material.
        skin: forearm, hand, neck and face material.
    """

    position_xy: FloatArray = field(default_factory=lambda: np.array([0.85, 0.0]))
    yaw_rad: float = float(np.pi)
    floor_z_m: float = -0.75
    dims: BodyDims = field(default_factory=BodyDims)
    reach: Reach | None = None
    clothes: Material = SHIRT
    trousers: Material = TROUSERS
    skin: Material = SKIN

    def __post_init__(self) -> None:
        p = np.asarray(self.position_xy, dtype=float).reshape(-1)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise InvalidScene("person", f"position_xy must be a finite 2-vector, got {p}")
        object.__setattr__(self, "position_xy", p)
        if not (np.isfinite(self.yaw_rad) and np.isfinite(self.floor_z_m)):
            raise InvalidScene("person", "yaw_rad and floor_z_m must be finite")
        object.__setattr__(self, "_lean_full", self._solve_lean())

    # Public API.

    @property
    def reach_duration_s(self) -> float:
        """Time the wrist takes to reach the target (s); 0 without a reach."""
        if self.reach is None or self.reach.speed_m_s == 0:
            return 0.0
        return self._reach_length() / self.reach.speed_m_s

    def wrist(self, t: float) -> FloatArray:
        """Scripted wrist position of the reaching arm (or the right wrist) at time t (m)."""
        return self._pose(t)[f"{self._reach_arm()}_wrist"]

    def parts(self, t: float) -> tuple[Capsule | Box, ...]:
        """The body's surfaces at time t (base frame), with materials, for rendering.

        The torso is drawn as a rounded box (its rectangle swept by a sphere: one box plus
        four edge capsules, all named ``torso``), so its front is exactly planar.
        """
        d = self.dims
        caps = self._capsules(t)
        out: list[Capsule | Box] = [
            Capsule(name, a, b, r, mat)
            for name, (a, b, r, mat) in caps.items()
            if not name.startswith("torso_")
        ]
        R_lean = _rot_y(float(self._pose(t)["lean"][0]))
        hip = np.array([0.0, 0.0, d.hip_height_m])

        def torso_pt(y: float, z: float) -> FloatArray:
            return self._to_world(hip + R_lean @ (np.array([0.0, y, z]) - hip))

        hw, zb, zt, r = d.torso_half_width_m, d.torso_bottom_m, d.torso_top_m, d.torso_radius_m
        c, s = np.cos(self.yaw_rad), np.sin(self.yaw_rad)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ R_lean
        out.append(
            Box("torso", torso_pt(0.0, (zb + zt) / 2), [2 * r, 2 * hw, zt - zb], self.clothes, R)
        )
        for a, b in (
            ((-hw, zb), (-hw, zt)),
            ((hw, zb), (hw, zt)),
            ((-hw, zb), (hw, zb)),
            ((-hw, zt), (hw, zt)),
        ):
            out.append(Capsule("torso", torso_pt(*a), torso_pt(*b), r, self.clothes))
        return tuple(out)

    def truth(self, t: float) -> tuple[TruthCapsule, ...]:
        """Ground-truth capsules at time t with end-point velocities (central differences)."""
        now, before, after = (
            self._capsules(t),
            self._capsules(t - _FD_STEP_S),
            self._capsules(t + _FD_STEP_S),
        )
        out = []
        for name, (a, b, r, _) in now.items():
            va = (after[name][0] - before[name][0]) / (2 * _FD_STEP_S)
            vb = (after[name][1] - before[name][1]) / (2 * _FD_STEP_S)
            out.append(TruthCapsule(name, a, b, r, va, vb))
        return tuple(out)

    def torso_plane(self, t: float) -> Plane:
        """Plane of the torso's front surface, normal toward the robot (thesis 3.2 plane model)."""
        pose = self._pose(t)
        n = pose["torso_normal"]
        return Plane(normal=n, offset=-float(n @ pose["torso_front"]))

    # Private methods.

    def _reach_arm(self) -> str:
        return self.reach.arm if self.reach is not None else "right"

    def _to_world(self, p_body: FloatArray) -> FloatArray:
        c, s = np.cos(self.yaw_rad), np.sin(self.yaw_rad)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        origin = np.array([self.position_xy[0], self.position_xy[1], self.floor_z_m])
        return origin + p_body @ R.T

    def _shoulder_body(self, side: str, lean: float) -> FloatArray:
        d = self.dims
        sign = 1.0 if side == "left" else -1.0
        hip = np.array([0.0, 0.0, d.hip_height_m])
        s0 = np.array([0.0, sign * d.shoulder_half_width_m, d.shoulder_height_m])
        return hip + _rot_y(lean) @ (s0 - hip)

    def _rest_wrist_body(self, side: str, lean: float) -> FloatArray:
        d = self.dims
        sign = 1.0 if side == "left" else -1.0
        fwd, out, up = d.rest_wrist_m
        hip = np.array([0.0, 0.0, d.hip_height_m])
        s0 = np.array([0.0, sign * d.shoulder_half_width_m, d.shoulder_height_m])
        w0 = s0 + np.array([fwd, sign * out, up])
        return hip + _rot_y(lean) @ (w0 - hip)

    def _reach_length(self) -> float:
        assert_reach = self.reach
        if assert_reach is None:
            return 0.0
        w0 = self._to_world(self._rest_wrist_body(assert_reach.arm, 0.0))
        return float(np.linalg.norm(assert_reach.target - w0))

    def _progress(self, t: float) -> float:
        if self.reach is None or self.reach.speed_m_s == 0:
            return 0.0
        L = self._reach_length()
        if L < 1e-9:
            return 1.0
        return float(np.clip((t - self.reach.start_s) * self.reach.speed_m_s / L, 0.0, 1.0))

    def _wrist_path(self, s: float) -> FloatArray:
        assert self.reach is not None
        w0 = self._to_world(self._rest_wrist_body(self.reach.arm, 0.0))
        return w0 + s * (self.reach.target - w0)

    def _solve_lean(self) -> float:
        """Smallest full lean that keeps the whole wrist path inside the arm's reach."""
        if self.reach is None:
            return 0.0
        d = self.dims
        reach_ok = 0.98 * d.arm_reach_m
        near_ok = abs(d.upper_arm_m - d.forearm_m) + 0.02
        s_grid = np.linspace(0.0, 1.0, 41)
        worst = np.inf
        for lean in np.linspace(0.0, self.reach.max_lean_rad, 61):
            dist = np.array(
                [
                    np.linalg.norm(
                        self._wrist_path(s)
                        - self._to_world(self._shoulder_body(self.reach.arm, lean * s))
                    )
                    for s in s_grid
                ]
            )
            if dist.max() <= reach_ok and dist.min() >= near_ok:
                return float(lean)
            worst = min(worst, float(dist.max()))
        raise UnreachableTarget(tuple(float(v) for v in self.reach.target), worst, d.arm_reach_m)

    def _pose(self, t: float) -> dict[str, FloatArray]:
        d = self.dims
        s = self._progress(t)
        lean = self._lean_full * s
        R = _rot_y(lean)
        hip = np.array([0.0, 0.0, d.hip_height_m])
        out: dict[str, FloatArray] = {}
        for side, sign in (("left", 1.0), ("right", -1.0)):
            S_b = self._shoulder_body(side, lean)
            if self.reach is not None and side == self.reach.arm:
                W = self._wrist_path(s)
            else:
                W = self._to_world(self._rest_wrist_body(side, lean))
            S = self._to_world(S_b)
            # Elbow hangs down and a little outward.
            pref = self._to_world(S_b + R @ np.array([-0.1, sign * 0.5, -1.0])) - S
            E = _elbow(S, W, d.upper_arm_m, d.forearm_m, pref)
            out[f"{side}_shoulder"], out[f"{side}_elbow"], out[f"{side}_wrist"] = S, E, W
        front_b = hip + R @ (
            np.array([d.torso_radius_m, 0.0, (d.torso_bottom_m + d.torso_top_m) / 2]) - hip
        )
        out["torso_front"] = self._to_world(front_b)
        out["torso_normal"] = self._to_world(R @ np.array([1.0, 0.0, 0.0])) - self._to_world(
            np.zeros(3)
        )
        out["lean"] = np.array([lean])
        return out

    def _capsules(self, t: float) -> dict[str, tuple[FloatArray, FloatArray, float, Material]]:
        d = self.dims
        pose = self._pose(t)
        R = _rot_y(float(pose["lean"][0]))
        hip = np.array([0.0, 0.0, d.hip_height_m])

        def torso_pt(p: ArrayLike) -> FloatArray:
            return self._to_world(hip + R @ (np.asarray(p, dtype=float) - hip))

        caps: dict[str, tuple[FloatArray, FloatArray, float, Material]] = {}
        for i, y in enumerate(
            np.linspace(-d.torso_half_width_m, d.torso_half_width_m, d.torso_columns)
        ):
            caps[f"torso_{i}"] = (
                torso_pt([0.0, y, d.torso_bottom_m]),
                torso_pt([0.0, y, d.torso_top_m]),
                d.torso_radius_m,
                self.clothes,
            )
        caps["neck"] = (
            torso_pt([0, 0, d.neck_m[0]]),
            torso_pt([0, 0, d.neck_m[1]]),
            d.neck_radius_m,
            self.skin,
        )
        caps["head"] = (
            torso_pt([0, 0, d.head_m[0]]),
            torso_pt([0, 0, d.head_m[1]]),
            d.head_radius_m,
            self.skin,
        )
        for side in ("left", "right"):
            S, E, W = pose[f"{side}_shoulder"], pose[f"{side}_elbow"], pose[f"{side}_wrist"]
            u = (W - E) / np.linalg.norm(W - E)
            caps[f"{side}_upper_arm"] = (S, E, d.upper_arm_radius_m, self.clothes)
            caps[f"{side}_forearm"] = (E, W, d.forearm_radius_m, self.skin)
            caps[f"{side}_hand"] = (W, W + d.hand_m * u, d.hand_radius_m, self.skin)
        for side, sign in (("left", 1.0), ("right", -1.0)):
            y = sign * d.leg_half_width_m
            caps[f"{side}_leg"] = (
                self._to_world(np.array([0.0, y, d.hip_height_m - 0.03])),
                self._to_world(np.array([0.0, y, d.leg_radius_m])),
                d.leg_radius_m,
                self.trousers,
            )
        return caps


def reaching_person(
    start_s: float = 0.5,
    speed_m_s: float = 0.5,
    target: ArrayLike = (0.40, 0.0, 0.22),
    *,
    arm: Literal["left", "right"] = "right",
    position_xy: ArrayLike = (0.85, 0.0),
    yaw_rad: float = float(np.pi),
    floor_z_m: float = -0.75,
    max_lean_rad: float = 0.6,
    dims: BodyDims | None = None,
) -> Person:
    """A person across the table who reaches one wrist to ``target`` (base frame, m) at a speed.

    Raises:
        UnreachableTarget: if the target is beyond the arm's reach even at ``max_lean_rad``.
        InvalidScene: on non-finite or out-of-range arguments.
    """
    return Person(
        position_xy=np.asarray(position_xy, dtype=float),
        yaw_rad=yaw_rad,
        floor_z_m=floor_z_m,
        dims=dims if dims is not None else BodyDims(),
        reach=Reach(arm, start_s, speed_m_s, np.asarray(target, dtype=float), max_lean_rad),
    )


def static_arm_person(
    target: ArrayLike, *, arm: Literal["left", "right"] = "right", **kwargs: Any
) -> Person:
    """A person holding one wrist still at ``target`` (the thesis' static human arm, 5.5.2).

    The reach is scripted as finished long before t = 0, so every velocity is zero.
    Keyword arguments are those of :func:`reaching_person`.
    """
    return reaching_person(start_s=-1000.0, speed_m_s=1.0, target=target, arm=arm, **kwargs)
