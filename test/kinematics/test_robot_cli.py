"""``hrc robot show/list`` and ``hrc bench kinematics`` run and write the shared JSON shape."""

import json

from hrc_bringup.cli import main


def test_robot_show_prints_joints_limits_capsules_and_tool_pose(capsys):
    assert main(["robot", "show", "elfin5"]) == 0
    out = capsys.readouterr().out
    assert "elfin_joint6" in out and "upper_arm" in out and "1.2765" in out


def test_robot_list_names_every_shipped_model(capsys):
    assert main(["robot", "list"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in ("elfin5", "elfin5_thesis", "planar3"))


def test_robot_show_reports_an_unknown_model(capsys):
    assert main(["robot", "show", "nope"]) == 2
    assert "not a shipped model" in capsys.readouterr().err


def test_bench_kinematics_writes_the_shared_json_shape(tmp_path):
    path = tmp_path / "bench.json"
    assert main(["bench", "kinematics", "--json", str(path), "-n", "200"]) == 0
    report = json.loads(path.read_text())
    assert "machine" in report
    names = [r["name"] for r in report["results"]]
    assert "elfin5.step_compiled" in names and "elfin5.step_numpy" in names
    for row in report["results"]:
        assert {"name", "median_s", "p99_s", "n"} <= row.keys()
    assert report["results"][0]["speedup_vs_numpy"] > 1.0
