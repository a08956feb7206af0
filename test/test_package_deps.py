"""rosdep-style check: every import of a package is declared in its package.xml, and back."""

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ["hrc_kinematics", "src/hrc_ros", "hrc_avoidance", "hrc_perception", "hrc_sim",
            "src/hrc_bringup"]  # fmt: skip
# Third-party module → rosdep key. Each key is in ros/rosdistro rosdep/python.yaml (checked at
# commit 662921b91a9cc80a2a6af180a73e7bc28eea040b); casadi and rosbags have pip keys only.
ROSDEP = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "numba": "python3-numba",
    "casadi": "casadi-pip",
    "matplotlib": "python3-matplotlib",
    "PIL": "python3-pil",
    "psutil": "python3-psutil",
    "rosbags": "python3-rosbags-pip",
}
# ROS packages (their rosdep key is the package name) and this workspace's packages.
ROS = {"rclpy", "builtin_interfaces", "geometry_msgs", "sensor_msgs", "std_msgs", "shape_msgs",
       "trajectory_msgs", "visualization_msgs", "rcl_interfaces", "tf2_msgs", "hrc_interfaces",
       "hrc_kinematics", "hrc_ros", "hrc_avoidance", "hrc_perception", "hrc_sim",
       "hrc_bringup"}  # fmt: skip
# Declared without a Python import: tests, and hrc_sim's bags read hrc_interfaces' .msg files
# from share/ (the rosbags typestore).
NOT_IMPORTED = {"python3-pytest"}
DATA_ONLY = {"hrc_sim": {"hrc_interfaces"}}


def _imports(pkg_dir: Path, name: str) -> set[str]:
    mods = set()
    for f in (pkg_dir / name).rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                mods |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                mods.add(node.module.split(".")[0])
    return {m for m in mods if m not in sys.stdlib_module_names and m != name}


def _declared(pkg_dir: Path) -> set[str]:
    root = ET.parse(pkg_dir / "package.xml").getroot()
    tags = ("depend", "exec_depend", "test_depend")
    return {e.text.strip() for t in tags for e in root.findall(t)}


@pytest.mark.parametrize("pkg", PACKAGES)
def test_every_import_is_a_declared_dependency_with_a_rosdep_key(pkg):
    d = ROOT / pkg
    imports = _imports(d, d.name)
    unknown = sorted(m for m in imports if m not in ROSDEP and m not in ROS)
    assert not unknown, f"{pkg}: no rosdep key known for imports {unknown} (add to ROSDEP)"
    keys = {ROSDEP.get(m, m) for m in imports}
    declared = _declared(d)
    assert not keys - declared, f"{pkg}/package.xml misses {sorted(keys - declared)}"
    extra = declared - keys - NOT_IMPORTED - DATA_ONLY.get(d.name, set())
    assert not extra, f"{pkg}/package.xml declares {sorted(extra)}, never imported"
