"""Robot models as data: the YAML schema, its loader and the frozen :class:`RobotModel`.

Every chain is stored in one form, whatever the file used: joint ``i`` (1-based) maps
frame ``i−1`` to frame ``i`` by ``pre_i · Rot(axis_i, q_i) · post_i``.

* URDF-style joints (``convention: urdf``): ``pre`` = origin (xyz, rpy), ``post`` = I.
* Standard D-H rows (``convention: dh``, thesis 3.9): ``pre`` = I, axis = z,
  ``post`` = Rz(θ_offset) Tz(d) Tx(a) Rx(α)  (Rz(q + θ_offset) = Rz(q) Rz(θ_offset)).

Frame indices (used by ``fk_all`` and capsules): 0 = base, i = after joint i, n+1 = tool.

YAML schema (lengths in ``length_unit``, default m; chain angles in rad, written as
numbers or ``pi``-expressions such as ``pi/2``, ``-pi``, ``0.5*pi``)::

    name: elfin5
    base_frame: elfin_base_link
    tool_frame: elfin_tool
    length_unit: m            # or mm
    chain:
      convention: urdf        # or dh
      joints:
        - {name: j1, xyz: [0, 0, 0.22], rpy: [0, 0, 0], axis: [0, 0, 1], link: elfin_link1}
        # dh: - {name: j1, d: 220, a: 0, alpha: pi/2, theta_offset: 0}
    tool: {xyz: [0, 0, 0.2565], rpy: [0, 0, 0]}
    limits:                   # per joint; each key also accepted with a _deg suffix (°, °/s, °/s²)
      lower: [...]; upper: [...]; velocity: [...]; acceleration: [...]
    capsules:
      - {name: upper_arm, frames: [2, 3], radius: 0.059}   # optional: link, offset_a, offset_b
    task_space: [x, y, z, rx, ry, rz]   # rows of [v; ω] used by the numeric IK (default all)
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hrc_kinematics.errors import InvalidRobotModel
from hrc_kinematics.limits import InvalidJointLimits, JointLimits
from hrc_kinematics.transforms import homogeneous, rot_x, rot_z, rpy_to_matrix

FloatArray = NDArray[np.float64]

__all__ = ["TASK_ROWS", "CapsuleSpec", "JointLimits", "RobotModel", "model_from_mapping"]

TASK_ROWS = {"x": 0, "y": 1, "z": 2, "rx": 3, "ry": 4, "rz": 5}
_LENGTH_UNITS = {"m": 1.0, "mm": 1e-3}
_PI_EXPR = re.compile(r"^\s*([+-]?)\s*(\d*\.?\d*)?\s*\*?\s*pi\s*(?:/\s*(\d+(?:\.\d*)?))?\s*$")


def _ro(a: Any, dtype: Any = float) -> NDArray[Any]:
    arr = np.array(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class CapsuleSpec:
    """A capsule (swept sphere line) between the origins of frames ``frame_a`` and ``frame_b``.

    Attributes:
        name: e.g. ``upper_arm``.
        frame_a: frame index (as in ``fk_all``) of the first segment endpoint.
        frame_b: frame index of the second endpoint.
        radius: capsule radius (m).
        link: frame index the whole segment is rigidly attached to; pass it to
            ``point_jacobian(link, p)`` for points on this capsule. Derived (and checked)
            when the robot is built.
        offset_a: endpoint a in frame ``frame_a`` coordinates (m); zero = the frame origin.
        offset_b: endpoint b in frame ``frame_b`` coordinates (m).
    """

    name: str
    frame_a: int
    frame_b: int
    radius: float
    link: int = -1
    offset_a: tuple[float, float, float] = (0.0, 0.0, 0.0)
    offset_b: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class RobotModel:
    """A serial revolute chain as data (see module docstring for the frame convention)."""

    name: str
    joint_names: tuple[str, ...]
    frame_names: tuple[str, ...]
    pre: FloatArray  # (n, 4, 4)
    axes: FloatArray  # (n, 3) unit joint axes in the frame after ``pre``
    post: FloatArray  # (n, 4, 4)
    tool: FloatArray  # (4, 4) last joint frame → tool point
    limits: JointLimits
    capsules: tuple[CapsuleSpec, ...] = ()
    task_space: tuple[int, ...] = (0, 1, 2, 3, 4, 5)
    convention: str = "urdf"
    source: str = ""
    notes: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("pre", "axes", "post", "tool"):
            object.__setattr__(self, name, _ro(getattr(self, name)))

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joint_names)

    @property
    def base_frame(self) -> str:
        """Name of frame 0."""
        return self.frame_names[0]

    @property
    def tool_frame(self) -> str:
        """Name of frame n+1."""
        return self.frame_names[-1]


# --------------------------------------------------------------------------- validation helpers


class _Reader:
    """Typed field access that raises :class:`InvalidRobotModel` naming file and field."""

    def __init__(self, source: str | Path) -> None:
        self.source = str(source)

    def fail(self, path: str, reason: str) -> InvalidRobotModel:
        return InvalidRobotModel(self.source, path, reason)

    def get(self, d: Any, key: str, path: str, *, default: Any = ...) -> Any:
        if not isinstance(d, dict):
            raise self.fail(path.rsplit(".", 1)[0] or path, f"expected a mapping, got {d!r}")
        if key not in d:
            if default is ...:
                raise self.fail(path, "missing")
            return default
        return d[key]

    def number(self, v: Any, path: str, *, angle: bool = False) -> float:
        if isinstance(v, bool):
            raise self.fail(path, f"expected a number, got {v!r}")
        if isinstance(v, (int, float)):
            x = float(v)
        elif angle and isinstance(v, str) and (m := _PI_EXPR.match(v)):
            sign, coef, den = m.groups()
            x = (float(coef) if coef not in (None, "", ".") else 1.0) * np.pi
            x = -x if sign == "-" else x
            x = x / float(den) if den else x
        else:
            kind = "a number or pi-expression" if angle else "a number"
            raise self.fail(path, f"expected {kind}, got {v!r}")
        if not np.isfinite(x):
            raise self.fail(path, f"must be finite, got {v!r}")
        return x

    def vector(self, v: Any, path: str, size: int, *, angle: bool = False) -> FloatArray:
        if not isinstance(v, (list, tuple)) or len(v) != size:
            raise self.fail(path, f"expected a list of {size} numbers, got {v!r}")
        return np.array([self.number(x, f"{path}[{i}]", angle=angle) for i, x in enumerate(v)])

    def string(self, v: Any, path: str) -> str:
        if not isinstance(v, str) or not v.strip():
            raise self.fail(path, f"expected a non-empty string, got {v!r}")
        return v


def _read_limits(rd: _Reader, raw: Any, n: int) -> JointLimits:
    scale = {"lower": 1.0, "upper": 1.0, "velocity": 1.0, "acceleration": 1.0}
    values: dict[str, FloatArray] = {}
    if not isinstance(raw, dict):
        raise rd.fail("limits", f"expected a mapping, got {raw!r}")
    for key in scale:
        have_rad, have_deg = key in raw, f"{key}_deg" in raw
        if have_rad and have_deg:
            raise rd.fail(f"limits.{key}", f"give either {key} or {key}_deg, not both")
        if not (have_rad or have_deg):
            raise rd.fail(f"limits.{key}", "missing")
        k = key if have_rad else f"{key}_deg"
        v = rd.vector(raw[k], f"limits.{k}", n, angle=True)
        values[key] = np.deg2rad(v) if have_deg else v
    if np.any(values["lower"] >= values["upper"]):
        raise rd.fail(
            "limits.lower",
            f"must be below limits.upper per joint: {values['lower']} vs {values['upper']}",
        )
    for key in ("velocity", "acceleration"):
        if np.any(values[key] <= 0.0):
            raise rd.fail(f"limits.{key}", f"must be positive, got {values[key]}")
    try:
        return JointLimits(**values)
    except InvalidJointLimits as exc:
        raise rd.fail("limits", str(exc)) from None


def _transform(rd: _Reader, raw: Any, path: str, length: float) -> FloatArray:
    xyz = rd.vector(rd.get(raw, "xyz", f"{path}.xyz", default=[0, 0, 0]), f"{path}.xyz", 3)
    rpy = rd.vector(
        rd.get(raw, "rpy", f"{path}.rpy", default=[0, 0, 0]), f"{path}.rpy", 3, angle=True
    )
    return homogeneous(rpy_to_matrix(rpy), xyz * length)


def model_from_mapping(raw: Any, source: str | Path) -> RobotModel:
    """Build a :class:`RobotModel` from a parsed YAML mapping; errors name ``source`` and field."""
    rd = _Reader(source)
    if not isinstance(raw, dict):
        raise rd.fail("<root>", f"expected a mapping, got {type(raw).__name__}")
    name = rd.string(rd.get(raw, "name", "name"), "name")
    unit = rd.get(raw, "length_unit", "length_unit", default="m")
    if unit not in _LENGTH_UNITS:
        raise rd.fail("length_unit", f"expected one of {sorted(_LENGTH_UNITS)}, got {unit!r}")
    length = _LENGTH_UNITS[unit]
    chain = rd.get(raw, "chain", "chain")
    conv = rd.get(chain, "convention", "chain.convention")
    if conv not in ("urdf", "dh"):
        raise rd.fail("chain.convention", f"expected 'urdf' or 'dh', got {conv!r}")
    joints = rd.get(chain, "joints", "chain.joints")
    if not isinstance(joints, list) or not joints:
        raise rd.fail("chain.joints", "expected a non-empty list of joints")
    n = len(joints)
    pre = np.tile(np.eye(4), (n, 1, 1))
    post = np.tile(np.eye(4), (n, 1, 1))
    axes = np.zeros((n, 3))
    names: list[str] = []
    links: list[str] = []
    for i, j in enumerate(joints):
        p = f"chain.joints[{i}]"
        names.append(rd.string(rd.get(j, "name", f"{p}.name"), f"{p}.name"))
        links.append(
            rd.string(rd.get(j, "link", f"{p}.link", default=f"link{i + 1}"), f"{p}.link")
        )
        if conv == "urdf":
            pre[i] = _transform(rd, j, p, length)
            ax = rd.vector(rd.get(j, "axis", f"{p}.axis"), f"{p}.axis", 3)
            norm = np.linalg.norm(ax)
            if norm < 1e-9:
                raise rd.fail(f"{p}.axis", f"must be non-zero, got {ax}")
            axes[i] = ax / norm
        else:
            d = rd.number(rd.get(j, "d", f"{p}.d"), f"{p}.d") * length
            a = rd.number(rd.get(j, "a", f"{p}.a"), f"{p}.a") * length
            alpha = rd.number(rd.get(j, "alpha", f"{p}.alpha"), f"{p}.alpha", angle=True)
            off = rd.number(
                rd.get(j, "theta_offset", f"{p}.theta_offset", default=0.0),
                f"{p}.theta_offset",
                angle=True,
            )
            post[i] = (
                homogeneous(rot_z(off))
                @ homogeneous(p=[0, 0, d])
                @ homogeneous(p=[a, 0, 0])
                @ homogeneous(rot_x(alpha))
            )
            axes[i] = (0.0, 0.0, 1.0)
    if len(set(names)) != n:
        raise rd.fail("chain.joints", f"joint names must be unique, got {names}")
    tool = _transform(rd, rd.get(raw, "tool", "tool", default={}), "tool", length)
    limits = _read_limits(rd, rd.get(raw, "limits", "limits"), n)
    base_frame = rd.string(
        rd.get(raw, "base_frame", "base_frame", default="base_link"), "base_frame"
    )
    tool_frame = rd.string(rd.get(raw, "tool_frame", "tool_frame", default="tool"), "tool_frame")
    caps_raw = rd.get(raw, "capsules", "capsules", default=[])
    if not isinstance(caps_raw, list):
        raise rd.fail("capsules", f"expected a list, got {caps_raw!r}")
    caps = []
    for i, c in enumerate(caps_raw):
        p = f"capsules[{i}]"
        cname = rd.string(rd.get(c, "name", f"{p}.name"), f"{p}.name")
        frames = rd.get(c, "frames", f"{p}.frames")
        if (
            not isinstance(frames, list)
            or len(frames) != 2
            or not all(
                isinstance(f, int) and not isinstance(f, bool) and 0 <= f <= n + 1 for f in frames
            )
        ):
            raise rd.fail(
                f"{p}.frames", f"expected two frame indices in 0..{n + 1}, got {frames!r}"
            )
        radius = rd.number(rd.get(c, "radius", f"{p}.radius"), f"{p}.radius") * length
        if radius <= 0.0:
            raise rd.fail(f"{p}.radius", f"must be positive, got {radius}")
        link = rd.get(c, "link", f"{p}.link", default=-1)
        if not isinstance(link, int) or isinstance(link, bool) or not -1 <= link <= n + 1:
            raise rd.fail(f"{p}.link", f"expected a frame index in 0..{n + 1}, got {link!r}")
        offs = [
            tuple(rd.vector(rd.get(c, k, f"{p}.{k}", default=[0, 0, 0]), f"{p}.{k}", 3) * length)
            for k in ("offset_a", "offset_b")
        ]
        caps.append(CapsuleSpec(cname, frames[0], frames[1], radius, link, offs[0], offs[1]))
    task = rd.get(raw, "task_space", "task_space", default=list(TASK_ROWS))
    if (
        not isinstance(task, list)
        or not task
        or any(t not in TASK_ROWS for t in task)
        or len(set(task)) != len(task)
    ):
        raise rd.fail(
            "task_space", f"expected a list of distinct names from {list(TASK_ROWS)}, got {task!r}"
        )
    return RobotModel(
        name=name,
        joint_names=tuple(names),
        frame_names=(base_frame, *links, tool_frame),
        pre=pre,
        axes=axes,
        post=post,
        tool=tool,
        limits=limits,
        capsules=tuple(caps),
        task_space=tuple(TASK_ROWS[t] for t in task),
        convention=conv,
        source=str(source),
        notes=str(raw.get("notes", "")),
    )
