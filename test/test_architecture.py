"""Functional core, imperative shell: the cores import no ROS, the ROS layers share only hrc_ros."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORES = ["hrc_kinematics", "hrc_avoidance", "hrc_perception", "hrc_sim"]
ROS_ONLY = ("rclpy", "hrc_interfaces", "hrc_ros")


def _imports(path: Path) -> set[str]:
    """Top-level modules imported by ``path`` (absolute imports only)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module)
    return out


def _core_modules(pkg: str) -> list[str]:
    base = ROOT / pkg / pkg
    mods = []
    for p in sorted(base.rglob("*.py")):
        rel = p.relative_to(base.parent).with_suffix("")
        if "ros" in rel.parts or p.name == "__main__.py":
            continue
        mods.append(".".join(rel.parts[:-1] if p.name == "__init__.py" else rel.parts))
    return mods


@pytest.mark.parametrize("pkg", CORES)
def test_pure_core_imports_neither_rclpy_nor_hrc_interfaces(pkg):
    """Import every core module in a fresh interpreter: no ROS module may be loaded, even
    transitively (a static scan alone would miss an import through another package)."""
    mods = _core_modules(pkg)
    assert len(mods) > 3
    code = (
        "import importlib, sys\n"
        f"for m in {mods!r}: importlib.import_module(m)\n"
        f"bad = sorted(m for m in sys.modules if m.split('.')[0] in {ROS_ONLY!r}"
        " or '.ros.' in m + '.' and m.split('.')[0].startswith('hrc_'))\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.parametrize("pkg", ["hrc_avoidance", "hrc_perception", "hrc_sim"])
def test_no_ros_layer_imports_another_packages_ros_layer(pkg):
    files = sorted((ROOT / pkg / pkg / "ros").glob("*.py"))
    assert files
    for f in files:
        for m in _imports(f):
            parts = m.split(".")
            if parts[0].startswith("hrc_") and parts[0] != pkg and "ros" in parts[1:]:
                pytest.fail(f"{f.relative_to(ROOT)} imports {m}: share it through hrc_ros")


def test_hrc_ros_depends_on_no_hrc_package_but_kinematics_and_interfaces():
    for f in sorted((ROOT / "src/hrc_ros/hrc_ros").glob("*.py")):
        hrc = {m.split(".")[0] for m in _imports(f) if m.startswith("hrc_")}
        assert hrc <= {"hrc_ros", "hrc_kinematics", "hrc_interfaces"}, (f.name, hrc)
