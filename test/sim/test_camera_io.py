"""Synthetic frames go to disk (PCD, PNG, JSON) and through ``hrc camera render`` intact."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hrc_sim.camera import (
    BodyDims,
    CameraIntrinsics,
    InvalidScene,
    Scene,
    SyntheticD415,
    UnreachableTarget,
    default_scene,
    reaching_person,
)
from hrc_sim.camera.io import write_frame
from PIL import Image


@pytest.fixture(scope="module")
def frame():
    return SyntheticD415(seed=0).render(default_scene(), t=1.0)


def _read_pcd(path):
    raw = path.read_bytes()
    end = raw.index(b"DATA binary\n") + len(b"DATA binary\n")
    header = dict(
        line.split(" ", 1) for line in raw[:end].decode().splitlines() if not line.startswith("#")
    )
    dt = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgba", "<u4")])
    return header, np.frombuffer(raw[end:], dtype=dt)


def test_written_pcd_png_and_json_read_back_to_the_frame(frame, tmp_path):
    paths = write_frame(frame, tmp_path, "f")
    header, pts = _read_pcd(paths["pcd"])
    assert header["FIELDS"] == "x y z rgba" and header["TYPE"] == "F F F U"
    assert (int(header["HEIGHT"]), int(header["WIDTH"])) == (480, 640)
    np.testing.assert_array_equal(pts["z"].reshape(480, 640), frame.xyz[..., 2])
    rgba = pts["rgba"].reshape(480, 640)
    np.testing.assert_array_equal((rgba >> 16) & 255, frame.rgb[..., 0])
    np.testing.assert_array_equal(rgba & 255, frame.rgb[..., 2])
    assert np.all(rgba >> 24 == 255)
    np.testing.assert_array_equal(np.asarray(Image.open(paths["rgb"])), frame.rgb)
    mm = np.asarray(Image.open(paths["depth"])).astype(float)
    assert np.all(mm[~frame.valid] == 0)
    np.testing.assert_allclose(mm[frame.valid] / 1000, frame.depth_m[frame.valid], atol=5e-4)
    truth = json.loads(paths["truth"].read_text())
    names = [c["name"] for c in truth["capsules"]]
    assert "right_forearm" in names and "head" in names and len(names) == len(frame.truth)
    np.testing.assert_allclose(truth["planes"][0]["normal"], frame.truth_planes[0].normal)
    np.testing.assert_allclose(truth["T_base_camera"], frame.T_base_camera)
    assert truth["intrinsics"]["fx"] == 670.0


def test_hrc_camera_render_writes_frames_and_a_preview(tmp_path):
    from hrc_bringup.cli import main

    out = tmp_path / "cam"
    rc = main(["camera", "render", "--out", str(out), "--frames", "2", "--speed", "0.8"])
    assert rc == 0
    for stem in ("frame_0000", "frame_0001"):
        assert (out / f"{stem}.pcd").stat().st_size > 480 * 640 * 16
        assert (out / f"{stem}_truth.json").is_file()
    assert (out / "preview.png").stat().st_size > 10_000
    t0 = json.loads((out / "frame_0000_truth.json").read_text())["stamp"]
    t1 = json.loads((out / "frame_0001_truth.json").read_text())["stamp"]
    assert t1 - t0 == pytest.approx(1 / 30)


def test_hrc_camera_render_reports_an_unreachable_target(tmp_path, capsys):
    from hrc_bringup.cli import main

    rc = main(["camera", "render", "--out", str(tmp_path), "--target", "-0.5", "0", "0.2"])
    assert rc == 1
    assert "beyond the arm's reach" in capsys.readouterr().out


def test_unreachable_targets_and_inconsistent_floors_are_rejected():
    with pytest.raises(UnreachableTarget, match="beyond the arm's reach"):
        reaching_person(target=(-0.3, 0.0, 0.2))
    with pytest.raises(InvalidScene, match="speed"):
        reaching_person(speed_m_s=-1.0)
    with pytest.raises(InvalidScene, match="floor"):
        Scene(table_height_m=0.9, person=reaching_person(floor_z_m=-0.75))
    with pytest.raises(InvalidScene, match="torso_columns"):
        BodyDims(torso_columns=1)


def test_robot_capsules_are_rendered_and_labelled():
    base = default_scene()
    scene = Scene(
        objects=base.objects,
        person=base.person,
        robot_capsules=(((0, 0, 0), (0, 0, 0.3), 0.06), ((0, 0, 0.3), (0.3, 0, 0.45), 0.05)),
    )
    f = SyntheticD415(seed=0).render(scene, 0.0)
    assert f.label_mask("robot/").sum() > 1000
    assert not f.label_mask("robot/")[f.skin_mask].any()


def test_the_1280x720_variant_renders_the_same_scene_at_higher_resolution():
    K = CameraIntrinsics.d415_1280x720()
    f = SyntheticD415(intrinsics=K, seed=0).render(default_scene(), 1.0)
    assert f.xyz.shape == (720, 1280, 3)
    assert f.label_mask("person/right_forearm").sum() > 2000
    # σ_Z scales with 1/f: finer noise than at 640×480.
    assert K.depth_rms_m(1.0) < CameraIntrinsics.d415_640x480().depth_rms_m(1.0)


def test_a_static_arm_person_holds_the_wrist_at_the_target_with_zero_velocity():
    from hrc_sim.camera import static_arm_person

    p = static_arm_person((0.45, 0.1, 0.25))
    for t in (0.0, 1.0, 3.3):
        np.testing.assert_allclose(p.wrist(t), [0.45, 0.1, 0.25], atol=1e-12)
        assert all(np.all(c.velocity_a == 0) and np.all(c.velocity_b == 0) for c in p.truth(t))
