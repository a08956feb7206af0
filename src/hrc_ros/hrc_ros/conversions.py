"""Messages shared by the hrc graph ↔ numpy: PointCloud2, HumanModel, JointState.

``sensor_msgs_py`` is not among the ROS 2 wheels, so PointCloud2 is read and written here
through one numpy structured-array view over ``msg.data`` (no per-point Python loop). Packed
colour follows realsense2_camera / PCL: a FLOAT32 (or UINT32) field ``rgb`` whose 4 bytes are,
in memory (little-endian), ``B, G, R, 0``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point, Quaternion, Vector3
from hrc_kinematics.obstacles import HumanModel, Plane, Seeding
from numpy.typing import NDArray
from sensor_msgs.msg import JointState, PointCloud2, PointField
from shape_msgs.msg import Plane as PlaneMsg
from std_msgs.msg import Float64MultiArray, Header, MultiArrayDimension, MultiArrayLayout
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from hrc_interfaces.msg import HumanModel as HumanModelMsg
from hrc_interfaces.msg import HumanSphere
from hrc_ros.errors import (
    HumanModelMessageError,
    JointStateMessageError,
    PointCloudMessageError,
    TrajectoryMessageError,
)
from hrc_ros.stamps import sec_to_stamp, stamp_to_sec

__all__ = [
    "CdrPointCloud2",
    "arrays_to_pointcloud2",
    "forward_position_from_msg",
    "forward_position_to_msg",
    "human_model_from_msg",
    "human_model_to_msg",
    "joint_command_to_msg",
    "joint_state_to_arrays",
    "joint_trajectory_from_msg",
    "joint_trajectory_to_msg",
    "pointcloud2_from_cdr",
    "pointcloud2_to_arrays",
    "quat_z_to",
]

FloatArray = NDArray[np.float64]

# PointField.datatype → numpy type (sensor_msgs/PointField constants 1..8).
_NP_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
_POINT_STEP = 16  # x, y, z, rgb float32: what we publish (and realsense2_camera's layout)


def _field_map(msg: PointCloud2 | CdrPointCloud2) -> dict[str, PointField]:
    return {f.name: f for f in msg.fields}


@dataclass(frozen=True)
class CdrPointCloud2:
    """A serialized PointCloud2 read in place: its fields, and ``data`` a view of the bytes.

    What :func:`pointcloud2_to_arrays` and ``cloud_from_msg`` read of a PointCloud2
    (``header.frame_id`` / ``header.stamp``, sizes, ``fields``, ``data``); from
    :func:`pointcloud2_from_cdr`.
    """

    header: Header
    height: int
    width: int
    fields: tuple[PointField, ...]
    is_bigendian: bool
    point_step: int
    row_step: int
    data: memoryview
    is_dense: bool


def pointcloud2_from_cdr(raw: bytes | memoryview) -> CdrPointCloud2:
    """A CDR-serialized ``sensor_msgs/PointCloud2`` without deserializing its data.

    ``rclpy.serialization.deserialize_message`` copies the point bytes into an
    ``array.array`` (640×480, 4.9 MB: 2.2 ms on this machine); here ``data`` is a view of
    ``raw`` (~20 µs whatever the size). XCDR1 as rmw writes it: a 4-byte encapsulation
    (byte 1: 1 little endian, 0 big), then the fields in order, each aligned to its size
    from byte 4 (strings and sequences: a uint32 length first; strings count their NUL).

    Raises:
        PointCloudMessageError: not CDR, truncated, or lengths that run past the end.
    """
    buf = memoryview(raw).cast("B") if isinstance(raw, memoryview) else memoryview(raw)
    n = len(buf)
    if n < 8 or buf[0] != 0 or buf[1] not in (0, 1):
        raise PointCloudMessageError(f"not a CDR PointCloud2 ({n} bytes)")
    order = "<" if buf[1] == 1 else ">"
    pos = 4

    def take(size: int) -> memoryview:
        nonlocal pos
        if pos + size > n:
            raise PointCloudMessageError(f"CDR PointCloud2 truncated at byte {pos} of {n}")
        out = buf[pos : pos + size]
        pos += size
        return out

    def align(k: int) -> None:
        nonlocal pos
        pos = 4 + (pos - 4 + k - 1) // k * k

    def u32() -> int:
        align(4)
        return int.from_bytes(take(4), "little" if order == "<" else "big")

    def string() -> str:
        size = u32()
        if size == 0:
            return ""
        return bytes(take(size)[:-1]).decode("utf-8", "replace")  # drop the NUL

    sec = u32()
    sec = sec - (1 << 32) if sec >= 1 << 31 else sec  # int32
    stamp = Time(sec=sec, nanosec=u32())
    frame_id = string()
    height, width = u32(), u32()
    count = u32()
    if count > 64:
        raise PointCloudMessageError(f"CDR PointCloud2 with {count} fields")
    fields = []
    for _ in range(count):
        name = string()
        offset = u32()
        datatype = take(1)[0]
        fields.append(PointField(name=name, offset=offset, datatype=datatype, count=u32()))
    is_bigendian = bool(take(1)[0])
    point_step, row_step = u32(), u32()
    size = u32()
    data = take(size)
    is_dense = bool(take(1)[0]) if pos < n else False
    return CdrPointCloud2(Header(frame_id=frame_id, stamp=stamp), height, width, tuple(fields),
                          is_bigendian, point_step, row_step, data, is_dense)  # fmt: skip


def pointcloud2_to_arrays(
    msg: PointCloud2 | CdrPointCloud2,
) -> tuple[NDArray[np.float32], NDArray[np.uint8] | None]:
    """Decode x, y, z (and packed rgb if present) of a PointCloud2 without a Python loop.

    Organized clouds (height > 1) come back as (H, W, 3) with NaN kept at invalid pixels;
    unorganized clouds (height == 1) as (N, 3) with non-finite points dropped (an ``is_dense``
    cloud is not scanned: the crop skips any invalid point it still holds). Little-endian
    x, y, z in a row (realsense2_camera, PCL) are returned as views of ``msg.data`` with its
    strides, no copy (296k points: 0.04 ms; the copying decode took 75 ms on the loaded
    machine, load 6.6; organized 640×480: 0.16 vs 11 ms).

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
    buf = np.frombuffer(msg.data, dtype=np.uint8)
    ox, oy, oz = (fields[n].offset for n in "xyz")
    color = fields.get("rgb") or fields.get("rgba")
    has_c = color is not None and color.datatype in (PointField.FLOAT32, PointField.UINT32)
    if order == "<" and oy == ox + 4 and oz == ox + 8 and ox % 4 == 0 and step % 4 == 0:
        # No copy: (H, W, 3) float32 and (H, W, 3) uint8 views with the message's strides; the
        # colour view reads bytes R, G, B at offsets +2, +1, +0 of B, G, R, A (stride -1).
        xyz = np.ndarray((h, w, 3), np.float32, buf, ox, (row_step, step, 4))
        rgb = None
        if has_c:
            assert color is not None
            rgb = np.ndarray((h, w, 3), np.uint8, buf, color.offset + 2, (row_step, step, -1))
    else:  # big-endian or scattered x, y, z: one structured copy
        raw = np.ascontiguousarray(buf.reshape(h, row_step)[:, : w * step])
        names, formats, offsets = ["x", "y", "z"], [order + "f4"] * 3, [ox, oy, oz]
        if has_c:
            assert color is not None
            names.append("c")
            formats.append(("u1", 4))
            offsets.append(color.offset)
        dt = np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": step})
        view = np.ndarray((h, w), dtype=dt, buffer=raw)
        xyz = np.stack([view["x"], view["y"], view["z"]], axis=-1).astype(np.float32)
        rgb = None
        if has_c:
            c = view["c"]  # (h, w, 4) bytes in memory order
            rgb = np.ascontiguousarray(c[..., [2, 1, 0]] if order == "<" else c[..., [1, 2, 3]])
    if h == 1:
        xyz, rgb = xyz[0], (None if rgb is None else rgb[0])
        if not (msg.is_dense and _finite_sample(xyz)):
            # NaN/inf propagate through the sum: 20x faster than isfinite(xyz).all(-1).
            finite = np.isfinite(xyz @ np.ones(3, np.float32))
            if not finite.all():
                xyz, rgb = xyz[finite], (None if rgb is None else rgb[finite])
        if xyz.shape[0] == 0:
            raise PointCloudMessageError(f"no finite point among {w}")
    elif not np.isfinite(xyz[..., 2]).any():
        raise PointCloudMessageError(f"no finite point among {h * w}")
    return xyz, rgb


def _finite_sample(xyz: NDArray[np.float32]) -> bool:
    """A cheap check of an is_dense claim: every 97th point is finite (the crop skips others)."""
    return bool(np.isfinite(xyz[::97]).all())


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


def human_model_to_msg(model: HumanModel) -> HumanModelMsg:
    """:class:`HumanModel` → hrc_interfaces/HumanModel (header stamp = the camera frame's)."""
    spheres = [
        HumanSphere(
            id=int(i),
            center=Point(x=float(c[0]), y=float(c[1]), z=float(c[2])),
            radius=float(r),
            velocity=Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2])),
            person=int(who),
        )
        for i, c, r, v, who in zip(
            model.ids, model.centers, model.radii, model.velocities, model.person, strict=True
        )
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
            person=np.array([q.person for q in s], dtype=np.int64),
            planes=planes,
            stamp=stamp_to_sec(msg.header.stamp),
            frame=msg.header.frame_id,
            seeding=seeding,
            timings_s=dict(zip(msg.timing_names, map(float, msg.timing_values), strict=True)),
        )
    except ValueError as exc:
        raise HumanModelMessageError(str(exc)) from None


def joint_state_to_arrays(
    msg: JointState, names: Sequence[str], *, need_velocity: bool = False
) -> tuple[FloatArray, FloatArray]:
    """Positions and velocities of ``names`` (in that order) from a JointState.

    Joints not in ``names`` (e.g. a gripper) are ignored. An empty velocity array reads as
    zeros unless ``need_velocity``.

    Raises:
        JointStateMessageError: a joint of ``names`` missing, duplicate names, position or
            velocity length unequal to the names, or a non-finite value.
    """
    got = list(msg.name)
    if len(set(got)) != len(got):
        raise JointStateMessageError(f"duplicate joint names {got}")
    missing = [n for n in names if n not in got]
    if missing:
        raise JointStateMessageError(f"joints {missing} missing (got names {got})")
    pos, vel = np.asarray(msg.position, float), np.asarray(msg.velocity, float)
    if pos.shape != (len(got),):
        raise JointStateMessageError(f"{len(got)} names but {pos.size} positions")
    if vel.size == 0 and not need_velocity:
        vel = np.zeros(len(got))
    elif vel.shape != (len(got),):
        raise JointStateMessageError(f"{len(got)} names but {vel.size} velocities")
    idx = [got.index(n) for n in names]
    q, dq = pos[idx], vel[idx]
    bad = [
        n
        for n, a, b in zip(names, q, dq, strict=True)
        if not (math.isfinite(a) and math.isfinite(b))
    ]
    if bad:
        raise JointStateMessageError(f"non-finite position/velocity of {bad}")
    return q, dq


def joint_command_to_msg(
    names: Sequence[str], q: FloatArray, dq: FloatArray, stamp: Time
) -> JointState:
    """Joint positions + velocities (rad, rad/s) → JointState command."""
    q, dq = np.asarray(q, float), np.asarray(dq, float)
    if q.shape != (len(names),) or dq.shape != (len(names),):
        raise ValueError(f"{len(names)} joints but q {q.shape}, dq {dq.shape}")
    return JointState(
        header=Header(stamp=stamp), name=list(names), position=q.tolist(), velocity=dq.tolist()
    )


def joint_trajectory_to_msg(
    names: Sequence[str], q: FloatArray, dq: FloatArray, lead_s: float
) -> JointTrajectory:
    """One-point trajectory: reach ``q`` with velocity ``dq`` ``lead_s`` after receipt.

    The header stamp is zero, which a JointTrajectoryController reads as "start now": the
    command does not depend on the clocks of the two machines agreeing.
    """
    q, dq = np.asarray(q, float), np.asarray(dq, float)
    if q.shape != (len(names),) or dq.shape != (len(names),):
        raise ValueError(f"{len(names)} joints but q {q.shape}, dq {dq.shape}")
    if not (math.isfinite(lead_s) and lead_s > 0):
        raise ValueError(f"lead must be a finite time > 0 s, got {lead_s}")
    sec = math.floor(lead_s)
    point = JointTrajectoryPoint(
        positions=q.tolist(),
        velocities=dq.tolist(),
        time_from_start=Duration(sec=sec, nanosec=round((lead_s - sec) * 1e9)),
    )
    return JointTrajectory(header=Header(), joint_names=list(names), points=[point])


def joint_trajectory_from_msg(
    msg: JointTrajectory, names: Sequence[str]
) -> tuple[FloatArray, float]:
    """The last point's positions of ``names`` and its time_from_start (s), validated.

    Raises:
        TrajectoryMessageError: no point, a joint of ``names`` missing, wrong lengths,
            non-finite positions or a negative time_from_start.
    """
    got = list(msg.joint_names)
    missing = [n for n in names if n not in got]
    if not msg.points or missing or len(set(got)) != len(got):
        raise TrajectoryMessageError(
            f"{len(msg.points)} points, joints {got} (need {list(names)})"
        )
    p = msg.points[-1]
    pos = np.asarray(p.positions, float)
    if pos.shape != (len(got),) or not np.isfinite(pos).all():
        raise TrajectoryMessageError(f"{len(got)} joints but positions {list(p.positions)}")
    t = p.time_from_start.sec + p.time_from_start.nanosec * 1e-9
    if t < 0:
        raise TrajectoryMessageError(f"negative time_from_start {t} s")
    return pos[[got.index(n) for n in names]], t


def forward_position_to_msg(
    order: Sequence[str], names: Sequence[str], q: FloatArray
) -> Float64MultiArray:
    """Positions ``q`` (by ``names``) as a Float64MultiArray in the controller's joint ``order``."""
    idx = {n: i for i, n in enumerate(names)}
    missing = [n for n in order if n not in idx]
    if missing:
        raise ValueError(f"joints {missing} not in the command (has {list(names)})")
    data = [float(q[idx[n]]) for n in order]
    dim = MultiArrayDimension(label="joints", size=len(order), stride=len(order))
    return Float64MultiArray(layout=MultiArrayLayout(dim=[dim]), data=data)


def forward_position_from_msg(msg: Float64MultiArray, n: int) -> FloatArray:
    """A forward position controller's command: ``n`` finite positions.

    Raises:
        TrajectoryMessageError: another length or a non-finite value.
    """
    q = np.asarray(msg.data, float)
    if q.shape != (n,) or not np.isfinite(q).all():
        raise TrajectoryMessageError(f"need {n} finite positions, got {list(msg.data)}")
    return q


def quat_z_to(n: NDArray[np.float64]) -> Quaternion:
    """The shortest rotation taking +z onto the unit vector ``n`` (marker orientations)."""
    x, y, w = -float(n[1]), float(n[0]), 1.0 + float(n[2])  # (z × n, 1 + z·n), normalized
    if w < 1e-9:  # n = −z: half a turn about x
        return Quaternion(x=1.0, y=0.0, z=0.0, w=0.0)
    r = math.sqrt(x * x + y * y + w * w)
    return Quaternion(x=x / r, y=y / r, z=0.0, w=w / r)
