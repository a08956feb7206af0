"""Scenes where the obstacle is not a whole, well-seen person (for "perception misses no one").

Each generator draws one member of a family from a seed (positions, sizes, poses vary), in the
shared cell of :func:`hrc_sim.camera.default_scene` (robot on the table top at the origin):

- ``leaning_head``: head, neck, shoulders and upper arms of someone leaning in over the table;
  the torso (leaning 50–75° from vertical) is beyond the workspace, so no torso is in view;
- ``arm_from_outside``: an arm reaching in from beyond the left edge of the default camera's
  image (no body in view);
- ``occluded_person``: a reaching person half hidden behind a tall box on the table;
- ``carried_box``: a person holding a box in front of them at the table;
- ``moved_chair``: a chair on the floor beside the table, at another place in ``empty``
  (with :data:`FLOOR_WORKSPACE`, a workspace down to the floor).

An :class:`ObstacleCase` holds the scene, the same scene without its moving obstacle (for
learning a background model) and the label prefixes of the obstacle's surfaces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hrc_sim.camera.colours import CARDBOARD, SHIRT, SKIN, TABLE, WHITE, Material
from hrc_sim.camera.person import static_arm_person
from hrc_sim.camera.scene import Scene, default_camera_pose, default_objects
from hrc_sim.camera.shapes import Box, Capsule, Shape

__all__ = ["CELL_WORKSPACE", "FLOOR_WORKSPACE", "KINDS", "ObstacleCase", "chair", "obstacle_case"]

FloatArray = NDArray[np.float64]
KINDS = ("leaning_head", "arm_from_outside", "occluded_person", "carried_box", "moved_chair")
# The cell's workspace (robot on the table top at z = 0) and one that reaches down to the floor.
CELL_WORKSPACE = ((-0.45, -0.85, 0.02), (1.10, 0.85, 1.20))
FLOOR_WORKSPACE = ((-0.45, -0.85, -0.72), (1.60, 0.85, 1.20))


@dataclass(frozen=True)
class ObstacleCase:
    """One generated scene.

    Attributes:
        kind: the family (one of :data:`KINDS`).
        scene: the scene with the obstacle.
        empty: the same static scene without it (what a background model is learned from).
        obstacle: label prefixes of the obstacle's surfaces (``Frame.mask(prefix)``).
        workspace: (min, max) corners of the workspace to perceive in (base frame, m).
    """

    kind: str
    scene: Scene
    empty: Scene
    obstacle: tuple[str, ...]
    workspace: tuple[tuple[float, float, float], tuple[float, float, float]] = CELL_WORKSPACE


def _rot_y(a: float) -> FloatArray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def chair(
    name: str, x: float, y: float, yaw: float, floor_z: float, material: Material
) -> list[Box]:
    """A chair on the floor: seat (0.45 m high), back, four legs; ``name/part`` labels."""
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    o = np.array([x, y, floor_z])

    def box(part: str, centre: tuple[float, float, float], size: tuple[float, ...]) -> Box:
        return Box(f"{name}/{part}", o + R @ np.array(centre), size, material, R)

    parts = [
        box("seat", (0.0, 0.0, 0.43), (0.42, 0.42, 0.04)),
        box("back", (0.19, 0.0, 0.68), (0.04, 0.42, 0.46)),
    ]
    for i, (dx, dy) in enumerate(((-0.18, -0.18), (-0.18, 0.18), (0.18, -0.18), (0.18, 0.18))):
        parts.append(box(f"leg_{i}", (dx, dy, 0.205), (0.035, 0.035, 0.41)))
    return parts


def _leaning_head(rng: np.random.Generator, z0: float) -> list[Shape]:
    """Head, neck, shoulders and upper arms leaning in; the torso is beyond the workspace."""
    hx, hy, hz = rng.uniform(0.55, 0.80), rng.uniform(-0.25, 0.25), z0 + rng.uniform(0.40, 0.70)
    r_head = rng.uniform(0.085, 0.11)
    lean = rng.uniform(0.9, 1.3)  # torso axis from vertical (rad): no near-vertical torso front
    head = np.array([hx, hy, hz])
    up = _rot_y(-lean) @ np.array([0.0, 0.0, 1.0])  # body axis, tilted toward the robot (−x)
    neck_base = head - 0.17 * up
    shoulders = neck_base - 0.06 * up
    half = rng.uniform(0.17, 0.21)
    side = np.array([0.0, half, 0.0])
    left, right = shoulders + side, shoulders - side
    hang = np.array([-0.10, 0.0, -0.25])  # upper arms hang down and forward
    return [
        Capsule("person/head", head - 0.04 * up, head + 0.04 * up, r_head, SKIN),
        Capsule("person/neck", neck_base, head - 0.06 * up, 0.055, SKIN),
        Capsule("person/shoulders", left, right, 0.06, SHIRT),
        Capsule("person/left_upper_arm", left, left + hang, 0.05, SHIRT),
        Capsule("person/right_upper_arm", right, right + hang, 0.05, SHIRT),
    ]


def _arm_from_outside(rng: np.random.Generator, z0: float) -> list[Shape]:
    """Upper arm, forearm and hand reaching in from beyond the left edge of the default view.

    The shoulder is placed left of the image of the default camera (``default_camera_pose``:
    ``x / z`` of the optical frame below −0.48 = −cx / fx); the wrist 0.55–0.65 m from it,
    toward the workspace centre.
    """
    T = default_camera_pose()
    eye, right, fwd = T[:3, 3], T[:3, 0], T[:3, 2]
    depth = rng.uniform(1.0, 1.3)
    S = eye + depth * fwd - depth * rng.uniform(0.65, 0.85) * right
    S[2] = max(S[2], z0 + 0.3)
    goal = np.array([rng.uniform(0.3, 0.5), rng.uniform(-0.1, 0.2), z0 + rng.uniform(0.15, 0.3)])
    W = S + rng.uniform(0.55, 0.65) * (goal - S) / np.linalg.norm(goal - S)
    d = W - S
    u = d / float(np.linalg.norm(d))
    E = S + 0.52 * d + np.array([0.0, 0.0, -0.04])
    return [
        Capsule("person/upper_arm", S, E, 0.05, SHIRT),
        Capsule("person/forearm", E, W, 0.04, SKIN),
        Capsule("person/hand", W, W + 0.08 * u, 0.045, SKIN),
    ]


def obstacle_case(kind: str, seed: int, *, table_height_m: float = 0.75) -> ObstacleCase:
    """One member of the family ``kind`` drawn with ``seed`` (see the module docstring)."""
    rng = np.random.default_rng(seed)
    floor = -table_height_m
    base = default_objects()
    if kind == "leaning_head":
        extra = tuple(_leaning_head(rng, 0.0))
        return ObstacleCase(kind, _scene(base + extra, table_height_m), _scene(base, table_height_m),
                            ("person/",))  # fmt: skip
    if kind == "arm_from_outside":
        extra = tuple(_arm_from_outside(rng, 0.0))
        return ObstacleCase(kind, _scene(base + extra, table_height_m), _scene(base, table_height_m),
                            ("person/",))  # fmt: skip
    if kind == "occluded_person":
        h = rng.uniform(0.40, 0.60)
        y0 = rng.uniform(-0.40, -0.25)
        wall = Box.from_bounds("occluder", [0.50, y0, 0.0], [0.62, y0 + 0.40, h], WHITE)
        target = (rng.uniform(0.35, 0.5), rng.uniform(-0.1, 0.15), rng.uniform(0.15, 0.3))
        person = static_arm_person(target, floor_z_m=floor)
        return ObstacleCase(kind, _scene((*base, wall), table_height_m, person),
                            _scene((*base, wall), table_height_m), ("person/",))  # fmt: skip
    if kind == "carried_box":
        target = np.array([rng.uniform(0.45, 0.55), rng.uniform(-0.1, 0.1), rng.uniform(0.2, 0.3)])
        size = rng.uniform(0.18, 0.32, size=3)
        c = target + np.array([-0.02, 0.0, size[2] / 2 + 0.05])
        box = Box("carried_box", c, size, CARDBOARD)
        person = static_arm_person(tuple(target), floor_z_m=floor)
        return ObstacleCase(kind, _scene((*base, box), table_height_m, person),
                            _scene(base, table_height_m), ("person/", "carried_box"))  # fmt: skip
    if kind == "moved_chair":
        a = chair("chair", rng.uniform(0.95, 1.1), rng.uniform(-0.5, -0.2), rng.uniform(-0.5, 0.5),
                  floor, TABLE)  # fmt: skip
        b = chair("chair", rng.uniform(1.0, 1.2), rng.uniform(0.15, 0.45), rng.uniform(-0.5, 0.5),
                  floor, TABLE)  # fmt: skip
        return ObstacleCase(kind, _scene(base + tuple(b), table_height_m),
                            _scene(base + tuple(a), table_height_m), ("chair/",),
                            FLOOR_WORKSPACE)  # fmt: skip
    raise ValueError(f"unknown obstacle case {kind!r}; one of {KINDS}")


def _scene(objects: tuple[Shape, ...], table_height_m: float, person: object = None) -> Scene:
    return Scene(table_height_m=table_height_m, objects=objects, person=person)  # type: ignore[arg-type]
