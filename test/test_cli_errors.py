"""Hostile CLI inputs (issue 13): each gives one line on stderr and a non-zero exit, no traceback.

Every case runs the real command in a subprocess (``python -m hrc_bringup.cli`` = ``hrc``, or a
node's module as ``hrc launch`` starts it). ROS log lines (``[INFO] ...``) are not errors and
are left out of the count.
"""

from __future__ import annotations

import os
import random
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "hrc_sim" / "hrc_sim" / "scenarios"
BAG = REPO / "bags" / "synthetic_reach"


def _run(args: list[str], tmp_path: Path, timeout: float = 120.0) -> tuple[int, list[str]]:
    from hrc_bringup.ros_env import ros_env

    env = ros_env(random.Random(os.getpid()).randrange(1, 100))
    p = subprocess.run([sys.executable, *args], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=timeout)  # fmt: skip
    lines = [ln for ln in p.stderr.splitlines()
             if ln.strip() and not ln.startswith(("[INFO]", "[WARN]"))]  # fmt: skip
    return p.returncode, lines


def _hrc(*args: str) -> list[str]:
    return ["-m", "hrc_bringup.cli", *args]


def _one_error(rc: int, lines: list[str], *needles: str) -> None:
    assert rc != 0
    assert len(lines) == 1, lines
    assert "Traceback" not in lines[0]
    for n in needles:
        assert n in lines[0], lines[0]


def _scenario(tmp_path: Path, name: str, edit) -> Path:
    text = (SCENARIOS / "planar3_static_sphere.yaml").read_text()
    out = tmp_path / f"{name}.yaml"
    out.write_text(edit(text))
    return out


@pytest.mark.parametrize("value", ["nan", "inf", "-1", "0", "1e12"])
def test_scenario_run_max_time_out_of_range(value, tmp_path):
    rc, lines = _run(_hrc("scenario", "run", "planar3_static_sphere", "--max-time", value),
                     tmp_path)  # fmt: skip
    _one_error(rc, lines, "max_time_s", "must be in")


def test_scenario_file_max_time_s_1e12(tmp_path):
    f = _scenario(tmp_path, "big", lambda t: t.replace("max_time_s: 20.0", "max_time_s: 1.0e12"))
    rc, lines = _run(_hrc("scenario", "run", "--file", str(f)), tmp_path)
    _one_error(rc, lines, "max_time_s")


def test_scenario_unknown_robot_name(tmp_path):
    f = _scenario(tmp_path, "robot", lambda t: t.replace("robot: planar3", "robot: nosuchbot"))
    rc, lines = _run(_hrc("scenario", "run", "--file", str(f)), tmp_path)
    _one_error(rc, lines, "robot", "nosuchbot")


@pytest.mark.parametrize("limits", ["{velocity_deg_s: [10, 20]}", "{lower_deg: [1, 2, 3, 4]}"])
def test_scenario_limits_of_the_wrong_length(limits, tmp_path):
    f = _scenario(tmp_path, "lim", lambda t: t + f"limits: {limits}\n")
    rc, lines = _run(_hrc("scenario", "run", "--file", str(f)), tmp_path)
    _one_error(rc, lines, "limits", "3")


def test_scenario_ik_seed_of_the_wrong_length(tmp_path):
    f = _scenario(tmp_path, "seed", lambda t: t.replace("[150, -100, 40]", "[150, -100]"))
    rc, lines = _run(_hrc("scenario", "run", "--file", str(f)), tmp_path)
    _one_error(rc, lines, "task.ik_seed", "needs 3 angles")


def test_scenario_goal_5_m_away(tmp_path):
    f = _scenario(tmp_path, "far", lambda t: t.replace("goal: {position_mm: [200, 400, 0]",
                                                       "goal: {position_mm: [5000, 400, 0]"))  # fmt: skip
    rc, lines = _run(_hrc("scenario", "run", "--file", str(f)), tmp_path)
    _one_error(rc, lines, "task.goal", "no IK solution")


def test_launch_a_random_bytes_graph(tmp_path):
    f = tmp_path / "graph.yaml"
    f.write_bytes(random.Random(13).randbytes(4096))
    rc, lines = _run(_hrc("launch", str(f)), tmp_path)
    _one_error(rc, lines, "graph.yaml")


@pytest.mark.parametrize("text", ["nodes: [{module: a, respawn: 3}]", "nodes: 7", "- - -"])
def test_launch_a_bad_graph(text, tmp_path):
    f = tmp_path / "graph.yaml"
    f.write_text(text)
    rc, lines = _run(_hrc("launch", str(f)), tmp_path)
    _one_error(rc, lines, "graph.yaml")


def test_avoidance_node_with_a_missing_controller_config(tmp_path):
    rc, lines = _run(["-m", "hrc_avoidance.ros.avoidance_node", "--ros-args", "-p",
                      f"controller_config:={tmp_path / 'missing.yaml'}"], tmp_path)  # fmt: skip
    _one_error(rc, lines, "controller_config", "missing.yaml")


def test_avoidance_node_with_an_unknown_robot(tmp_path):
    rc, lines = _run(["-m", "hrc_avoidance.ros.avoidance_node", "--ros-args", "-p",
                      "robot:=nosuchbot"], tmp_path)  # fmt: skip
    _one_error(rc, lines, "robot", "nosuchbot")


@pytest.mark.parametrize(
    ("module", "arg", "needles"),
    [
        (
            "hrc_avoidance.ros.avoidance_node",
            "shield:=off",
            ("shield", "must be of type str", "quote"),
        ),
        ("hrc_sim.ros.sim_node", "delay_samples:=2.5", ("delay_samples", "must be of type int")),
        (
            "hrc_perception.ros.perception_node",
            "markers:=maybe",
            ("markers", "must be of type bool"),
        ),
    ],
)
def test_a_node_parameter_of_the_wrong_type(module, arg, needles, tmp_path):
    # -p shield:=off is a YAML bool: rclpy's own type check raised a traceback here
    rc, lines = _run(["-m", module, "--ros-args", "-p", arg], tmp_path)
    _one_error(rc, lines, *needles)


def _pcd(path: Path, counts: str, rows: list[str]) -> Path:
    path.write_text(
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
        f"COUNT {counts}\nWIDTH {len(rows)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
        f"POINTS {len(rows)}\nDATA ascii\n" + "".join(r + "\n" for r in rows)
    )
    return path


def test_perceive_a_pcd_with_count_2_on_x(tmp_path):
    f = _pcd(tmp_path / "c.pcd", "2 1 1", ["0.1 0.2 0.3 1.0"] * 5)
    rc, lines = _run(_hrc("perceive", str(f), "--config", "five_people"), tmp_path)
    _one_error(rc, lines, "COUNT 2")


def test_perceive_an_all_nan_pcd_fails_as_the_node_does(tmp_path):
    import numpy as np
    from hrc_perception.files import read_pcd
    from hrc_perception.ros.conversions import cloud_from_msg
    from hrc_ros.conversions import arrays_to_pointcloud2
    from hrc_ros.errors import MessageError
    from hrc_ros.stamps import sec_to_stamp

    f = _pcd(tmp_path / "nan.pcd", "1 1 1", ["nan nan nan"] * 6)
    rc, lines = _run(_hrc("perceive", str(f), "--config", "five_people"), tmp_path)
    _one_error(rc, lines, "no finite point")
    # The node's door rejects the same cloud (organized, as the camera sends it).
    assert read_pcd(f).xyz.shape == (0, 3)
    with pytest.raises(MessageError, match="no finite point"):
        cloud_from_msg(arrays_to_pointcloud2(np.full((2, 3, 3), np.nan, np.float32),
                                             frame_id="cam", stamp=sec_to_stamp(1.0)))  # fmt: skip


@pytest.mark.ros
def test_replay_a_bag_corrupted_mid_file(tmp_path, corrupt_copy):
    bag = corrupt_copy(BAG, tmp_path / "corrupt")
    rc, lines = _run(_hrc("replay", str(bag)), tmp_path)
    _one_error(rc, lines, "corrupt after", "messages")
