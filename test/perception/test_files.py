import numpy as np
import pytest
from hrc_perception.cloud import Cloud, cloud_from_depth
from hrc_perception.errors import InvalidCloud, PcdFormatError
from hrc_perception.files import read_pcd, read_rgbd_pngs, write_pcd
from perception_helpers import DATA, FIVE_K, TUM_K


def test_binary_compressed_pcd_keeps_the_organized_grid_and_colour(five_people):
    assert five_people.organized and five_people.xyz.shape == (480, 640, 3)
    assert int(five_people.valid_mask().sum()) == 239_075  # as the data README says
    from PIL import Image

    rgb = np.asarray(Image.open(DATA / "derived_five_people_rgb.png"))[..., :3]
    assert np.array_equal(five_people.rgb, rgb)


def test_pcd_reader_agrees_with_open3d_point_by_point(five_people):
    o3d = pytest.importorskip("open3d")
    pc = o3d.io.read_point_cloud(str(DATA / "pcl_five_people.pcd"), remove_nan_points=False)
    ref = np.asarray(pc.points).reshape(480, 640, 3)
    ok = np.isfinite(ref[..., 2])
    assert np.array_equal(ok, five_people.valid_mask())
    assert np.allclose(ref[ok], five_people.xyz[ok], atol=1e-6)


def test_depth_png_pair_gives_the_same_cloud_as_the_pcd(five_people):
    c = read_rgbd_pngs(
        DATA / "derived_five_people_depth_mm_u16.png", DATA / "derived_five_people_rgb.png", FIVE_K
    )
    ok = c.valid_mask() & five_people.valid_mask()
    assert ok.sum() > 230_000
    assert np.abs(c.xyz[ok] - five_people.xyz[ok]).max() < 0.003  # mm quantization of the PNG


@pytest.mark.parametrize("kind", ["binary", "ascii"])
def test_written_pcd_reads_back_unchanged(tmp_path, kind):
    rng = np.random.default_rng(0)
    xyz = rng.uniform(-1, 1, (6, 5, 3)).astype(np.float32)
    xyz[0, 0] = np.nan
    rgb = rng.integers(0, 256, (6, 5, 3), dtype=np.uint8)
    write_pcd(tmp_path / "c.pcd", Cloud(xyz, rgb), data=kind)
    back = read_pcd(tmp_path / "c.pcd")
    assert back.xyz.shape == (6, 5, 3) and np.isnan(back.xyz[0, 0]).all()
    assert np.allclose(back.xyz[1:], xyz[1:], atol=1e-5)
    assert np.array_equal(back.rgb, rgb)


def test_tum_pngs_round_trip_through_a_binary_pcd(tmp_path, tum_desk):
    write_pcd(tmp_path / "tum.pcd", tum_desk)
    back = read_pcd(tmp_path / "tum.pcd")
    assert np.array_equal(back.valid_mask(), tum_desk.valid_mask())
    assert int(back.valid_mask().sum()) == 248_250  # the shared derived PCD has the same count


def test_unorganized_pcd_drops_invalid_points(tmp_path):
    xyz = np.array([[0, 0, 1], [np.nan, np.nan, np.nan], [1, 2, 3]], dtype=np.float32)
    write_pcd(tmp_path / "u.pcd", Cloud(xyz))
    back = read_pcd(tmp_path / "u.pcd")
    assert not back.organized and back.xyz.shape == (2, 3) and back.rgb is None


def test_bad_pcd_files_raise_typed_errors(tmp_path):
    with pytest.raises(PcdFormatError, match="cannot read"):
        read_pcd(tmp_path / "missing.pcd")
    (tmp_path / "nodata.pcd").write_text("VERSION 0.7\nFIELDS x y z\n")
    with pytest.raises(PcdFormatError, match="no DATA line"):
        read_pcd(tmp_path / "nodata.pcd")
    good = (DATA / "pcl_five_people.pcd").read_bytes()
    (tmp_path / "cut.pcd").write_bytes(good[: len(good) // 2])
    with pytest.raises(PcdFormatError, match=r"do not match|corrupt"):
        read_pcd(tmp_path / "cut.pcd")
    (tmp_path / "noxyz.pcd").write_text(
        "FIELDS a b\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2\n"
    )
    with pytest.raises(PcdFormatError, match="needs fields x y z"):
        read_pcd(tmp_path / "noxyz.pcd")


def test_depth_back_projection_follows_the_pinhole_model():
    depth = np.zeros((4, 6), dtype=np.uint16)
    depth[2, 5] = 2000
    c = cloud_from_depth(depth, TUM_K.__class__(100.0, 200.0, 1.0, 1.0, 0.001))
    assert np.allclose(c.xyz[2, 5], [2.0 * (5 - 1) / 100, 2.0 * (2 - 1) / 200, 2.0])
    assert np.isnan(c.xyz[0, 0]).all()
    with pytest.raises(InvalidCloud, match="colour image"):
        cloud_from_depth(depth, TUM_K, rgb=np.zeros((4, 5, 3), np.uint8))
    with pytest.raises(InvalidCloud, match=r"\(N, 3\) or \(H, W, 3\)"):
        Cloud(np.zeros((3, 2)))
