import json

import numpy as np
from hrc_bringup.cli import main
from perception_helpers import DATA


def test_hrc_perceive_writes_the_model_json_and_a_picture(tmp_path):
    out, png = tmp_path / "m.json", tmp_path / "m.png"
    assert (
        main(
            ["perceive", str(DATA / "pcl_five_people.pcd"), "--json", str(out), "--plot", str(png)]
        )
        == 0
    )
    m = json.loads(out.read_text())
    assert {"planes", "spheres", "seeding", "frame", "timings_s"} <= m.keys()
    assert m["seeding"] == "skin" and m["frame"] == "corridor_floor" and len(m["planes"]) == 5
    assert {"normal", "offset", "inliers"} <= m["planes"][0].keys()
    s = m["spheres"][0]
    assert {"id", "center", "radius", "velocity"} <= s.keys() and len(s["center"]) == 3
    assert len({sp["id"] for sp in m["spheres"]}) == len(m["spheres"])
    assert png.stat().st_size > 20_000 and png.read_bytes()[:4] == b"\x89PNG"


def test_hrc_perceive_reads_a_depth_and_colour_png_pair(tmp_path):
    out = tmp_path / "tum.json"
    args = ["perceive", str(DATA / "open3d_TUM_depth.png"), str(DATA / "open3d_TUM_color.png")]
    assert main([*args, "--json", str(out)]) == 0
    m = json.loads(out.read_text())
    assert m["seeding"] == "none" and m["spheres"] == [] and m["planes"] == []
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
