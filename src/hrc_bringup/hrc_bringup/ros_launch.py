"""ros2 launch files and ROS-format parameter files, generated from hrc's graph descriptions.

``hrc launch`` runs a graph YAML (``hrc_bringup/graphs``) itself; a ROS install runs the same
graph through ``ros2 launch hrc_bringup <graph>.launch.py``. Both come from the one
description, so they cannot drift: :func:`render` makes the launch file and the parameter
file (``<node>: ros__parameters: ...`` for every node, loaded with substitutions so
``$(find-pkg-share hrc_bringup)`` and ``$(var bag)`` resolve at launch), and
``test/test_ros_launch_files.py`` checks that the shipped files are what it makes today.

Regenerate after editing a graph: ``python -m hrc_bringup.ros_launch --write``.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Any

import yaml

__all__ = ["GRAPHS", "executables", "render", "write"]

PKG_DIR = Path(__file__).resolve().parent.parent  # src/hrc_bringup
REPO = PKG_DIR.parent.parent
GRAPHS = ("demo", "real_elfin")
_SHARE = "$(find-pkg-share hrc_bringup)"
# Graph placeholders → launch substitutions.
_SUBST = {"CONFIG_DIR": f"{_SHARE}/config", "BAG": "$(var bag)"}


def executables() -> dict[str, tuple[str, str]]:
    """Module → (package, console script), from each package's setup.py entry points."""
    out = {}
    for setup in sorted([*REPO.glob("hrc_*/setup.py"), *REPO.glob("src/hrc_*/setup.py")]):
        pkg = setup.parent.name
        for name, module in re.findall(r'"(\w+) = ([\w.]+):main"', setup.read_text()):
            out[module] = (pkg, name)
    return out


def _subst(v: Any) -> Any:
    if isinstance(v, str):
        for k, s in _SUBST.items():
            v = re.sub(rf"\b{k}\b", s, v)
        return v
    if isinstance(v, list):
        return [_subst(x) for x in v]
    return v


def render(graph: str) -> tuple[str, str]:
    """(launch file text, parameter file text) of ``graphs/<graph>.yaml``."""
    data = yaml.safe_load((PKG_DIR / "hrc_bringup" / "graphs" / f"{graph}.yaml").read_text())
    exe = executables()
    params: dict[str, Any] = {}
    nodes = []
    for n in data.get("external", []):
        key = f"/{n['namespace']}/{n['name']}" if n.get("namespace") else n["name"]
        params[key] = {"ros__parameters": dict(n.get("params", {}))}
        nodes.append((n["package"], n["executable"], n["name"], n.get("namespace", ""), n))
    for n in data["nodes"]:
        if n["module"] not in exe:
            raise ValueError(f"graphs/{graph}.yaml: {n['module']} has no console script")
        pkg, name = exe[n["module"]]
        params[n["name"]] = {"ros__parameters": {k: _subst(v) for k, v in
                                                 n.get("params", {}).items()}}  # fmt: skip
        nodes.append((pkg, name, n["name"], "", n))
    head = (f"# Generated from hrc_bringup/graphs/{graph}.yaml by hrc_bringup.ros_launch: "
            "do not edit (python -m hrc_bringup.ros_launch --write).\n")  # fmt: skip
    param_text = head + yaml.safe_dump(params, sort_keys=False, default_flow_style=None,
                                       width=99)  # fmt: skip
    bag = "" if "BAG" not in (PKG_DIR / "hrc_bringup" / "graphs" / f"{graph}.yaml").read_text() \
        else ("        DeclareLaunchArgument('bag', default_value=PathJoinSubstitution(\n"
              "            [FindPackageShare('hrc_bringup'), 'bags', 'synthetic_reach'])),\n")  # fmt: skip
    lines = [
        head.replace("# ", '"""', 1).rstrip() + '"""',
        "",
        "from launch import LaunchDescription",
        "from launch.actions import DeclareLaunchArgument",
        "from launch.substitutions import PathJoinSubstitution",
        "from launch_ros.actions import Node",
        "from launch_ros.parameter_descriptions import ParameterFile",
        "from launch_ros.substitutions import FindPackageShare",
        "",
        "",
        "def generate_launch_description():",
        "    params = ParameterFile(PathJoinSubstitution(",
        f"        [FindPackageShare('hrc_bringup'), 'config', '{graph}.params.yaml']),",
        "        allow_substs=True)",
        "    return LaunchDescription([",
        *([bag.rstrip("\n")] if bag else []),
    ]
    for pkg, name, node, ns, n in nodes:
        ns_arg = f", namespace='{ns}'" if ns else ""
        lines.append(f"        Node(package='{pkg}', executable='{name}', name='{node}'{ns_arg},")
        # respawn as hrc launch does it (launch_ros restarts on any exit, hrc launch on a
        # non-zero one: perception's watchdog exits 75).
        respawn = (f" respawn=True, respawn_delay={float(n.get('respawn_delay', 1.0))},"
                   if n.get("respawn") else "")  # fmt: skip
        # priority: SCHED_FIFO applied by the node after warm-up (hrc_ros.spin.raise_priority;
        # refused without root / ulimit -r: one line, normal priority)
        prio = int(n.get("priority", 0))
        if prio > 0:
            lines.append(f"             additional_env={{'HRC_RT_PRIORITY': '{prio}'}},")
        lines.append(f"             parameters=[params],{respawn} output='screen'),")
    lines += ["    ])", ""]
    return "\n".join(lines), param_text


def _paths(graph: str) -> tuple[Path, Path]:
    return (PKG_DIR / "launch" / f"{graph}.launch.py",
            PKG_DIR / "config" / f"{graph}.params.yaml")  # fmt: skip


def write() -> list[Path]:
    """Write every graph's launch and parameter file; returns the paths."""
    out = []
    for g in GRAPHS:
        launch, params = render(g)
        lp, pp = _paths(g)
        lp.parent.mkdir(exist_ok=True)
        pp.parent.mkdir(exist_ok=True)
        lp.write_text(launch)
        pp.write_text(params)
        out += [lp, pp]
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -m hrc_bringup.ros_launch [--write]``: regenerate, or check, the files."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write the files (else: check)")
    a = ap.parse_args(argv)
    if a.write:
        for p in write():
            print(p)
        return 0
    stale = [str(p) for g in GRAPHS for p, text in zip(_paths(g), render(g), strict=True)
             if not p.exists() or p.read_text() != text]  # fmt: skip
    for p in stale:
        print(f"stale: {p} (python -m hrc_bringup.ros_launch --write)", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
