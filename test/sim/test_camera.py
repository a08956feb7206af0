"""The synthetic D415 renders the right geometry, noise, holes and colours."""

from __future__ import annotations

import numpy as np
import pytest
from hrc_sim.camera import (
    POINTCLOUD2_FIELDS,
    Box,
    CameraIntrinsics,
    Capsule,
    Cylinder,
    HalfSpacePlane,
    InvalidCameraConfig,
    Scene,
    SyntheticD415,
    default_scene,
    is_skin_ycbcr,
    kernels,
    look_at,
    reaching_person,
    to_pointcloud_fields,
    unpack_rgb,
)
from hrc_sim.camera.colours import CARDBOARD, RED, WHITE
from hrc_sim.camera.render import _pack
from hrc_sim.camera.shapes import transform_shape

K = CameraIntrinsics.d415_640x480()


def _clean(T, **kw) -> SyntheticD415:
    return SyntheticD415(intrinsics=K, T_base_camera=T, noise=False, holes=False, **kw)


@pytest.fixture(scope="module")
def default_frame():
    return SyntheticD415(seed=0).render(default_scene(), t=1.2)


def test_look_at_builds_a_rep103_optical_frame():
    T = look_at((0.0, 0.0, 1.0), (1.0, 0.0, 1.0))
    # Looking along +x with z up: image right is −y, image down is −z.
    np.testing.assert_allclose(T[:3, 2], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(T[:3, 0], [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(T[:3, 1], [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(T[:3, 3], [0, 0, 1])
    with pytest.raises(InvalidCameraConfig, match="parallel"):
        look_at((0, 0, 1), (0, 0, 0))


def test_intrinsics_reject_bad_values_and_give_2mm_rms_at_1m():
    assert K.depth_rms_m(1.0) == pytest.approx(0.08 / (670 * 0.055))
    assert 0.0021 < K.depth_rms_m(1.0) < 0.0023
    with pytest.raises(InvalidCameraConfig, match="fx"):
        CameraIntrinsics(640, 480, -1.0, 670.0, 320.0, 240.0)
    with pytest.raises(InvalidCameraConfig, match="max_range_m"):
        CameraIntrinsics(640, 480, 670.0, 670.0, 320.0, 240.0, min_range_m=2.0, max_range_m=1.0)


def test_table_seen_from_above_has_the_analytic_depth_without_noise():
    T = look_at((0.2, 0.0, 1.0), (0.2, 0.0, 0.0), up=(1.0, 0.0, 0.0))
    frame = _clean(T).render(Scene(walls=False), 0.0)
    table = frame.label_mask("table")
    assert table.mean() > 0.9
    np.testing.assert_allclose(frame.depth_m[table], 1.0, atol=2e-6)
    np.testing.assert_allclose(frame.xyz[table][:, 2], 1.0, atol=2e-6)
    # Back-projection is the pinhole model of thesis 3.2: x = (u − cx)·Z/fx.
    v, u = np.nonzero(table)
    np.testing.assert_allclose(frame.xyz[v, u, 0], (u - K.cx) / K.fx, atol=1e-5)
    pts, _ = frame.points_base()
    np.testing.assert_allclose(pts[:, 2], 0.0, atol=2e-6)


def test_capsule_surface_points_lie_at_the_radius_and_the_centre_pixel_depth_is_exact():
    a, b, r = np.array([1.0, -0.2, 0.5]), np.array([1.0, 0.2, 0.5]), 0.05
    T = look_at((0.0, 0.0, 0.5), (1.0, 0.0, 0.5))
    scene = Scene(walls=False, objects=(Capsule("cap", a, b, r, RED),))
    frame = _clean(T).render(scene, 0.0)
    m = frame.label_mask("cap")
    assert m.sum() > 2000
    pts, _ = frame.points_base()
    sel = frame.label_mask("cap")[frame.valid]
    p = pts[sel]
    s = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
    dist = np.linalg.norm(p - (a + s[:, None] * (b - a)), axis=1)
    np.testing.assert_allclose(dist, r, atol=2e-5)
    assert frame.depth_m[int(K.cy), int(K.cx)] == pytest.approx(1.0 - r, abs=1e-6)


def test_compiled_kernel_agrees_with_the_numpy_closed_forms():
    rng = np.random.default_rng(3)
    T = look_at((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    T_cb = np.linalg.inv(T)
    cam = _clean(T)
    rd = cam._rd
    R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    R *= np.sign(np.linalg.det(R))
    shapes = [
        Capsule("c", [1.2, -0.3, 0.1], [1.5, 0.2, -0.2], 0.08, RED),
        Box("b", [1.4, 0.1, 0.15], [0.2, 0.3, 0.1], WHITE, R),
        Cylinder("y", [1.1, 0.25, -0.2], [1.3, 0.3, 0.1], 0.06, CARDBOARD),
        HalfSpacePlane("p", [-1.0, 0.1, 0.0], 2.0, WHITE),
    ]
    H, W = K.shape
    for s in shapes:
        sc = transform_shape(s, T_cb[:3, :3], T_cb[:3, 3])
        kind, params = _pack(sc)
        tbuf = np.empty((H, W))
        labels = np.empty((H, W), np.int16)
        cos_inc = np.empty((H, W))
        rects = np.array([[0, H, 0, W]])
        kernels.cast(rd, np.array([kind]), params[None], rects, tbuf, labels, cos_inc)
        ref = sc.intersect(rd)
        hit = np.isfinite(ref)
        assert hit.sum() > 500, s.name
        np.testing.assert_array_equal(np.isfinite(tbuf), hit)
        np.testing.assert_allclose(tbuf[hit], ref[hit], rtol=1e-9, err_msg=s.name)
        n = sc.normal(rd[hit] * ref[hit][:, None])
        np.testing.assert_allclose(
            cos_inc[hit], -np.einsum("nk,nk->n", n, rd[hit]), atol=1e-9, err_msg=s.name
        )


def test_depth_noise_rms_at_one_metre_matches_the_stereo_model():
    # A wall 1 m in front of a camera looking straight at it: every pixel has Z = 1 m.
    T = look_at((1.5, 0.0, 0.5), (2.5, 0.0, 0.5))
    cam = SyntheticD415(intrinsics=K, T_base_camera=T, noise=True, holes=False, seed=1)
    frame = cam.render(Scene(), 0.0)
    wall = frame.label_mask("wall_x")
    assert wall.all()
    rms = float(np.sqrt(np.mean((frame.depth_m[wall].astype(float) - 1.0) ** 2)))
    assert rms == pytest.approx(float(K.depth_rms_m(1.0)), rel=0.2)


def test_holes_appear_only_when_enabled():
    scene = default_scene()
    clean = SyntheticD415(noise=True, holes=False, seed=0).render(scene, 1.2)
    holey = SyntheticD415(noise=True, holes=True, seed=0).render(scene, 1.2)
    hit = clean.labels >= 0
    z = np.where(hit, clean.depth_m, np.nan)
    in_range = hit & np.isfinite(z)
    assert np.array_equal(clean.valid, in_range)  # only range limits without holes
    lost = hit & ~holey.valid
    assert 0.01 < lost.mean() < 0.2
    # Stereo occlusion: pixels just left of the near person lose depth.
    person = holey.label_mask("person/")
    left_of_person = np.zeros_like(person)
    left_of_person[:, :-3] = person[:, 3:] & ~person[:, :-3]
    assert (~holey.valid[left_of_person]).mean() > 0.5


def test_same_seed_and_time_give_the_same_frame_and_another_seed_does_not():
    scene = default_scene()
    f1 = SyntheticD415(seed=7).render(scene, 0.9)
    f2 = SyntheticD415(seed=7).render(scene, 0.9)
    f3 = SyntheticD415(seed=8).render(scene, 0.9)
    np.testing.assert_array_equal(f1.depth_m, f2.depth_m)
    np.testing.assert_array_equal(f1.rgb, f2.rgb)
    assert not np.array_equal(f1.rgb, f3.rgb)
    both = f1.valid & f3.valid
    assert np.abs(f1.depth_m[both] - f3.depth_m[both]).max() > 1e-4


def test_skin_pixels_pass_the_thesis_ycbcr_rule_and_clothes_and_table_do_not(default_frame):
    f = default_frame
    skin = f.skin_mask
    assert skin.sum() > 3000
    assert is_skin_ycbcr(f.rgb[skin]).mean() > 0.99
    other = (f.labels >= 0) & ~skin
    assert other.sum() > 100_000
    assert is_skin_ycbcr(f.rgb[other]).mean() < 0.002
    for part in ("person/torso", "person/left_upper_arm", "table"):
        assert not is_skin_ycbcr(f.rgb[f.label_mask(part)]).any(), part


def test_cardboard_distractor_is_skin_coloured_but_not_labelled_skin():
    f = SyntheticD415(seed=0).render(default_scene(distractor=True), 0.0)
    card = f.label_mask("cardboard")
    assert card.sum() > 200
    assert not f.skin_mask[card].any()
    assert is_skin_ycbcr(f.rgb[card]).mean() > 0.95


def test_pointcloud_fields_pack_like_realsense_organized_and_unorganized(default_frame):
    f = default_frame
    org, h, w = to_pointcloud_fields(f, organized=True)
    assert (h, w) == K.shape and org.shape == (h * w,)
    assert org.dtype.itemsize == 32
    assert [(n, org.dtype.fields[n][1]) for n in ("x", "y", "z", "rgb")] == [
        (name, off) for name, off, _, _ in POINTCLOUD2_FIELDS
    ]
    np.testing.assert_array_equal(org["z"].reshape(h, w), f.xyz[..., 2])
    np.testing.assert_array_equal(unpack_rgb(org["rgb"]).reshape(h, w, 3), f.rgb)
    flat, h1, w1 = to_pointcloud_fields(f, organized=False)
    assert h1 == 1 and w1 == int(f.valid.sum()) == flat.shape[0]
    assert np.all(np.isfinite(flat["x"]))
    # Raw bytes: r, g, b sit at offsets 18, 17, 16 (PCL / sensor_msgs iterator layout).
    raw = org.tobytes()
    i = int(np.flatnonzero(f.valid.reshape(-1))[0])
    assert tuple(raw[32 * i + 16 : 32 * i + 19]) == tuple(f.rgb.reshape(-1, 3)[i][::-1])


def test_person_ground_truth_hand_moves_at_the_scripted_speed():
    for speed in (0.2, 0.5, 1.0):
        person = reaching_person(start_s=0.3, speed_m_s=speed)
        t_mid = 0.3 + person.reach_duration_s / 2
        hand = {c.name: c for c in person.truth(t_mid)}["right_hand"]
        assert np.linalg.norm(hand.velocity_a) == pytest.approx(speed, rel=1e-3)
        # The positions move consistently with the velocities between two 30 Hz frames.
        dt = 1 / 30
        a0 = {c.name: c for c in person.truth(t_mid - dt / 2)}["right_hand"].a
        a1 = {c.name: c for c in person.truth(t_mid + dt / 2)}["right_hand"].a
        assert np.linalg.norm(a1 - a0) / dt == pytest.approx(speed, rel=1e-3)
        still = {c.name: c for c in person.truth(0.0)}
        assert np.linalg.norm(still["right_hand"].velocity_a) == 0.0
    end = reaching_person(start_s=0.0, speed_m_s=0.5, target=(0.4, 0.0, 0.22))
    np.testing.assert_allclose(end.wrist(end.reach_duration_s + 0.1), [0.4, 0.0, 0.22], atol=1e-9)


def test_rendered_person_matches_its_ground_truth_and_torso_plane(default_frame):
    f = default_frame
    pts, _ = f.points_base()
    names = np.array(f.label_names)[f.labels[f.valid]]
    # Every valid forearm point lies on the ground-truth forearm surface (± noise).
    cap = {c.name: c for c in f.truth}["right_forearm"]
    p = pts[names == "person/right_forearm"]
    assert len(p) > 300
    ab = cap.b - cap.a
    s = np.clip((p - cap.a) @ ab / (ab @ ab), 0, 1)
    d = np.linalg.norm(p - (cap.a + s[:, None] * ab), axis=1) - cap.radius
    assert np.median(np.abs(d)) < 0.004
    # The torso plane: normal toward the robot, torso front points on it.
    (plane,) = f.truth_planes
    assert plane.signed_distance(np.zeros(3)) > 0.5
    torso = pts[names == "person/torso"]
    sd = plane.signed_distance(torso)
    assert np.mean(np.abs(sd) < 0.01) > 0.5  # most visible torso points are on the front
    assert np.all(sd < 0.025)  # nothing in front of the front face (σ_Z ≈ 4 mm here)


def test_a_moving_reach_is_visible_in_the_rendered_frames():
    scene = default_scene(reaching_person(start_s=0.0, speed_m_s=0.8))
    cam = SyntheticD415(seed=0)
    f0, f1 = cam.render(scene, 0.0), cam.render(scene, 0.4)
    p0 = f0.points_base()[0][
        (np.array(f0.label_names)[f0.labels[f0.valid]] == "person/right_hand")
    ]
    p1 = f1.points_base()[0][
        (np.array(f1.label_names)[f1.labels[f1.valid]] == "person/right_hand")
    ]
    assert len(p0) > 50 and len(p1) > 50
    moved = np.linalg.norm(p1.mean(axis=0) - p0.mean(axis=0))
    assert 0.15 < moved < 0.5  # 0.8 m/s for 0.4 s, seen through a visible-surface centroid


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_obstacle_scene_families_show_their_obstacle_and_their_empty_scene_does_not(seed):
    from hrc_sim.camera import SyntheticD415
    from hrc_sim.camera.obstacle_scenes import KINDS, obstacle_case

    cam = SyntheticD415(seed=seed)
    for kind in KINDS:
        case = obstacle_case(kind, seed)
        fr, fr0 = cam.render(case.scene, t=0.5), cam.render(case.empty, t=0.5)
        seen = sum(int((fr.label_mask(p) & fr.valid).sum()) for p in case.obstacle)
        gone = sum(int(fr0.label_mask(p).sum()) for p in case.obstacle)
        if kind == "moved_chair":  # the empty scene has the chair elsewhere
            moved = fr.label_mask("chair/") != fr0.label_mask("chair/")
            assert seen > 500 and moved.sum() > 500, (kind, seen)
        else:
            assert seen > 500 and gone == 0, (kind, seen, gone)
        if kind == "arm_from_outside":  # the shoulder end of the arm is outside the image
            names = [n for n in fr.label_names if n.startswith("person/")]
            assert "person/upper_arm" in names and "person/torso" not in fr.label_names
            a = next(o for o in case.scene.objects if o.name == "person/upper_arm").a
            T = np.linalg.inv(cam.T_base_camera)
            p = T[:3, :3] @ a + T[:3, 3]
            K = cam.intrinsics
            u = K.fx * p[0] / p[2] + K.cx
            assert p[2] <= 0 or not (0 <= u < K.width), u
    with pytest.raises(ValueError, match="unknown obstacle case"):
        obstacle_case("ghost", 0)
