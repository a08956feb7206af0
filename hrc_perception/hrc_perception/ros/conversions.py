"""Messages ↔ perception data: PointCloud2 ↔ numpy/Cloud, HumanModel ↔ hrc_interfaces, markers.

``sensor_msgs_py`` is not among the ROS 2 wheels, so PointCloud2 is read and written here
through one numpy structured-array view over ``msg.data`` (no per-point Python loop). Packed
colour follows realsense2_camera / PCL: a FLOAT32 (or UINT32) field ``rgb`` whose 4 bytes are,
in memory (little-endian), ``B, G, R, 0``.
"""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from hrc_kinematics.obstacles import HumanModel, Plane, Seeding
from numpy.typing import NDArray
from sensor_msgs.msg import PointCloud2, PointField
from shape_msgs.msg import Plane as PlaneMsg
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from hrc_interfaces.msg import HumanModel as HumanModelMsg
from hrc_interfaces.msg import HumanSphere
from hrc_perception.cloud import Cloud
from hrc_perception.ros.errors import HumanModelMessageError, PointCloudMessageError

__all__ = [
    "arrays_to_pointcloud2",
    "cdr_header_stamp",
    "cloud_from_msg",
    "cloud_to_msg",
    "human_markers",
    "human_model_from_msg",
    "human_model_to_msg",
    "pointcloud2_to_arrays",
    "sec_to_stamp",
    "stamp_to_sec",
]

# PointField.datatype → numpy type (sensor_msgs/PointField constants 1..8).
_NP_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
_POINT_STEP = 16  # x, y, z, rgb float32: what we publish (and realsense2_camera's layout)


def stamp_to_sec(stamp: Time) -> float:
    """builtin_interfaces/Time → seconds (float)."""
    return stamp.sec + stamp.nanosec * 1e-9


def sec_to_stamp(t: float) -> Time:
    """Seconds (float, ≥ 0) → builtin_interfaces/Time, nanoseconds rounded."""
    if not math.isfinite(t) or t < 0:
        raise ValueError(f"a ROS stamp needs finite t >= 0 s, got {t}")
    sec = math.floor(t)
    ns = round((t - sec) * 1e9)  # split first: t * 1e9 would lose ~100 ns at epoch times
    if ns >= 1_000_000_000:
        sec, ns = sec + 1, ns - 1_000_000_000
    return Time(sec=sec, nanosec=ns)


def cdr_header_stamp(data: bytes | memoryview) -> float:
    """Header stamp (s) of a CDR-serialized message whose first field is a std_msgs/Header.

    XCDR1: a 4-byte encapsulation header (byte 1: 0x01 little endian, 0x00 big), then the
    stamp as int32 sec, uint32 nanosec at bytes 4..12 — read without deserializing.

    Raises:
        PointCloudMessageError: too short or not CDR.
    """
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        raise PointCloudMessageError(f"not a CDR message ({len(data)} bytes)")
    order = "little" if data[1] == 1 else "big"
    sec = int.from_bytes(data[4:8], order, signed=True)
    return sec + int.from_bytes(data[8:12], order) * 1e-9


def _field_map(msg: PointCloud2) -> dict[str, PointField]:
    return {f.name: f for f in msg.fields}


def pointcloud2_to_arrays(
    msg: PointCloud2,
) -> tuple[NDArray[np.float32], NDArray[np.uint8] | None]:
    """Decode x, y, z (and packed rgb if present) of a PointCloud2 without a Python loop.

    Organized clouds (height > 1) come back as (H, W, 3) with NaN kept at invalid pixels;
    unorganized clouds (height == 1) as (N, 3) with non-finite points dropped.

    Raises:
        PointCloudMessageError: missing/non-float32 x, y, z, a size that disagrees with the
            header, or no finite point at all.
    """
    fields = _field_map(msg)
    for name in ("x", "y", "z"):
        f = fields.get(name)
        if f is None:
            raise PointCloudMessageError(f"no '{name}' field (fields: {sorted(fields)})")
        if f.datatype != PointField.FLOAT32 or f.count != 1:
            raise PointCloudMessageError(
                f"field '{name}' must be one FLOAT32, got type {f.datatype}"
            )
    h, w, step, row_step = msg.height, msg.width, msg.point_step, msg.row_step
    ends = [f.offset + np.dtype(_NP_TYPES.get(f.datatype, "u1")).itemsize for f in fields.values()]
    if h == 0 or w == 0:
        raise PointCloudMessageError(f"empty cloud ({h} x {w})")
    if step < max(ends) or row_step < w * step or len(msg.data) != h * row_step:
        raise PointCloudMessageError(
            f"sizes disagree: {h} x {w} points, point_step {step}, row_step {row_step}, "
            f"{len(msg.data)} data bytes, fields end at byte {max(ends)}"
        )
    order = ">" if msg.is_bigendian else "<"
    raw = np.frombuffer(msg.data, dtype=np.uint8).reshape(h, row_step)[:, : w * step]
    ox, oy, oz = (fields[n].offset for n in "xyz")
    if oy == ox + 4 and oz == ox + 8:  # the usual layout: one (3,) sub-array, one copy out
        names, formats, offsets = ["xyz"], [(order + "f4", 3)], [ox]
    else:
        names, formats, offsets = ["x", "y", "z"], [order + "f4"] * 3, [ox, oy, oz]
    color = fields.get("rgb") or fields.get("rgba")
    if color is not None and color.datatype in (PointField.FLOAT32, PointField.UINT32):
        names.append("c")
        formats.append(("u1", 4))
        offsets.append(color.offset)
    view = np.ndarray(
        (h, w),
        dtype=np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": step}),
        buffer=np.ascontiguousarray(raw),
    )
    if "xyz" in names:
        xyz = np.ascontiguousarray(view["xyz"], dtype=np.float32)
    else:
        xyz = np.stack([view["x"], view["y"], view["z"]], axis=-1).astype(np.float32)
    rgb = None
    if "c" in names:
        c = view["c"]  # (h, w, 4) bytes in memory order
        rgb = np.ascontiguousarray(c[..., [2, 1, 0]] if order == "<" else c[..., [1, 2, 3]])
    # NaN/inf propagate through the sum: 20x faster than isfinite(xyz).all(-1) on 640x480.
    finite = np.isfinite(xyz @ np.ones(3, np.float32))
    if not finite.any():
        raise PointCloudMessageError(f"no finite point among {h * w}")
    if h == 1:
        xyz, rgb = xyz[0][finite[0]], (None if rgb is None else rgb[0][finite[0]])
    elif not finite.all():  # a pixel with a finite z but x or y inf/NaN is invalid as a whole
        xyz = np.where(finite[..., None], xyz, np.float32(np.nan))
    return xyz, rgb


def arrays_to_pointcloud2(
    xyz: NDArray[np.floating],
    rgb: NDArray[np.uint8] | None = None,
    *,
    frame_id: str,
    stamp: Time,
) -> PointCloud2:
    """Encode (N, 3) or (H, W, 3) points (m) and optional uint8 RGB as an x, y, z, rgb cloud."""
    pts = np.asarray(xyz, dtype=np.float32)
    if pts.ndim not in (2, 3) or pts.shape[-1] != 3:
        raise ValueError(f"xyz must be (N, 3) or (H, W, 3), got {pts.shape}")
    h, w = (1, pts.shape[0]) if pts.ndim == 2 else pts.shape[:2]
    buf = np.zeros((h, w, 4), dtype="<f4")
    buf[..., :3] = pts.reshape(h, w, 3)
    if rgb is not None:
        col = np.asarray(rgb, dtype=np.uint8).reshape(h, w, 3)
        packed = buf.view(np.uint8).reshape(h, w, _POINT_STEP)
        packed[..., 12:15] = col[..., ::-1]  # B, G, R, 0 in memory
    fields = [
        PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
        for i, n in enumerate(("x", "y", "z") + (("rgb",) if rgb is not None else ()))
    ]
    msg = PointCloud2(
        header=Header(frame_id=frame_id, stamp=stamp),
        height=h,
        width=w,
        fields=fields,
        is_bigendian=False,
        point_step=_POINT_STEP,
        row_step=_POINT_STEP * w,
        is_dense=bool(np.isfinite(pts).all()),
    )
    msg.data = buf.tobytes()
    return msg


def cloud_from_msg(msg: PointCloud2) -> Cloud:
    """PointCloud2 → :class:`hrc_perception.cloud.Cloud` (frame and stamp from the header)."""
    xyz, rgb = pointcloud2_to_arrays(msg)
    return Cloud(xyz=xyz, rgb=rgb, frame=msg.header.frame_id, stamp=stamp_to_sec(msg.header.stamp))


def cloud_to_msg(cloud: Cloud) -> PointCloud2:
    """:class:`Cloud` → PointCloud2 (x, y, z, packed rgb when the cloud has colour)."""
    return arrays_to_pointcloud2(
        cloud.xyz, cloud.rgb, frame_id=cloud.frame, stamp=sec_to_stamp(cloud.stamp)
    )


def human_model_to_msg(model: HumanModel) -> HumanModelMsg:
    """:class:`HumanModel` → hrc_interfaces/HumanModel (header stamp = the camera frame's)."""
    spheres = [
        HumanSphere(
            id=int(i),
            center=Point(x=float(c[0]), y=float(c[1]), z=float(c[2])),
            radius=float(r),
            velocity=Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2])),
        )
        for i, c, r, v in zip(model.ids, model.centers, model.radii, model.velocities, strict=True)
    ]
    planes = [PlaneMsg(coef=[*map(float, p.normal), float(p.offset)]) for p in model.planes]
    return HumanModelMsg(
        header=Header(frame_id=model.frame, stamp=sec_to_stamp(model.stamp)),
        spheres=spheres,
        planes=planes,
        plane_inliers=[int(p.inliers) for p in model.planes],
        seeding=str(model.seeding),
        timing_names=list(model.timings_s),
        timing_values=[float(v) for v in model.timings_s.values()],
    )


def human_model_from_msg(msg: HumanModelMsg) -> HumanModel:
    """hrc_interfaces/HumanModel → :class:`HumanModel`, validated.

    Raises:
        HumanModelMessageError: empty frame, unknown seeding, non-finite or negative values,
            zero plane normals, or parallel arrays of different lengths.
    """
    if not msg.header.frame_id:
        raise HumanModelMessageError("header.frame_id is empty (must be the robot base frame)")
    try:
        seeding = Seeding(msg.seeding)
    except ValueError:
        raise HumanModelMessageError(
            f"unknown seeding {msg.seeding!r} (one of {[s.value for s in Seeding]})"
        ) from None
    n_planes = len(msg.planes)
    inliers = list(msg.plane_inliers) or [0] * n_planes
    if len(inliers) != n_planes or len(msg.timing_names) != len(msg.timing_values):
        raise HumanModelMessageError(
            f"{n_planes} planes with {len(msg.plane_inliers)} inlier counts, "
            f"{len(msg.timing_names)} timing names with {len(msg.timing_values)} values"
        )
    s = msg.spheres
    try:
        planes = tuple(
            Plane(np.asarray(p.coef[:3], dtype=float), float(p.coef[3]), int(n))
            for p, n in zip(msg.planes, inliers, strict=True)
        )
        return HumanModel(
            centers=np.array([(q.center.x, q.center.y, q.center.z) for q in s]).reshape(-1, 3),
            radii=np.array([q.radius for q in s], dtype=float),
            velocities=np.array([(q.velocity.x, q.velocity.y, q.velocity.z) for q in s]).reshape(
                -1, 3
            ),
            ids=np.array([q.id for q in s], dtype=np.int64),
            planes=planes,
            stamp=stamp_to_sec(msg.header.stamp),
            frame=msg.header.frame_id,
            seeding=seeding,
            timings_s=dict(zip(msg.timing_names, map(float, msg.timing_values), strict=True)),
        )
    except ValueError as exc:
        raise HumanModelMessageError(str(exc)) from None


def _quat_z_to(n: NDArray[np.float64]) -> Quaternion:
    """Quaternion rotating +z onto unit vector ``n`` (marker orientation)."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, n)
    s, c = float(np.linalg.norm(axis)), float(np.dot(z, n))
    if s < 1e-9:
        return Quaternion(w=1.0) if c > 0 else Quaternion(x=1.0, w=0.0)
    axis /= s
    half = 0.5 * math.atan2(s, c)
    return Quaternion(
        x=float(axis[0] * math.sin(half)),
        y=float(axis[1] * math.sin(half)),
        z=float(axis[2] * math.sin(half)),
        w=math.cos(half),
    )


def human_markers(model: HumanModel, stamp: Time, *, ns: str = "human") -> MarkerArray:
    """Spheres (orange) and torso planes (1 m × 1 m, 5 mm thin patches, blue) for RViz."""
    header = Header(frame_id=model.frame, stamp=stamp)
    markers = [Marker(header=header, ns=ns, action=Marker.DELETEALL)]
    life = Duration(sec=0, nanosec=500_000_000)
    for k, (c, r) in enumerate(zip(model.centers, model.radii, strict=True)):
        d = float(2 * r)
        markers.append(
            Marker(
                header=header, ns=ns, id=k + 1, type=Marker.SPHERE, action=Marker.ADD,
                pose=Pose(position=Point(x=float(c[0]), y=float(c[1]), z=float(c[2]))),
                scale=Vector3(x=d, y=d, z=d), color=ColorRGBA(r=1.0, g=0.5, b=0.1, a=0.6),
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
                          orientation=_quat_z_to(np.asarray(p.normal))),
                scale=Vector3(x=1.0, y=1.0, z=0.005), color=ColorRGBA(r=0.2, g=0.4, b=1.0, a=0.3),
                lifetime=life,
            )
        )  # fmt: skip
    return MarkerArray(markers=markers)
