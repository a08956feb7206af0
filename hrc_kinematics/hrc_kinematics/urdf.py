"""Read a serial revolute chain from a plain URDF file (origins, axes, limits).

Fixed joints are folded into the next movable joint's origin (or into the tool after the
last one). Only what kinematics needs is read; meshes, inertias and collisions are ignored,
so a URDF gives a robot without capsules unless you add them in a YAML model.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from hrc_kinematics.errors import InvalidRobotModel
from hrc_kinematics.model import JointLimits, RobotModel
from hrc_kinematics.transforms import homogeneous, rpy_to_matrix

__all__ = ["model_from_urdf"]

_MOVABLE = ("revolute", "continuous")


def _floats(src: Path, text: str | None, field: str, size: int, default: str) -> np.ndarray:
    raw = default if text is None else text
    try:
        vals = np.array([float(x) for x in raw.split()])
    except ValueError:
        raise InvalidRobotModel(src, field, f"expected {size} numbers, got {raw!r}") from None
    if vals.shape != (size,) or not np.all(np.isfinite(vals)):
        raise InvalidRobotModel(src, field, f"expected {size} finite numbers, got {raw!r}")
    return vals


def model_from_urdf(
    path: str | Path,
    *,
    base_link: str | None = None,
    tip_link: str | None = None,
    tool_frame: str | None = None,
    acceleration: float = float("inf"),
) -> RobotModel:
    """Build a :class:`RobotModel` from the serial chain ``base_link`` → ``tip_link`` of a URDF.

    Args:
        path: URDF file (plain XML; expand xacro first).
        base_link: frame 0 (default: the root link of the tree).
        tip_link: last link (default: follow the tree from the base, taking the first child
            joint in file order at each link, and stop at a leaf).
        tool_frame: name of the tool frame (default: ``tip_link``).
        acceleration: joint acceleration limit (rad/s²) for every joint; URDF has none.

    Raises:
        InvalidRobotModel: unreadable file, missing/bad fields, prismatic joints, no chain.
    """
    src = Path(path)
    try:
        root = ET.parse(src).getroot()
    except (OSError, ET.ParseError) as exc:
        raise InvalidRobotModel(src, "<file>", f"cannot read URDF: {exc}") from None
    if root.tag != "robot":
        raise InvalidRobotModel(src, "<robot>", f"root element is <{root.tag}>, not <robot>")
    name = root.get("name") or src.stem
    joints: dict[str, list[ET.Element]] = {}
    children: set[str] = set()
    for i, j in enumerate(root.findall("joint")):
        jn = j.get("name") or f"#{i}"
        parent, child = j.find("parent"), j.find("child")
        if parent is None or parent.get("link") is None:
            raise InvalidRobotModel(src, f"joint[{jn}].parent", "missing parent link")
        if child is None or child.get("link") is None:
            raise InvalidRobotModel(src, f"joint[{jn}].child", "missing child link")
        joints.setdefault(parent.get("link", ""), []).append(j)
        children.add(child.get("link", ""))
    links = [ln.get("name", "") for ln in root.findall("link")]
    if base_link is None:
        roots = [ln for ln in links if ln not in children]
        if len(roots) != 1:
            raise InvalidRobotModel(src, "<link>", f"expected one root link, found {roots}")
        base_link = roots[0]
    elif base_link not in links:
        raise InvalidRobotModel(src, "base_link", f"no link named {base_link!r}")

    pre_list, axes, post_list, names, child_links = [], [], [], [], []
    lower, upper, vel = [], [], []
    acc_T = np.eye(4)  # fixed transforms accumulated since the last movable joint
    link = base_link
    while True:
        out = joints.get(link, [])
        if tip_link is not None and link == tip_link:
            break
        if not out:
            if tip_link is not None:
                raise InvalidRobotModel(
                    src, "tip_link", f"{tip_link!r} is not below {base_link!r}"
                )
            break
        j = out[0]
        if tip_link is not None:  # choose the branch that leads to tip_link
            j = next((c for c in out if _leads_to(joints, c, tip_link)), out[0])
        jn = j.get("name", "?")
        jtype = j.get("type")
        org = j.find("origin")
        xyz = _floats(
            src, None if org is None else org.get("xyz"), f"joint[{jn}].origin.xyz", 3, "0 0 0"
        )
        rpy = _floats(
            src, None if org is None else org.get("rpy"), f"joint[{jn}].origin.rpy", 3, "0 0 0"
        )
        T = acc_T @ homogeneous(rpy_to_matrix(rpy), xyz)
        if jtype == "fixed":
            acc_T = T
        elif jtype in _MOVABLE:
            ax_el = j.find("axis")
            ax = _floats(
                src,
                None if ax_el is None else ax_el.get("xyz"),
                f"joint[{jn}].axis.xyz",
                3,
                "1 0 0",
            )
            if np.linalg.norm(ax) < 1e-9:
                raise InvalidRobotModel(src, f"joint[{jn}].axis.xyz", "must be non-zero")
            lim = j.find("limit")
            if jtype == "revolute":
                if lim is None:
                    raise InvalidRobotModel(
                        src, f"joint[{jn}].limit", "revolute joint needs <limit>"
                    )
                try:
                    lo, hi = float(lim.get("lower", "0")), float(lim.get("upper", "0"))
                except ValueError:
                    raise InvalidRobotModel(
                        src, f"joint[{jn}].limit", "lower/upper must be numbers"
                    ) from None
                if not lo < hi:
                    raise InvalidRobotModel(
                        src, f"joint[{jn}].limit", f"lower {lo} must be below upper {hi}"
                    )
            else:
                lo, hi = -np.inf, np.inf
            try:
                v = (
                    float(lim.get("velocity"))
                    if lim is not None and lim.get("velocity")
                    else np.inf
                )
            except ValueError:
                raise InvalidRobotModel(
                    src, f"joint[{jn}].limit.velocity", "must be a number"
                ) from None
            if v <= 0:
                raise InvalidRobotModel(
                    src, f"joint[{jn}].limit.velocity", f"must be positive, got {v}"
                )
            pre_list.append(T)
            axes.append(ax / np.linalg.norm(ax))
            post_list.append(np.eye(4))
            names.append(jn)
            child_links.append(j.find("child").get("link"))  # type: ignore[union-attr]
            lower.append(lo)
            upper.append(hi)
            vel.append(v)
            acc_T = np.eye(4)
        else:
            raise InvalidRobotModel(
                src,
                f"joint[{jn}].type",
                f"unsupported joint type {jtype!r} (revolute, continuous, fixed)",
            )
        link = j.find("child").get("link")  # type: ignore[union-attr]
    if not names:
        raise InvalidRobotModel(src, "<joint>", f"no revolute joints below {base_link!r}")
    n = len(names)
    return RobotModel(
        name=name,
        joint_names=tuple(names),
        frame_names=(base_link, *child_links, tool_frame or link),
        pre=np.array(pre_list),
        axes=np.array(axes),
        post=np.array(post_list),
        tool=acc_T,
        limits=JointLimits(
            lower=np.array(lower),
            upper=np.array(upper),
            velocity=np.array(vel),
            acceleration=np.full(n, acceleration),
        ),
        capsules=(),
        convention="urdf",
        source=str(src),
    )


def _leads_to(joints: dict[str, list[ET.Element]], j: ET.Element, target: str) -> bool:
    link = j.find("child").get("link")  # type: ignore[union-attr]
    if link == target:
        return True
    return any(_leads_to(joints, c, target) for c in joints.get(link or "", []))
