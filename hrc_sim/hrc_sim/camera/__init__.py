"""A synthetic Intel RealSense D415: organized RGB-D clouds of a table scene with a person.

The person is made of capsules (torso, upper arms, forearms, hands, neck, head, legs) with
skin-coloured forearms, hands and face and a clothed torso, and can reach into the robot's
workspace at a scripted speed. Every frame carries its ground truth (capsules with end-point
velocities, torso plane, per-pixel labels). See README.md next to this file for the model
and its limits.

Example:
    >>> from hrc_sim.camera import SyntheticD415, default_scene
    >>> frame = SyntheticD415(seed=0).render(default_scene(), t=1.0)
"""

from hrc_sim.camera.colours import Material, is_skin_ycbcr, rgb_to_ycbcr
from hrc_sim.camera.errors import CameraError, InvalidCameraConfig, InvalidScene, UnreachableTarget
from hrc_sim.camera.intrinsics import CameraIntrinsics, look_at
from hrc_sim.camera.person import (
    BodyDims,
    Person,
    Reach,
    TruthCapsule,
    reaching_person,
    static_arm_person,
)
from hrc_sim.camera.pointcloud import (
    POINT_DTYPE,
    POINTCLOUD2_FIELDS,
    pack_rgb,
    to_pointcloud_fields,
    unpack_rgb,
)
from hrc_sim.camera.render import Frame, SyntheticD415
from hrc_sim.camera.scene import (
    DEFAULT_EYE,
    DEFAULT_TARGET,
    Scene,
    default_camera_pose,
    default_objects,
    default_scene,
)
from hrc_sim.camera.shapes import Box, Capsule, Cylinder, HalfSpacePlane

__all__ = [
    "DEFAULT_EYE",
    "DEFAULT_TARGET",
    "POINTCLOUD2_FIELDS",
    "POINT_DTYPE",
    "BodyDims",
    "Box",
    "CameraError",
    "CameraIntrinsics",
    "Capsule",
    "Cylinder",
    "Frame",
    "HalfSpacePlane",
    "InvalidCameraConfig",
    "InvalidScene",
    "Material",
    "Person",
    "Reach",
    "Scene",
    "SyntheticD415",
    "TruthCapsule",
    "UnreachableTarget",
    "default_camera_pose",
    "default_objects",
    "default_scene",
    "is_skin_ycbcr",
    "look_at",
    "pack_rgb",
    "reaching_person",
    "rgb_to_ycbcr",
    "static_arm_person",
    "to_pointcloud_fields",
    "unpack_rgb",
]
