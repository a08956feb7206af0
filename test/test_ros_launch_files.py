"""ros2 launch files and parameter files: generated from the graphs hrc launch runs, installed."""

import ast
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import yaml
from hrc_bringup.launcher import load_graph
from hrc_bringup.ros_launch import GRAPHS, PKG_DIR, executables, render

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("graph", GRAPHS)
def test_the_shipped_launch_and_parameter_files_are_generated_from_the_graph(graph):
    launch, params = render(graph)
    assert (PKG_DIR / "launch" / f"{graph}.launch.py").read_text() == launch, (
        "stale: python -m hrc_bringup.ros_launch --write"
    )
    assert (PKG_DIR / "config" / f"{graph}.params.yaml").read_text() == params
    tree = ast.parse(launch)
    assert any(isinstance(n, ast.FunctionDef) and n.name == "generate_launch_description"
               for n in tree.body)  # fmt: skip
    # Every hrc node of the graph (as hrc launch loads it) is in both, with its parameters.
    specs, _ = load_graph(PKG_DIR / "hrc_bringup" / "graphs" / f"{graph}.yaml")
    exe = executables()
    p = yaml.safe_load(params)
    for s in specs:
        pkg, name = exe[s.module]
        node = f"package='{pkg}', executable='{name}', name='{s.name}'"
        assert node in launch
        # A respawning node of the graph respawns under ros2 launch too, with its delay.
        line = launch[launch.index(node) :].split("\n")[1]
        assert ("respawn=True" in line) == s.respawn, (s.name, line)
        if s.respawn:
            assert f"respawn_delay={s.respawn_delay}" in line
        assert set(p[s.name]["ros__parameters"]) == set(s.params)
    # No placeholder is left for ROS to read literally.
    assert "CONFIG_DIR" not in params and "BAG" not in params.replace("$(var bag)", "")


def test_the_real_elfin_launch_starts_the_camera_driver_and_the_adapter_for_elfin_arm_controller():
    launch, params = render("real_elfin")
    assert "package='realsense2_camera', executable='realsense2_camera_node'" in launch
    p = yaml.safe_load(params)
    assert p["/camera/camera"]["ros__parameters"]["pointcloud.enable"] is True
    assert p["arm_adapter"]["ros__parameters"]["interface"] == "joint_trajectory"


@pytest.mark.slow
def test_a_wheel_of_hrc_bringup_installs_launch_config_and_the_demo_bag_into_share(tmp_path):
    shutil.rmtree(PKG_DIR / "build", ignore_errors=True)  # in-tree build: no stale files
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps",
                        "--no-build-isolation", "-w", str(tmp_path), str(PKG_DIR)],
                       capture_output=True, text=True)  # fmt: skip
    shutil.rmtree(PKG_DIR / "build", ignore_errors=True)
    assert r.returncode == 0, r.stderr
    assert "absent from the `packages`" not in r.stderr  # no deprecated data path
    (whl,) = tmp_path.glob("hrc_bringup-*.whl")
    names = set(zipfile.ZipFile(whl).namelist())
    share = "hrc_bringup-0.1.0.data/data/share/hrc_bringup/"
    for f in ["launch/demo.launch.py", "launch/real_elfin.launch.py", "config/demo.params.yaml",
              "config/real_elfin.params.yaml", "config/perception_synthetic.yaml",
              "bags/synthetic_reach/synthetic_reach.mcap", "bags/synthetic_reach/metadata.yaml",
              "rviz/hrc.rviz", "foxglove/hrc_layout.json"]:  # fmt: skip
        assert share + f in names, f


def test_the_rviz_config_and_foxglove_layout_show_the_graphs_topics():
    import json

    from hrc_ros import topics

    rviz = yaml.safe_load((PKG_DIR / "rviz" / "hrc.rviz").read_text())
    vm = rviz["Visualization Manager"]
    assert vm["Global Options"]["Fixed Frame"] == "elfin_base_link"
    shown = {d["Topic"]["Value"] for d in vm["Displays"] if "Topic" in d}
    want = {topics.absolute(t) for t in (topics.MARKERS_ARM, topics.MARKERS_HUMAN, topics.CLOUD)}
    assert shown == want
    assert "rviz_default_plugins/TF" in {d["Class"] for d in vm["Displays"]}
    fox = json.loads((PKG_DIR / "foxglove" / "hrc_layout.json").read_text())
    assert set(fox["configById"]["3D!hrc"]["topics"]) == want
    paths = [p["value"] for c in fox["configById"].values() for p in c.get("paths", [])]
    assert "/hrc/status.min_distance" in paths
