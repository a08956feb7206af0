"""realsense2_camera's default output: unorganized (height 1), dense PointCloud2 at 640x480.

The clouds are generated here from the synthetic D415 (the layout realsense2_camera publishes:
x, y, z, rgb float32, point_step 16, invalid points dropped), decoded without copies and
perceived like the organized frame they come from.
"""

import numpy as np
import pytest
from hrc_perception.cloud import Cloud
from hrc_perception.pipeline import perceive_frame
from perception_helpers import cell_config, sample_capsule_surface

camera_mod = pytest.importorskip("hrc_sim.camera")
conv = pytest.importorskip("hrc_perception.ros.conversions")
ros_conv = pytest.importorskip("hrc_ros.conversions")
stamps = pytest.importorskip("hrc_ros.stamps")


def _unorganized_msg(fr):
    ok = fr.valid
    return ros_conv.arrays_to_pointcloud2(
        fr.xyz[ok], fr.rgb[ok], frame_id="camera_color_optical_frame",
        stamp=stamps.sec_to_stamp(fr.stamp),
    )  # fmt: skip


@pytest.mark.parametrize("seed", [0, 1])
def test_an_unorganized_realsense_cloud_is_decoded_as_a_view_and_finds_the_person(seed):
    cam = camera_mod.SyntheticD415(seed=seed)
    scene = camera_mod.default_scene(
        camera_mod.reaching_person(start_s=0.2, speed_m_s=0.4 + 0.2 * seed)
    )
    cfg = cell_config(cam)
    rng = np.random.default_rng(seed)
    for t in (0.5, 1.0, 1.5):
        fr = cam.render(scene, t=t)
        msg = _unorganized_msg(fr)
        assert msg.height == 1 and msg.is_dense and msg.width > 250_000
        cloud = conv.cloud_from_msg(msg)
        assert not cloud.organized and cloud.xyz.shape == (msg.width, 3)
        buf = np.frombuffer(msg.data, np.uint8)
        assert np.shares_memory(cloud.xyz, buf) and np.shares_memory(cloud.rgb, buf)  # no copy
        np.testing.assert_array_equal(cloud.xyz, fr.xyz[fr.valid])
        np.testing.assert_array_equal(cloud.rgb, fr.rgb[fr.valid])
        res = perceive_frame(cloud, cfg)
        org = perceive_frame(Cloud(fr.xyz, fr.rgb), cfg)
        m = res.model
        assert len(m.planes) == len(org.model.planes) == 1 and m.is_person.sum() >= 5
        # Thinned in the crop to about the organized stride-2 density (not all 296k points).
        n_unorg, n_org = res.debug.points.shape[0], org.debug.points.shape[0]
        assert 0.5 * n_org < n_unorg < 2.0 * n_org, (n_unorg, n_org)
        for cap in fr.truth:
            if "forearm" in cap.name or "hand" in cap.name:
                P = sample_capsule_surface(cap.a, cap.b, cap.radius, 400, rng)
                P = P[np.all((P >= cfg.workspace_min) & (P <= cfg.workspace_max), axis=1)]
                if P.shape[0] < 50:
                    continue
                d = np.linalg.norm(P[:, None] - m.centers[None], axis=2)
                behind = m.planes[0].signed_distance(P) <= -cfg.sphere_margin_m
                assert ((d <= m.radii).any(axis=1) | behind).mean() >= 0.95, (t, cap.name)


def test_a_non_dense_unorganized_cloud_drops_its_invalid_points():
    fr = camera_mod.SyntheticD415(seed=0).render(camera_mod.default_scene(), t=1.0)
    xyz = fr.xyz.reshape(-1, 3)
    msg = ros_conv.arrays_to_pointcloud2(
        xyz, fr.rgb.reshape(-1, 3), frame_id="c", stamp=stamps.sec_to_stamp(1.0)
    )
    assert not msg.is_dense
    cloud = conv.cloud_from_msg(msg)
    assert np.isfinite(cloud.xyz).all() and cloud.xyz.shape[0] == int(fr.valid.sum())
    # A cloud that claims to be dense but holds NaN points: the crop skips them.
    msg.is_dense = True
    res = perceive_frame(conv.cloud_from_msg(msg), cell_config(camera_mod.SyntheticD415()))
    assert len(res.model.planes) == 1
