"""Messages ↔ perception data: PointCloud2 ↔ Cloud, and the human model's RViz markers."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point, Pose, Vector3
from hrc_kinematics.obstacles import HumanModel
from hrc_ros.conversions import (
    CdrPointCloud2,
    arrays_to_pointcloud2,
    pointcloud2_to_arrays,
    quat_z_to,
)
from hrc_ros.stamps import sec_to_stamp, stamp_to_sec
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from hrc_perception.cloud import Cloud

__all__ = ["cloud_from_msg", "cloud_to_msg", "human_markers"]


def cloud_from_msg(msg: PointCloud2 | CdrPointCloud2) -> Cloud:
    """PointCloud2 (or one read in place) → :class:`Cloud` (frame and stamp from the header)."""
    xyz, rgb = pointcloud2_to_arrays(msg)
    return Cloud(xyz=xyz, rgb=rgb, frame=msg.header.frame_id, stamp=stamp_to_sec(msg.header.stamp))


def cloud_to_msg(cloud: Cloud) -> PointCloud2:
    """:class:`Cloud` → PointCloud2 (x, y, z, packed rgb when the cloud has colour)."""
    return arrays_to_pointcloud2(
        cloud.xyz, cloud.rgb, frame_id=cloud.frame, stamp=sec_to_stamp(cloud.stamp)
    )


def human_markers(model: HumanModel, stamp: Time, *, ns: str = "human") -> MarkerArray:
    """Spheres (orange: a person, grey: unknown objects) and torso planes (1 m × 1 m, blue)."""
    header = Header(frame_id=model.frame, stamp=stamp)
    markers = [Marker(header=header, ns=ns, action=Marker.DELETEALL)]
    life = Duration(sec=0, nanosec=500_000_000)
    person_colour = ColorRGBA(r=1.0, g=0.5, b=0.1, a=0.6)
    object_colour = ColorRGBA(r=0.6, g=0.6, b=0.6, a=0.6)
    for k, (c, r, who) in enumerate(zip(model.centers, model.radii, model.person, strict=True)):
        d = float(2 * r)
        markers.append(
            Marker(
                header=header, ns=ns, id=k + 1, type=Marker.SPHERE, action=Marker.ADD,
                pose=Pose(position=Point(x=float(c[0]), y=float(c[1]), z=float(c[2]))),
                scale=Vector3(x=d, y=d, z=d), color=person_colour if who >= 0 else object_colour,
                lifetime=life,
            )
        )  # fmt: skip
    anchor = model.centers.mean(axis=0) if model.n_spheres else np.zeros(3)
    for j, p in enumerate(model.planes):
        o = anchor - p.signed_distance(anchor) * p.normal  # anchor projected onto the plane
        markers.append(
            Marker(
                header=header, ns=ns + "_planes", id=j + 1, type=Marker.CUBE, action=Marker.ADD,
                pose=Pose(position=Point(x=float(o[0]), y=float(o[1]), z=float(o[2])),
                          orientation=quat_z_to(np.asarray(p.normal))),
                scale=Vector3(x=1.0, y=1.0, z=0.005), color=ColorRGBA(r=0.2, g=0.4, b=1.0, a=0.3),
                lifetime=life,
            )
        )  # fmt: skip
    return MarkerArray(markers=markers)
