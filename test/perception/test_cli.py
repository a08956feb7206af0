import json

import numpy as np
from hrc_bringup.cli import main
from perception_helpers import DATA


def test_hrc_perceive_writes_the_model_json_and_a_picture(tmp_path):
    out, png = tmp_path / "m.json", tmp_path / "m.png"
    assert (
        main(
            [
                "perceive",
                str(DATA / "pcl_five_people.pcd"),
                "--config",
                "five_people",
                "--json",
                str(out),
                "--plot",
                str(png),
            ]
        )
        == 0
    )
    m = json.loads(out.read_text())
    assert {"planes", "spheres", "seeding", "frame", "timings_s"} <= m.keys()
    assert m["seeding"] == "skin" and m["frame"] == "corridor_floor" and len(m["planes"]) == 5
    assert {"normal", "offset", "inliers"} <= m["planes"][0].keys()
    s = m["spheres"][0]
    assert {"id", "center", "radius", "velocity", "person"} <= s.keys() and len(s["center"]) == 3
    assert len({sp["id"] for sp in m["spheres"]}) == len(m["spheres"])
    assert png.stat().st_size > 20_000 and png.read_bytes()[:4] == b"\x89PNG"


def test_hrc_perceive_reads_a_depth_and_colour_png_pair(tmp_path):
    out = tmp_path / "tum.json"
    args = ["perceive", str(DATA / "open3d_TUM_depth.png"), str(DATA / "open3d_TUM_color.png")]
    args += ["--config", "tum_desk"]
    assert main([*args, "--json", str(out)]) == 0
    m = json.loads(out.read_text())
    assert m["seeding"] == "none" and m["planes"] == []
    assert m["spheres"] and all(s["person"] == -1 for s in m["spheres"])  # desk objects
    assert main([*args, "--no-colour", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["seeding"] == "none"


def test_hrc_perceive_reports_bad_input_without_a_traceback(tmp_path, capsys):
    bad = tmp_path / "bad.pcd"
    bad.write_text("garbage\n")
    assert main(["perceive", str(bad)]) == 1
    assert "no DATA line" in capsys.readouterr().err
    assert main(["perceive", str(DATA / "open3d_TUM_color.png"), "--config", "tum_desk"]) == 1


def test_pipeline_on_an_all_invalid_cloud_reports_nothing():
    from hrc_perception.cloud import Cloud
    from hrc_perception.config import PerceptionConfig
    from hrc_perception.pipeline import Perception

    m = Perception(PerceptionConfig()).process(Cloud(np.full((48, 64, 3), np.nan, np.float32)))
    assert m.seeding.value == "none" and m.is_empty and "total" in m.timings_s


def test_hrc_perceive_never_picks_a_dataset_preset_by_itself(tmp_path, capsys, five_people):
    from hrc_perception.files import write_pcd

    # A file named like a dataset, and one named like nothing: both get the generic default.
    for name in ("pcl_five_people.pcd", "my_capture.pcd"):
        path, out = tmp_path / name, tmp_path / f"{name}.json"
        write_pcd(path, five_people)
        assert main(["perceive", str(path), "--json", str(out)]) == 0
        m = json.loads(out.read_text())
        assert m["frame"] == "camera_link"  # not the corridor_floor of the five_people preset
        assert "--config" in capsys.readouterr().err  # and the user is told to configure
    assert main(["perceive", str(DATA / "open3d_TUM_depth.png")]) == 2  # no intrinsics: no guess
    assert "--intrinsics" in capsys.readouterr().err


def test_hrc_perceive_learns_a_background_and_then_finds_nothing_on_the_same_scene(
    tmp_path, tum_desk, capsys
):
    from hrc_perception.files import write_pcd

    pcd, bg, out = tmp_path / "desk.pcd", tmp_path / "bg.npz", tmp_path / "m.json"
    write_pcd(pcd, tum_desk)
    assert main(["perceive", "--learn-background", str(pcd), "--config", "tum_desk"]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["perceive", "--learn-background", str(pcd), str(pcd), "--out", str(bg),
                 "--config", "tum_desk"]) == 0  # fmt: skip
    args = ["perceive", str(pcd), "--config", "tum_desk", "--json", str(out)]
    assert main(args) == 0 and json.loads(out.read_text())["spheres"]  # desk objects
    assert main([*args, "--background", str(bg)]) == 0
    assert json.loads(out.read_text())["spheres"] == []
    # A background of another config is refused with a one-line reason.
    assert main(["perceive", str(pcd), "--config", "five_people", "--background", str(bg)]) == 1
    assert "workspace" in capsys.readouterr().err
    assert main(["perceive", "--learn-background", str(tmp_path / "nope.mcap"), "--out",
                 str(bg)]) == 1  # fmt: skip
