import numpy as np
import pytest
from hrc_perception.config import PerceptionConfig, load_config, preset_names
from hrc_perception.errors import InvalidConfig


def test_shipped_presets_load_and_are_rigid_transforms():
    assert {"five_people", "tum_desk"} <= set(preset_names())
    for name in preset_names():
        cfg = load_config(name)
        R = cfg.extrinsic[:3, :3]
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-5)
    # five_people: the camera is 1.266 m above the floor, looking along +x.
    cfg = load_config("five_people")
    assert np.allclose(cfg.camera_position, [0, 0, 1.26614])
    assert cfg.extrinsic[:3, :3] @ np.array([0, 0, 1.0]) == pytest.approx(
        [0.997, 0, -0.0766], abs=1e-3
    )


def test_yaml_accepts_translation_and_rpy(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text(
        "extrinsic: {translation: [1, 2, 3], rpy: [0, 0, 1.5707963]}\nvoxel_size_m: 0.03\n"
    )
    cfg = PerceptionConfig.from_yaml(p)
    assert cfg.voxel_size_m == 0.03
    assert np.allclose(cfg.extrinsic[:3, 3], [1, 2, 3])
    assert np.allclose(cfg.extrinsic[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-6)


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"extrinsic": np.diag([1.0, 1.0, -1.0, 1.0])}, "extrinsic.*proper rotation"),
        ({"workspace_min": [0, 0, 1], "workspace_max": [1, 1, 0.5]}, "workspace_max"),
        ({"seeding": "magic"}, "seeding"),
        ({"voxel_size_m": 0}, "voxel_size_m"),
        ({"pixel_stride": 0}, "pixel_stride"),
        ({"cr_range": [170, 140]}, "cr_range"),
        ({"cluster_gap_voxels": 3}, "cluster_gap_voxels"),
        ({"voxel_sise_m": 0.02}, "voxel_sise_m.*unknown"),
    ],
)
def test_bad_parameters_raise_invalid_config_naming_the_field(data, match):
    with pytest.raises(InvalidConfig, match=match):
        PerceptionConfig.from_dict(data)


def test_bad_yaml_and_unknown_preset_raise(tmp_path):
    (tmp_path / "bad.yaml").write_text("a: [1, 2\n")
    with pytest.raises(InvalidConfig, match="bad YAML"):
        PerceptionConfig.from_yaml(tmp_path / "bad.yaml")
    with pytest.raises(InvalidConfig, match="no such preset"):
        load_config("no_such_preset")
