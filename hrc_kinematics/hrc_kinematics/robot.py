"""The :class:`Robot` (kinematics of one model) and :class:`KinematicState` (everything at one q).

``robot.state(q)`` runs one compiled kernel that computes every frame, the tool Jacobian
(thesis 4.8), the world joint axes/origins and the capsule segments; everything
downstream (point Jacobians of critical points, distances) reads from it.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from hrc_kinematics._kernels import point_jacobians_kernel, state_kernel
from hrc_kinematics.errors import InvalidRobotModel, KinematicsError
from hrc_kinematics.model import CapsuleSpec, JointLimits, RobotModel, model_from_mapping
from hrc_kinematics.urdf import model_from_urdf

if TYPE_CHECKING:
    from hrc_kinematics.ik import IKResult

FloatArray = NDArray[np.float64]

__all__ = ["KinematicState", "Robot", "load_robot", "shipped_models"]


def _ro(a: FloatArray) -> FloatArray:
    a.setflags(write=False)
    return a


class KinematicState:
    """Kinematics of one robot at one joint vector ``q`` (all arrays read-only, base frame).

    Attributes:
        q: (n,) joint positions (rad).
        frames: (n+2, 4, 4) frame 0 = base, i = after joint i, n+1 = tool.
        tool: (4, 4) tool pose.
        jacobian: (6, n) geometric Jacobian at the tool point, rows [v; ω] (thesis 4.8).
        joint_axes: (n, 3) unit joint axes z_{i−1} in the base frame.
        joint_origins: (n, 3) a point on each joint axis, p_{i−1}.
        capsule_segments: (m, 2, 3) capsule endpoints a, b.
        capsule_radii: (m,) capsule radii (m).
    """

    __slots__ = (
        "capsule_radii",
        "capsule_segments",
        "frames",
        "jacobian",
        "joint_axes",
        "joint_origins",
        "q",
        "robot",
        "tool",
    )

    def __init__(self, robot: Robot, q: FloatArray) -> None:
        frames, jac, axes_w, origins_w, segs = state_kernel(
            q, robot._mats, robot._axes, robot._cap_frames, robot._cap_offsets
        )
        self.robot = robot
        self.q = _ro(q)
        self.frames = _ro(frames)
        self.tool = frames[-1]
        self.jacobian = _ro(jac)
        self.joint_axes = axes_w
        self.joint_origins = origins_w
        self.capsule_segments = _ro(segs)
        self.capsule_radii = robot.capsule_radii

    def point_jacobian(self, link: int, p: ArrayLike) -> FloatArray:
        """(3, n) linear Jacobian of world point ``p`` rigid on frame ``link`` (thesis 4.8, 4.20).

        Columns of joints after ``link`` are zero; ``link`` = n+1 (the tool) equals n.
        """
        if not 0 <= link <= self.robot.n + 1:
            raise KinematicsError(f"link {link} is not a frame index in 0..{self.robot.n + 1}")
        pts = np.ascontiguousarray(p, dtype=np.float64).reshape(1, 3)
        links = np.array([link], dtype=np.int64)
        return point_jacobians_kernel(self.joint_axes, self.joint_origins, links, pts)[0]

    def point_jacobians(self, links: ArrayLike, points: ArrayLike) -> FloatArray:
        """(k, 3, n) point Jacobians of k points, point j rigid on frame ``links[j]``.

        ``links`` may be one frame index for all points.
        """
        pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        lk = np.ascontiguousarray(links, dtype=np.int64).reshape(-1)
        if lk.shape[0] == 1 and pts.shape[0] != 1:
            lk = np.full(pts.shape[0], lk[0], dtype=np.int64)
        if lk.shape[0] != pts.shape[0]:
            raise KinematicsError(f"{lk.shape[0]} links for {pts.shape[0]} points")
        if lk.size and (lk.min() < 0 or lk.max() > self.robot.n + 1):
            raise KinematicsError(f"links {lk} must be frame indices in 0..{self.robot.n + 1}")
        return point_jacobians_kernel(self.joint_axes, self.joint_origins, lk, pts)

    def capsule_point_jacobian(self, capsule: int, p: ArrayLike) -> FloatArray:
        """(3, n) Jacobian of point ``p`` on capsule number ``capsule`` (uses its rigid link)."""
        return self.point_jacobian(self.robot.capsules[capsule].link, p)


class Robot:
    """Forward/inverse kinematics of one serial revolute arm (SI units, REP 103 base frame).

    Build with :func:`load_robot`. Attributes mirror the model: ``name``, ``n``,
    ``joint_names``, ``frame_names``, ``base_frame``, ``tool_frame``, ``limits``,
    ``capsules`` (with ``link`` resolved), ``capsule_radii``, ``tool`` (flange → tool
    point), ``task_space`` (rows of [v; ω] the numeric IK and task-space users drive),
    ``moving_capsules`` (indices of the capsules a joint moves: resolved link > 0).
    """

    def __init__(self, model: RobotModel) -> None:
        self.model = model
        self.name = model.name
        self.n = model.n
        self.joint_names = model.joint_names
        self.frame_names = model.frame_names
        self.base_frame = model.base_frame
        self.tool_frame = model.tool_frame
        self.limits: JointLimits = model.limits
        self.tool: FloatArray = model.tool
        self.task_space = model.task_space
        self._pre = np.ascontiguousarray(model.pre, dtype=np.float64)
        self._axes = np.ascontiguousarray(model.axes, dtype=np.float64)
        self._post = np.ascontiguousarray(model.post, dtype=np.float64)
        self._tool = np.ascontiguousarray(model.tool, dtype=np.float64)
        self._mats = np.ascontiguousarray(
            np.concatenate([self._pre, self._post, self._tool[None]])
        )
        self._cap_frames = np.array(
            [[c.frame_a, c.frame_b] for c in model.capsules], dtype=np.int64
        ).reshape(-1, 2)
        self._cap_offsets = np.array(
            [[c.offset_a, c.offset_b] for c in model.capsules], dtype=np.float64
        ).reshape(-1, 2, 3)
        self.capsules: tuple[CapsuleSpec, ...] = self._resolve_capsule_links(model)
        self.capsule_radii = _ro(np.array([c.radius for c in self.capsules], dtype=float))
        #: Indices of the capsules some joint moves (resolved link > 0). A capsule on link 0
        #: (the base, or on the joint-1 axis like elfin5's link 1) has a zero point Jacobian:
        #: no joint can change its distance to anything, so avoidance controllers leave it out
        #: of their rows while every separation metric keeps it.
        self.moving_capsules: tuple[int, ...] = tuple(
            i for i, c in enumerate(self.capsules) if c.link > 0
        )
        self._analytic = None  # built lazily by hrc_kinematics.ik

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, n={self.n}, capsules={[c.name for c in self.capsules]})"

    # ----------------------------------------------------------------- forward kinematics

    def _q(self, q: ArrayLike) -> FloatArray:
        qa = np.array(q, dtype=np.float64).reshape(-1)  # copy: the state owns it
        if qa.shape[0] != self.n:
            raise KinematicsError(f"{self.name}: q has {qa.shape[0]} values, expected {self.n}")
        if not np.isfinite(qa).all():
            raise KinematicsError(f"{self.name}: q is not finite: {qa}")
        return qa

    def state(self, q: ArrayLike) -> KinematicState:
        """Everything at ``q`` in one compiled call (frames, tool Jacobian, capsules)."""
        return KinematicState(self, self._q(q))

    def fk(self, q: ArrayLike) -> FloatArray:
        """(4, 4) tool pose in the base frame."""
        return self.state(q).tool

    def fk_all(self, q: ArrayLike) -> FloatArray:
        """(n+2, 4, 4) poses of base, every joint frame and the tool."""
        return self.state(q).frames

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """(6, n) geometric Jacobian at the tool point, rows [v; ω] (thesis 4.8)."""
        return self.state(q).jacobian

    def task_jacobian(self, q: ArrayLike) -> FloatArray:
        """Rows ``task_space`` of the tool Jacobian (planar3: x, y, ωz)."""
        return self.state(q).jacobian[list(self.task_space)]

    def point_jacobian(self, q: ArrayLike, link: int, p: ArrayLike) -> FloatArray:
        """(3, n) linear Jacobian of world point ``p`` rigid on frame ``link`` (thesis 4.20)."""
        return self.state(q).point_jacobian(link, p)

    def capsule_segments(self, q: ArrayLike) -> FloatArray:
        """(m, 2, 3) capsule endpoints at ``q``."""
        return self.state(q).capsule_segments

    # ----------------------------------------------------------------- inverse kinematics

    def ik(self, T: ArrayLike, q_seed: ArrayLike | None = None, **kwargs: float) -> IKResult:
        """Inverse kinematics of tool pose ``T``: analytic if possible, else DLS numeric.

        See :func:`hrc_kinematics.ik.solve` for keyword options.
        """
        from hrc_kinematics.ik import solve

        return solve(self, T, q_seed, **kwargs)

    def ik_all(self, T: ArrayLike) -> list[FloatArray]:
        """All analytic IK branches within joint limits (spherical-wrist 6R only)."""
        from hrc_kinematics.ik import solve_all

        return solve_all(self, T)

    @property
    def has_analytic_ik(self) -> bool:
        """True for a 6R arm whose axes 1, 2 intersect and axes 4, 5, 6 meet (spherical wrist)."""
        from hrc_kinematics.ik import analytic_solver

        return analytic_solver(self) is not None

    # ----------------------------------------------------------------- helpers

    def random_q(
        self, rng: np.random.Generator, size: int | None = None, margin: float = 0.0
    ) -> FloatArray:
        """Uniform random joint vectors within limits shrunk by ``margin`` rad (±π if unbounded)."""
        lo = np.maximum(self.limits.lower, -np.pi) + margin
        hi = np.minimum(self.limits.upper, np.pi) - margin
        shape = (self.n,) if size is None else (size, self.n)
        return rng.uniform(lo, hi, size=shape)

    def _segments(self, q: FloatArray) -> FloatArray:
        return state_kernel(q, self._mats, self._axes, self._cap_frames, self._cap_offsets)[4]

    def _resolve_capsule_links(self, model: RobotModel) -> tuple[CapsuleSpec, ...]:
        """Find (and check) the frame each capsule segment is rigid on, numerically.

        ``moved`` = the last joint that moves an endpoint; the segment is rigid on frame
        ``moved`` iff that frame's point Jacobian predicts both endpoints' motion (central
        differences). A capsule across a moving joint fails that check.
        """
        if not model.capsules:
            return ()
        rng = np.random.default_rng(0)
        h = 1e-6
        out = []
        for i, c in enumerate(model.capsules):
            q0 = self.random_q(rng)
            seg0 = self._segments(q0)[i]
            moved = 0
            for j in range(self.n):
                q1 = q0.copy()
                q1[j] += 0.3
                if np.abs(self._segments(q1)[i] - seg0).max() > 1e-12:
                    moved = j + 1
            _, _, axes_w, origins_w, _ = state_kernel(
                q0, self._mats, self._axes, self._cap_frames, self._cap_offsets
            )
            Jp = point_jacobians_kernel(
                axes_w, origins_w, np.full(2, moved, dtype=np.int64), seg0.copy()
            )
            for j in range(self.n):
                dq = np.zeros(self.n)
                dq[j] = h
                fd = (self._segments(q0 + dq)[i] - self._segments(q0 - dq)[i]) / (2 * h)  # (2, 3)
                if np.abs(fd - Jp[:, :, j]).max() > 1e-6:
                    raise InvalidRobotModel(
                        model.source,
                        f"capsules[{i}].frames",
                        f"capsule {c.name!r} between frames {c.frame_a} and {c.frame_b} spans a "
                        "moving joint: it is not rigid on any single link",
                    )
            if c.link not in (-1, moved) and not (c.link == self.n + 1 and moved == self.n):
                raise InvalidRobotModel(
                    model.source,
                    f"capsules[{i}].link",
                    f"capsule {c.name!r} is rigid on frame {moved}, not {c.link}",
                )
            out.append(
                CapsuleSpec(c.name, c.frame_a, c.frame_b, c.radius, moved, c.offset_a, c.offset_b)
            )
        return tuple(out)


# --------------------------------------------------------------------------- loading

_MODELS_PACKAGE = "hrc_kinematics.models"


def shipped_models() -> list[str]:
    """Names of the robot models shipped in the package (``load_robot(name)``)."""
    files = resources.files(_MODELS_PACKAGE)
    return sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".yaml"))


def _load_yaml(path: Path | str, text: str) -> RobotModel:
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise InvalidRobotModel(path, "<file>", f"not valid YAML: {exc}") from None
    return model_from_mapping(raw, path)


def load_robot(source: str | Path, **urdf_options: object) -> Robot:
    """Load a robot: a shipped model name (``elfin5``, ``elfin5_thesis``, ``planar3``) or a file.

    Args:
        source: model name, or a path to a ``.yaml`` model or a plain ``.urdf``.
        **urdf_options: passed to :func:`hrc_kinematics.urdf.model_from_urdf` for URDF files
            (``base_link``, ``tip_link``, ``tool_frame``, ``acceleration``).

    Raises:
        InvalidRobotModel: unknown name, unreadable file, or a bad field (named in the message).
    """
    s = str(source)
    if s in shipped_models():
        res = resources.files(_MODELS_PACKAGE) / f"{s}.yaml"
        return Robot(_load_yaml(f"{s}.yaml", res.read_text(encoding="utf-8")))
    path = Path(s)
    suffix = path.suffix.lower()
    if suffix not in (".yaml", ".yml", ".urdf"):
        raise InvalidRobotModel(
            s, "<source>", f"not a shipped model {shipped_models()} nor a .yaml/.urdf file"
        )
    if suffix == ".urdf":
        return Robot(model_from_urdf(path, **urdf_options))  # type: ignore[arg-type]
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InvalidRobotModel(path, "<file>", f"cannot read: {exc.strerror}") from None
    return Robot(_load_yaml(path, text))
