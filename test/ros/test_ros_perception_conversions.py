"""PointCloud2 ↔ numpy/Cloud and HumanModel ↔ hrc_interfaces round trips and rejections."""

from __future__ import annotations

import numpy as np
import pytest
from hrc_kinematics.obstacles import HumanModel, Plane, Seeding
from hrc_perception.cloud import Cloud
from hrc_perception.ros.conversions import cloud_from_msg, cloud_to_msg, human_markers
from hrc_ros.conversions import (
    arrays_to_pointcloud2,
    human_model_from_msg,
    human_model_to_msg,
    pointcloud2_to_arrays,
)
from hrc_ros.errors import HumanModelMessageError, MessageError, PointCloudMessageError
from hrc_ros.stamps import sec_to_stamp, stamp_to_sec
from sensor_msgs.msg import PointCloud2, PointField
from visualization_msgs.msg import Marker

RNG = np.random.default_rng(6)


def _organized(h=4, w=5):
    xyz = RNG.uniform(-2, 2, (h, w, 3)).astype(np.float32)
    xyz[1, 2] = np.nan
    rgb = RNG.integers(0, 256, (h, w, 3), dtype=np.uint8)
    return xyz, rgb


def test_organized_cloud_round_trips_with_nan_pixels_and_colour():
    xyz, rgb = _organized()
    msg = arrays_to_pointcloud2(xyz, rgb, frame_id="cam", stamp=sec_to_stamp(12.5))
    assert (msg.height, msg.width, msg.point_step, len(msg.data)) == (4, 5, 16, 4 * 5 * 16)
    assert not msg.is_dense
    xyz2, rgb2 = pointcloud2_to_arrays(msg)
    np.testing.assert_array_equal(xyz2, xyz)  # NaN == NaN for assert_array_equal
    np.testing.assert_array_equal(rgb2, rgb)


def test_unorganized_cloud_drops_non_finite_points_and_keeps_their_colour_aligned():
    xyz = RNG.uniform(-1, 1, (10, 3)).astype(np.float32)
    xyz[[2, 7], 1] = np.nan
    rgb = RNG.integers(0, 256, (10, 3), dtype=np.uint8)
    xyz2, rgb2 = pointcloud2_to_arrays(
        arrays_to_pointcloud2(xyz, rgb, frame_id="c", stamp=sec_to_stamp(0))
    )
    keep = np.isfinite(xyz).all(axis=1)
    np.testing.assert_array_equal(xyz2, xyz[keep])
    np.testing.assert_array_equal(rgb2, rgb[keep])


def test_packed_rgb_uses_the_pcl_byte_order():
    msg = arrays_to_pointcloud2(np.zeros((1, 3), np.float32), np.array([[10, 20, 30]], np.uint8),
                                frame_id="c", stamp=sec_to_stamp(0))  # fmt: skip
    packed = np.frombuffer(bytes(msg.data[12:16]), "<u4")[0]
    assert packed == (10 << 16) | (20 << 8) | 30


def test_cloud_without_colour_has_no_rgb_field_and_decodes_to_none():
    msg = arrays_to_pointcloud2(np.ones((3, 3), np.float32), frame_id="c", stamp=sec_to_stamp(0))
    assert [f.name for f in msg.fields] == ["x", "y", "z"]
    assert pointcloud2_to_arrays(msg)[1] is None


def _foreign_cloud(dtype: np.dtype, values: dict, fields: list[PointField], *, h=2, w=3,
                   pad=0, bigendian=False) -> PointCloud2:  # fmt: skip
    arr = np.zeros((h, w), dtype=dtype)
    for k, v in values.items():
        arr[k] = v
    rows = arr.view(np.uint8).reshape(h, w * dtype.itemsize)
    rows = np.concatenate([rows, np.zeros((h, pad), np.uint8)], axis=1)
    msg = PointCloud2(height=h, width=w, fields=fields, is_bigendian=bigendian,
                      point_step=dtype.itemsize, row_step=w * dtype.itemsize + pad)  # fmt: skip
    msg.data = rows.tobytes()
    return msg


def test_foreign_layouts_with_padding_reordered_fields_and_row_padding_decode():
    dt = np.dtype({"names": ["rgb", "z", "x", "y"], "formats": ["<u4", "<f4", "<f4", "<f4"],
                   "offsets": [0, 8, 12, 16], "itemsize": 24})  # fmt: skip
    f = [PointField(name="rgb", offset=0, datatype=PointField.UINT32, count=1),
         PointField(name="z", offset=8, datatype=PointField.FLOAT32, count=1),
         PointField(name="x", offset=12, datatype=PointField.FLOAT32, count=1),
         PointField(name="y", offset=16, datatype=PointField.FLOAT32, count=1)]  # fmt: skip
    x = RNG.uniform(-1, 1, (2, 3)).astype(np.float32)
    msg = _foreign_cloud(
        dt, {"x": x, "y": 2 * x, "z": 3 * x, "rgb": (1 << 16) | (2 << 8) | 3}, f, pad=8
    )
    xyz, rgb = pointcloud2_to_arrays(msg)
    np.testing.assert_array_equal(xyz, np.stack([x, 2 * x, 3 * x], axis=-1))
    np.testing.assert_array_equal(rgb[0, 0], [1, 2, 3])


def test_big_endian_clouds_decode():
    dt = np.dtype(
        {"names": ["x", "y", "z"], "formats": [">f4"] * 3, "offsets": [0, 4, 8], "itemsize": 12}
    )
    f = [
        PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
        for i, n in enumerate("xyz")
    ]
    x = RNG.uniform(-1, 1, (2, 3)).astype(np.float32)
    xyz, _ = pointcloud2_to_arrays(
        _foreign_cloud(dt, {"x": x, "y": x, "z": -x}, f, bigendian=True)
    )
    np.testing.assert_array_equal(xyz[..., 2], -x)


def test_cloud_dataclass_round_trips_frame_stamp_and_colour():
    xyz, rgb = _organized()
    cloud = Cloud(xyz, rgb, frame="camera_color_optical_frame", stamp=1700000000.123456)
    back = cloud_from_msg(cloud_to_msg(cloud))
    assert back.frame == cloud.frame and back.organized
    assert back.stamp == pytest.approx(cloud.stamp, abs=1e-6)
    np.testing.assert_array_equal(back.rgb, rgb)


def test_cloud_missing_z_is_rejected_with_the_field_list():
    msg = arrays_to_pointcloud2(np.ones((3, 3), np.float32), frame_id="c", stamp=sec_to_stamp(0))
    msg.fields = [f for f in msg.fields if f.name != "z"]
    with pytest.raises(PointCloudMessageError, match=r"no 'z' field \(fields: \['x', 'y'\]\)"):
        pointcloud2_to_arrays(msg)


def test_cloud_with_double_coordinates_is_rejected():
    msg = arrays_to_pointcloud2(np.ones((3, 3), np.float32), frame_id="c", stamp=sec_to_stamp(0))
    msg.fields[0].datatype = PointField.FLOAT64
    with pytest.raises(PointCloudMessageError, match="field 'x' must be one FLOAT32"):
        pointcloud2_to_arrays(msg)


def test_nan_filled_cloud_is_rejected_as_having_no_finite_point():
    msg = arrays_to_pointcloud2(
        np.full((2, 4, 3), np.nan, np.float32), frame_id="c", stamp=sec_to_stamp(0)
    )
    with pytest.raises(PointCloudMessageError, match="no finite point among 8"):
        pointcloud2_to_arrays(msg)


def test_truncated_cloud_data_is_rejected_with_the_sizes():
    msg = arrays_to_pointcloud2(np.ones((5, 3), np.float32), frame_id="c", stamp=sec_to_stamp(0))
    msg.data = bytes(msg.data[:-4])
    with pytest.raises(
        PointCloudMessageError, match=r"sizes disagree: 1 x 5 points.*76 data bytes"
    ):
        pointcloud2_to_arrays(msg)
    assert issubclass(PointCloudMessageError, MessageError)


def test_stamps_convert_to_seconds_and_back_to_the_nanosecond():
    t = sec_to_stamp(1700000000.25)
    assert (t.sec, t.nanosec) == (1700000000, 250000000)
    assert stamp_to_sec(t) == 1700000000.25
    with pytest.raises(ValueError, match="finite t >= 0"):
        sec_to_stamp(float("nan"))


def _human() -> HumanModel:
    return HumanModel(
        centers=RNG.uniform(-1, 1, (4, 3)),
        radii=np.array([0.1, 0.12, 0.08, 0.2]),
        velocities=RNG.uniform(-0.5, 0.5, (4, 3)),
        ids=np.array([3, 9, 11, 12]),
        person=np.array([0, 0, -1, 1]),  # two people and an unknown object
        planes=(Plane(np.array([0.0, 1.0, 0.0]), -0.4, inliers=1234),),
        stamp=123.456789,
        frame="elfin_base_link",
        seeding=Seeding.SKIN,
        timings_s={"segment": 0.004, "fit": 0.002},
    )


def test_human_model_round_trips_through_its_message():
    model = _human()
    back = human_model_from_msg(human_model_to_msg(model))
    for name in ("centers", "radii", "velocities", "ids", "person"):
        np.testing.assert_array_equal(getattr(back, name), getattr(model, name))
    assert back.is_person.tolist() == [True, True, False, True]
    assert back.planes[0].inliers == 1234
    np.testing.assert_array_equal(back.planes[0].normal, model.planes[0].normal)
    assert back.planes[0].offset == model.planes[0].offset
    assert (back.frame, back.seeding, back.timings_s) == (
        model.frame,
        model.seeding,
        model.timings_s,
    )
    assert back.stamp == pytest.approx(model.stamp, abs=1e-9)


def test_empty_human_model_round_trips():
    back = human_model_from_msg(human_model_to_msg(HumanModel(frame="base", stamp=1.0)))
    assert back.is_empty and back.frame == "base"


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda m: setattr(m.spheres[0], "radius", float("nan")), "non-finite"),
        (lambda m: setattr(m.spheres[1], "radius", -0.1), "negative sphere radii"),
        (lambda m: setattr(m, "seeding", "psychic"), "unknown seeding 'psychic'"),
        (lambda m: setattr(m.header, "frame_id", ""), "frame_id is empty"),
        (lambda m: setattr(m, "plane_inliers", [1, 2]), "1 planes with 2 inlier counts"),
        (lambda m: setattr(m.planes[0], "coef", [0.0, 0.0, 0.0, 1.0]), "non-zero normal"),
    ],
)
def test_malformed_human_model_messages_are_rejected_with_the_reason(mutate, match):
    msg = human_model_to_msg(_human())
    mutate(msg)
    with pytest.raises(HumanModelMessageError, match=match):
        human_model_from_msg(msg)


def test_human_markers_draw_every_sphere_and_plane_after_a_delete_all():
    model = _human()
    arr = human_markers(model, sec_to_stamp(1.0))
    assert arr.markers[0].action == Marker.DELETEALL
    spheres = [m for m in arr.markers if m.type == Marker.SPHERE]
    assert len(spheres) == 4 and spheres[3].scale.x == pytest.approx(0.4)
    (plane,) = [m for m in arr.markers if m.type == Marker.CUBE]
    p = np.array([plane.pose.position.x, plane.pose.position.y, plane.pose.position.z])
    assert model.planes[0].signed_distance(p) == pytest.approx(0.0, abs=1e-12)


def test_the_header_stamp_is_read_from_cdr_bytes_without_decoding():
    from hrc_ros.errors import PointCloudMessageError
    from hrc_ros.stamps import cdr_header_stamp
    from rclpy.serialization import serialize_message

    msg = arrays_to_pointcloud2(np.zeros((2, 3, 3), np.float32), frame_id="c",
                                stamp=sec_to_stamp(1_700_000_000.25))  # fmt: skip
    assert cdr_header_stamp(serialize_message(msg)) == pytest.approx(1_700_000_000.25, abs=1e-9)
    with pytest.raises(PointCloudMessageError, match="not a CDR message"):
        cdr_header_stamp(b"\x01\x02")
