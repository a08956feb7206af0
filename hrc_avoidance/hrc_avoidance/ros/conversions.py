"""Messages ↔ controller data: JointState ↔ arrays, PoseStamped ↔ 4×4, status and capsule markers."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
from hrc_ros.conversions import joint_state_to_arrays, quat_z_to
from hrc_ros.stamps import stamp_to_sec
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from visualization_msgs.msg import Marker, MarkerArray

from hrc_avoidance.interface import ArmState
from hrc_avoidance.loop import LoopStatus
from hrc_avoidance.ros.errors import PoseMessageError
from hrc_interfaces.msg import AvoidanceStatus

__all__ = [
    "CapsuleMarkers",
    "arm_state_from_msg",
    "cdr_first_sequence_length",
    "pose_from_msg",
    "pose_to_msg",
    "status_to_msg",
]

FloatArray = NDArray[np.float64]


def cdr_first_sequence_length(data: bytes | memoryview) -> int:
    """Length of the first sequence after a std_msgs/Header in a CDR message, undecoded.

    XCDR1: 4-byte encapsulation (byte 1: 1 little endian, 0 big), stamp (8 bytes), frame_id
    (uint32 length incl. NUL, bytes), padding to 4, then the sequence length (uint32). For a
    HumanModel that is the sphere count, checked before the message is decoded (a 1000-sphere
    model took 13 ms to decode in Python).

    Raises:
        ValueError: not CDR or too short.
    """
    if len(data) < 16 or data[0] != 0 or data[1] not in (0, 1):
        raise ValueError(f"not a CDR message ({len(data)} bytes)")
    order = "little" if data[1] == 1 else "big"
    n = int.from_bytes(data[12:16], order)
    p = 4 + ((12 + n + 3) // 4) * 4  # body offsets are relative to byte 4
    if len(data) < p + 4:
        raise ValueError(f"CDR message too short ({len(data)} bytes, frame_id {n} bytes)")
    return int.from_bytes(data[p : p + 4], order)


def arm_state_from_msg(msg: JointState, names: Sequence[str]) -> ArmState:
    """JointState → :class:`ArmState` (time from the header stamp)."""
    q, dq = joint_state_to_arrays(msg, names)
    return ArmState(q=q, dq=dq, t=stamp_to_sec(msg.header.stamp))


def pose_from_msg(msg: PoseStamped, frame: str) -> FloatArray:
    """PoseStamped in ``frame`` → 4×4 homogeneous transform (m).

    Raises:
        PoseMessageError: another frame, non-finite values or a zero quaternion.
    """
    if msg.header.frame_id != frame:
        raise PoseMessageError(f"goal must be in frame {frame!r}, got {msg.header.frame_id!r}")
    p, o = msg.pose.position, msg.pose.orientation
    quat = np.array([o.x, o.y, o.z, o.w])
    pos = np.array([p.x, p.y, p.z])
    if not (np.isfinite(quat).all() and np.isfinite(pos).all()) or np.linalg.norm(quat) < 1e-6:
        raise PoseMessageError(f"non-finite position {pos} or invalid quaternion {quat}")
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(quat / np.linalg.norm(quat)).as_matrix()
    T[:3, 3] = pos
    return T


def pose_to_msg(T: FloatArray, frame: str, stamp: Time) -> PoseStamped:
    """4×4 transform → PoseStamped."""
    x, y, z, w = Rotation.from_matrix(np.asarray(T)[:3, :3]).as_quat()
    return PoseStamped(
        header=Header(frame_id=frame, stamp=stamp),
        pose=Pose(
            position=Point(x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
            orientation=Quaternion(x=float(x), y=float(y), z=float(z), w=float(w)),
        ),
    )


def status_to_msg(
    status: LoopStatus,
    *,
    controller: str,
    shield_mode: str,
    frame: str,
    stamp: Time,
    model_latency: float = float("inf"),
    model_stamp: Time | None = None,
) -> AvoidanceStatus:
    """One :class:`~hrc_avoidance.loop.LoopStatus` plus node-level facts → AvoidanceStatus."""
    command = status.command
    return AvoidanceStatus(
        header=Header(frame_id=frame, stamp=stamp),
        controller=controller,
        mode=str(command.mode),
        min_distance=float(command.min_distance),
        closest_link=command.closest_link,
        active=list(command.active),
        solve_time=float(command.solve_time_s),
        fallbacks=int(status.fallbacks),
        controller_errors=int(status.controller_errors),
        stop_reason=str(status.stop_reason),
        shield=str(status.shield),
        shield_mode=str(shield_mode),
        shield_clearance=float(status.shield_clearance),
        shield_interventions=int(status.shield_interventions),
        shield_check_time=float(status.shield_check_s),
        drop_reasons=[k for k, _ in status.drops],
        drop_counts=[int(v) for _, v in status.drops],
        position_error=float(status.position_error),
        orientation_error=float(status.orientation_error),
        model_age=float(status.model_age),
        model_latency=float(model_latency),
        model_stamp=model_stamp if model_stamp is not None else Time(),
        goal_reached=bool(status.goal_reached),
    )


class CapsuleMarkers:
    """Arm capsules (m, 2, 3) as a cylinder plus two end spheres each; the closest in red.

    The MarkerArray is built once and updated in place for every period: a Jazzy Marker
    carries a texture, mesh and UV fields, so building 15 of them (elfin5) took 4.0 ms per
    period in the control process (scipy's align_vectors included), now 0.3 ms. rclpy
    serializes on publish, so updating the same message afterwards is safe.
    """

    RED = (0.9, 0.1, 0.1, 0.7)  # r, g, b, a
    GREY = (0.6, 0.6, 0.7, 0.5)

    def __init__(self, frame: str, ns: str = "arm") -> None:
        self.frame, self.ns = frame, ns
        self.array = MarkerArray()

    def _build(self, n: int) -> None:
        header = Header(frame_id=self.frame)
        self.array = MarkerArray(markers=[
            Marker(header=header, ns=self.ns, id=i,
                   type=Marker.CYLINDER if i % 3 == 0 else Marker.SPHERE, action=Marker.ADD)
            for i in range(3 * n)])  # fmt: skip

    def update(
        self, segments: FloatArray, radii: FloatArray, stamp: Time, closest: int | None = None
    ) -> MarkerArray:
        """The array for these capsules at ``stamp`` (the same object every call)."""
        seg, rad = np.asarray(segments, dtype=float), np.asarray(radii, dtype=float)
        if len(self.array.markers) != 3 * len(rad):
            self._build(len(rad))
        ms = self.array.markers
        for k in range(len(rad)):
            a, b = seg[k]
            axis = b - a
            length = float(np.linalg.norm(axis))
            z = axis / length if length > 1e-9 else np.array([0.0, 0.0, 1.0])
            d = float(2 * rad[k])
            color = self.RED if k == closest else self.GREY
            for j, m in enumerate(ms[3 * k : 3 * k + 3]):
                m.header.stamp = stamp
                p = 0.5 * (a + b) if j == 0 else (a if j == 1 else b)
                m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in p)
                m.scale.x = m.scale.y = d
                m.scale.z = max(length, 1e-4) if j == 0 else d
                m.color.r, m.color.g, m.color.b, m.color.a = color
            ms[3 * k].pose.orientation = quat_z_to(z)
        return self.array
