"""Elfin 5 and planar robot models, kinematics and capsule geometry for hrc.

``robot = load_robot("elfin5")`` → :class:`Robot` (fk, fk_all, jacobian, point_jacobian,
ik, ik_all, state). Geometry in :mod:`hrc_kinematics.geometry`, trajectories and pose
errors in :mod:`hrc_kinematics.trajectory`, obstacle types in :mod:`hrc_kinematics.obstacles`.
"""

from hrc_kinematics.errors import InvalidRobotModel, KinematicsError, UnsupportedChain
from hrc_kinematics.geometry import (
    CapsuleCapsule,
    CapsulePlane,
    CapsuleSphere,
    capsule_capsule,
    capsule_plane,
    capsule_sphere,
    capsule_sphere_numba,
    point_plane,
)
from hrc_kinematics.ik import IKResult
from hrc_kinematics.limits import JointLimits
from hrc_kinematics.model import CapsuleSpec, RobotModel
from hrc_kinematics.obstacles import HumanModel, Plane, Seeding
from hrc_kinematics.robot import KinematicState, Robot, load_robot, shipped_models
from hrc_kinematics.separation import Separation, separation
from hrc_kinematics.trajectory import LinePoseReference, PoseSample, lspb, pose_error

__all__ = [
    "CapsuleCapsule",
    "CapsulePlane",
    "CapsuleSpec",
    "CapsuleSphere",
    "HumanModel",
    "IKResult",
    "InvalidRobotModel",
    "JointLimits",
    "KinematicState",
    "KinematicsError",
    "LinePoseReference",
    "Plane",
    "PoseSample",
    "Robot",
    "RobotModel",
    "Seeding",
    "Separation",
    "UnsupportedChain",
    "capsule_capsule",
    "capsule_plane",
    "capsule_sphere",
    "capsule_sphere_numba",
    "load_robot",
    "lspb",
    "point_plane",
    "pose_error",
    "separation",
    "shipped_models",
]
