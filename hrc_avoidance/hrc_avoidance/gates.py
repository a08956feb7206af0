"""Time and plausibility gates on every input of the avoidance loop (pure, no ROS).

A human model or joint state that fails a gate is dropped and counted by reason; the loop
then brakes as for a stale input (it has no fresh one). The gates close the holes found by
hostile inputs (issue 13):

* a stamp more than ``future_skew`` in the future is never fresh (a +1000 s stamp once
  switched the stale-model stop off for good, and its prediction ``c + v·(t − stamp)`` put
  the person far away);
* sphere speed, radius, count and position are bounded by physical defaults (a 1e9 m/s
  velocity predicted the person 730 km away while the arm drove into them);
* the count is checked from the message *before* decoding it (a 1000-sphere model took
  13 ms to decode and the command rate fell to 22 Hz).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from hrc_kinematics.obstacles import HumanModel
from numpy.typing import NDArray

from hrc_avoidance._params import check_numbers

__all__ = ["DropReason", "GateParams", "check_joint_state", "check_model", "check_model_size"]

FloatArray = NDArray[np.float64]


class DropReason(StrEnum):
    """Why an input was dropped (the keys of the status drop counts)."""

    MODEL_FUTURE = "model_future"  # stamp beyond now + future_skew
    MODEL_OLD = "model_old"  # already older than max_model_age on arrival
    MODEL_SIZE = "model_size"  # more spheres or planes than allowed (checked before decoding)
    MODEL_SPEED = "model_speed"  # a sphere faster than max_sphere_speed
    MODEL_RADIUS = "model_radius"  # a sphere larger than max_sphere_radius
    MODEL_POSITION = "model_position"  # a sphere centre outside the workspace
    MODEL_INVALID = "model_invalid"  # malformed message (wrong frame, NaN, …)
    JOINT_FUTURE = "joint_future"
    JOINT_OLD = "joint_old"
    JOINT_JUMP = "joint_jump"  # a position change no joint can make at v_max
    JOINT_INVALID = "joint_invalid"  # malformed message


@dataclass(frozen=True)
class GateParams:
    """Bounds of the gates (SI units); defaults are physical, not tuned.

    Attributes:
        max_model_age: a model older than this (s) at the end of the coming period is stale.
        joint_state_timeout: joint states older than this (s) are stale.
        future_skew: stamps up to this far (s) in the future are accepted (clock skew).
        max_sphere_speed: m/s; a person's hand peaks near 2–3 m/s (ISO 13855: 2.0 m/s).
        max_sphere_radius: m (a torso sphere is ~0.2 m).
        max_spheres: spheres per model (perception sends 10–30).
        max_planes: planes per model.
        workspace_radius: sphere centres within this distance (m) of the robot base.
        joint_jump_margin: rad a joint reading may move beyond ``v_max·Δt`` between readings.
    """

    max_model_age: float = 0.1
    joint_state_timeout: float = 0.1
    future_skew: float = 0.05
    max_sphere_speed: float = 3.0
    max_sphere_radius: float = 0.5
    max_spheres: int = 64
    max_planes: int = 8
    workspace_radius: float = 3.0
    joint_jump_margin: float = 0.05

    def __post_init__(self) -> None:
        zero_ok = ("future_skew", "joint_jump_margin")
        fields = tuple(self.__dataclass_fields__)
        check_numbers(self, fields, positive=[n for n in fields if n not in zero_ok], coerce=False)


def fresh(stamp: float, now: float, max_age: float, skew: float, ahead: float = 0.0) -> bool:
    """True when ``now − stamp`` lies in ``[−skew, max_age − ahead]`` (never for a future stamp)."""
    age = now - stamp
    return math.isfinite(age) and -skew <= age and age + ahead <= max_age


def check_model_size(n_spheres: int, n_planes: int, p: GateParams) -> DropReason | None:
    """The count gate, cheap enough to run on the raw message before decoding it."""
    if n_spheres > p.max_spheres or n_planes > p.max_planes:
        return DropReason.MODEL_SIZE
    return None


def check_model(model: HumanModel, now: float, p: GateParams) -> DropReason | None:
    """Time and plausibility gate of a decoded human model (``None``: accept)."""
    age = now - model.stamp
    if not math.isfinite(age) or age < -p.future_skew:
        return DropReason.MODEL_FUTURE
    if age > p.max_model_age:
        return DropReason.MODEL_OLD
    size = check_model_size(model.n_spheres, len(model.planes), p)
    if size is not None:
        return size
    if model.n_spheres:
        if np.max(np.linalg.norm(model.velocities, axis=1)) > p.max_sphere_speed:
            return DropReason.MODEL_SPEED
        if np.max(model.radii) > p.max_sphere_radius:
            return DropReason.MODEL_RADIUS
        if np.max(np.linalg.norm(model.centers, axis=1)) > p.workspace_radius:
            return DropReason.MODEL_POSITION
    return None


def check_joint_state(
    q: FloatArray,
    stamp: float,
    now: float,
    previous: tuple[FloatArray, float] | None,
    v_max: FloatArray,
    p: GateParams,
) -> DropReason | None:
    """Time and plausibility gate of a joint state (``previous``: the last reading, its stamp).

    A reading outside the position limits is *not* dropped: the loop's commands bring such a
    joint back at bounded speed (:func:`hrc_kinematics.limits.clamp_command`).
    """
    age = now - stamp
    if not math.isfinite(age) or age < -p.future_skew:
        return DropReason.JOINT_FUTURE
    if age > p.joint_state_timeout:
        return DropReason.JOINT_OLD
    if previous is not None:
        q0, t0 = previous
        dt = max(stamp - t0, 0.0)
        if np.any(np.abs(q - q0) > v_max * dt + p.joint_jump_margin):
            return DropReason.JOINT_JUMP
    return None
