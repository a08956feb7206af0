"""The scene the synthetic camera looks at: floor, walls, table, objects, a person, the robot.

All in the robot base frame (REP 103, m): the robot stands on the table top at the origin
(as the Elfin in the thesis), z up, the person across the table at x ≈ 0.85 m facing −x.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from hrc_kinematics.obstacles import Plane
from numpy.typing import ArrayLike, NDArray

from hrc_sim.camera.colours import (
    CARDBOARD,
    FLOOR,
    GREEN,
    RED,
    ROBOT,
    TABLE,
    WALL,
    WHITE,
)
from hrc_sim.camera.errors import InvalidScene
from hrc_sim.camera.intrinsics import look_at
from hrc_sim.camera.person import Person, TruthCapsule, reaching_person
from hrc_sim.camera.shapes import Box, Capsule, Cylinder, HalfSpacePlane, Shape

FloatArray = NDArray[np.float64]

__all__ = [
    "DEFAULT_EYE",
    "DEFAULT_TARGET",
    "Scene",
    "default_camera_pose",
    "default_objects",
    "default_scene",
]

DEFAULT_EYE = (-0.35, -1.0, 1.1)  # behind-beside the robot, sees the torso front (m)
DEFAULT_TARGET = (0.50, 0.0, 0.25)  # workspace centre between robot and person (m)


@dataclass(frozen=True)
class Scene:
    """What the camera sees, in the robot base frame.

    Attributes:
        table_height_m: table top above the floor (m); the floor is at
            ``table_top_z_m − table_height_m``.
        table_top_z_m: z of the table top in the base frame (the robot stands on it).
        table_bounds_xy: (x_min, x_max, y_min, y_max) of the table top (m).
        table_thickness_m: thickness of the table top (m).
        objects: boxes, cylinders, capsules on the table.
        person: the person, or None for an empty workspace.
        robot_capsules: the robot's link capsules (a, b, radius) to render (e.g. from
            ``KinematicState.capsule_segments``); labelled ``robot/i``.
        walls: draw the floor and two room walls (else rays that miss see nothing).
        wall_x_m: x of the wall behind the person (m).
        wall_y_m: y of the wall facing the camera (m).
    """

    table_height_m: float = 0.75
    table_top_z_m: float = 0.0
    table_bounds_xy: tuple[float, float, float, float] = (-0.40, 0.72, -0.80, 0.80)
    table_thickness_m: float = 0.04
    objects: tuple[Shape, ...] = ()
    person: Person | None = None
    robot_capsules: tuple[tuple[ArrayLike, ArrayLike, float], ...] = ()
    walls: bool = True
    wall_x_m: float = 2.5
    wall_y_m: float = 2.2

    def __post_init__(self) -> None:
        if not np.isfinite(self.table_height_m) or self.table_height_m <= self.table_thickness_m:
            raise InvalidScene(
                "table", f"table_height_m must exceed the thickness, got {self.table_height_m}"
            )
        x0, x1, y0, y1 = (float(v) for v in self.table_bounds_xy)
        if not (x1 > x0 and y1 > y0):
            raise InvalidScene(
                "table",
                f"table_bounds_xy must be (x_min, x_max, y_min, y_max), got {self.table_bounds_xy}",
            )
        if self.person is not None and abs(self.person.floor_z_m - self.floor_z_m) > 1e-9:
            raise InvalidScene(
                "person",
                f"stands on z = {self.person.floor_z_m} m but the floor is at "
                f"{self.floor_z_m} m (table_top_z_m − table_height_m)",
            )
        object.__setattr__(self, "objects", tuple(self.objects))
        for obj in self.objects:
            if not isinstance(obj, Box | Cylinder | Capsule):
                raise InvalidScene(str(obj), "objects must be Box, Cylinder or Capsule")
        caps = []
        for i, c in enumerate(self.robot_capsules):
            a, b, r = c
            caps.append(
                Capsule(f"robot/{i}", np.asarray(a, float), np.asarray(b, float), float(r), ROBOT)
            )
        object.__setattr__(self, "_robot", tuple(caps))

    @property
    def floor_z_m(self) -> float:
        """Floor height in the base frame (m)."""
        return self.table_top_z_m - self.table_height_m

    @property
    def table_plane(self) -> Plane:
        """The table top as a plane, normal up."""
        return Plane(normal=np.array([0.0, 0.0, 1.0]), offset=-self.table_top_z_m)

    def shapes(self, t: float) -> list[Shape]:
        """Every surface at time t (base frame); names are the per-pixel labels."""
        out: list[Shape] = []
        if self.walls:
            out += [
                HalfSpacePlane("floor", [0.0, 0.0, 1.0], -self.floor_z_m, FLOOR),
                HalfSpacePlane("wall_x", [-1.0, 0.0, 0.0], self.wall_x_m, WALL),
                HalfSpacePlane("wall_y", [0.0, -1.0, 0.0], self.wall_y_m, WALL),
            ]
        x0, x1, y0, y1 = self.table_bounds_xy
        z1 = self.table_top_z_m
        out.append(
            Box.from_bounds("table", [x0, y0, z1 - self.table_thickness_m], [x1, y1, z1], TABLE)
        )
        leg = 0.05
        for i, (x, y) in enumerate(
            ((x0, y0), (x0, y1 - leg), (x1 - leg, y0), (x1 - leg, y1 - leg))
        ):
            out.append(
                Box.from_bounds(
                    f"table_leg_{i}",
                    [x, y, self.floor_z_m],
                    [x + leg, y + leg, z1 - self.table_thickness_m],
                    TABLE,
                )
            )
        out += list(self.objects)
        out += list(self._robot)  # type: ignore[attr-defined]
        if self.person is not None:
            out += [replace(c, name=f"person/{c.name}") for c in self.person.parts(t)]
        return out

    def truth(self, t: float) -> tuple[TruthCapsule, ...]:
        """Ground-truth person capsules at time t (empty without a person)."""
        return () if self.person is None else self.person.truth(t)

    def truth_planes(self, t: float) -> tuple[Plane, ...]:
        """Ground-truth torso plane(s) at time t, normal toward the robot."""
        return () if self.person is None else (self.person.torso_plane(t),)


def default_objects(table_top_z_m: float = 0.0, *, distractor: bool = False) -> tuple[Shape, ...]:
    """A few objects on the table, away from the robot base; ``distractor`` adds a skin-coloured box."""
    z = table_top_z_m
    objs: list[Shape] = [
        Box.from_bounds("box_red", [0.30, -0.55, z], [0.42, -0.45, z + 0.10], RED),
        Cylinder.standing("can_green", [0.55, 0.50, z], 0.035, 0.12, GREEN),
        Box.from_bounds("box_white", [0.05, 0.45, z], [0.20, 0.60, z + 0.06], WHITE),
    ]
    if distractor:
        objs.append(
            Box.from_bounds("cardboard", [0.18, 0.25, z], [0.32, 0.40, z + 0.12], CARDBOARD)
        )
    return tuple(objs)


def default_scene(
    person: Person | None = None, *, distractor: bool = False, table_height_m: float = 0.75
) -> Scene:
    """The standard shared-workspace scene; without ``person`` a 0.5 m/s reach from t = 0.5 s."""
    if person is None:
        person = reaching_person(floor_z_m=-table_height_m)
    return Scene(
        table_height_m=table_height_m,
        objects=default_objects(distractor=distractor),
        person=person,
    )


def default_camera_pose() -> FloatArray:
    """``T_base_camera`` of the default D415 mount: above and beside the shared workspace."""
    return look_at(DEFAULT_EYE, DEFAULT_TARGET)
