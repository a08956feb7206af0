"""The pipeline on the synthetic D415 (hrc_sim.camera): coverage, false spheres, torso, velocity."""

import numpy as np
import pytest
from hrc_kinematics.obstacles import Seeding
from hrc_perception.cloud import Cloud
from hrc_perception.pipeline import Perception, learn_background, perceive_frame
from perception_helpers import (
    CELL_MAX,
    CELL_MIN,
    cell_config,
    point_capsule_distance,
    sample_capsule_surface,
)

camera_mod = pytest.importorskip("hrc_sim.camera")
FRAME_TIMES = (0.0, 0.8, 1.2, 2.0)  # at rest, mid-reach, late reach, holding at the target


@pytest.fixture(scope="module")
def camera():
    return camera_mod.SyntheticD415(seed=0)


@pytest.fixture(scope="module")
def frames(camera):
    scene = camera_mod.default_scene(distractor=True)
    return [camera.render(scene, t=t) for t in FRAME_TIMES]


def _cloud(fr):
    return Cloud(fr.xyz, fr.rgb, stamp=fr.stamp)


def _in_box(p):
    return np.all((p >= CELL_MIN) & (p <= CELL_MAX), axis=1)


def test_arm_capsules_are_enclosed_by_the_spheres_and_the_plane(camera, frames):
    """Forearms and hands: >= 95 % inside a sphere or behind; upper arms >= 99 %.

    Behind: at least ``sphere_margin_m`` behind the published plane. A forearm within
    ``plane_tolerance_m`` (45 mm) of the torso plane is the plane's, not a sphere's: spheres
    alone cover 86–93 % of the worst forearm (camera seeds 0–2; with 30 mm 99–100 %), sphere
    or behind 100 %.

    What is guaranteed for an upper arm: every sampled surface point is inside some sphere or
    at least ``sphere_margin_m`` (10 mm) on the far side of the published torso plane, which the
    controllers keep the robot in front of. Spheres alone cover only 20–70 % of an upper arm
    hanging beside the torso (the camera sees its outer side; the inner side and the shoulder
    lie in or behind the torso plane); fitting spheres also to the voxels up to 5 cm behind the
    plane doubles the spheres (9–13 → 15–27) and still covers only 80–93 %.
    """
    cfg = cell_config(camera)
    rng = np.random.default_rng(0)
    upper_sphere_only = []
    for fr in frames:
        m = perceive_frame(_cloud(fr), cfg).model
        assert m.seeding is Seeding.SKIN and len(m.planes) == 1
        for cap in fr.truth:
            if not any(k in cap.name for k in ("forearm", "hand", "upper_arm")):
                continue
            P = sample_capsule_surface(cap.a, cap.b, cap.radius, 600, rng)
            P = P[_in_box(P)]
            in_sphere = (np.linalg.norm(P[:, None] - m.centers[None], axis=2) <= m.radii).any(1)
            behind = m.planes[0].signed_distance(P) <= -cfg.sphere_margin_m
            if "upper_arm" in cap.name:
                assert (in_sphere | behind).mean() >= 0.99, (fr.stamp, cap.name)  # measured 1.0
                upper_sphere_only.append(in_sphere.mean())
            else:  # a forearm or hand within plane_tolerance_m of the torso is the plane's
                assert (in_sphere | behind).mean() >= 0.95, (fr.stamp, cap.name, in_sphere.mean())
    assert min(upper_sphere_only) < 0.95  # why the plane clause is needed (measured 0.20)


def test_no_person_sphere_is_far_from_the_person(camera, frames):
    cfg = cell_config(camera)
    scene = camera_mod.default_scene(distractor=True)
    empty = camera_mod.Scene(objects=scene.objects, person=None)
    bg = learn_background([_cloud(camera.render(empty, t=0.1 * k)) for k in range(3)], cfg)
    for fr in frames:
        m = perceive_frame(_cloud(fr), cfg).model
        c = m.centers[m.is_person]
        d = np.min([point_capsule_distance(c, t.a, t.b, t.radius) for t in fr.truth], axis=0)
        assert d.max() <= 0.10, (fr.stamp, d.max())  # no person sphere on the distractor box
        assert d.max() <= 0.02  # in fact every centre is at or inside a body capsule
        assert (~m.is_person).sum() >= 4  # the table objects are obstacles (no background)
        # With a background model of the empty cell, every sphere is on the person.
        m = perceive_frame(_cloud(fr), cfg, background=bg).model
        d = np.min(
            [point_capsule_distance(m.centers, t.a, t.b, t.radius) for t in fr.truth], axis=0
        )
        assert m.n_spheres >= 5 and d.max() <= 0.02, (fr.stamp, d.max())


def test_torso_normal_is_within_10_degrees_of_the_truth(camera, frames):
    cfg = cell_config(camera)
    for fr in frames:
        for seed in range(3):
            m = perceive_frame(_cloud(fr), cfg, seed=seed).model
            cos = float(m.planes[0].normal @ fr.truth_planes[0].normal)
            assert np.degrees(np.arccos(min(cos, 1.0))) <= 10.0  # same side too (toward robot)


def test_an_empty_cell_with_a_skin_coloured_box_reports_no_human(camera):
    scene = camera_mod.default_scene(distractor=True)
    empty = camera_mod.Scene(objects=scene.objects, person=None)
    fr = camera.render(empty, t=0.0)
    for cloud in (_cloud(fr), _cloud(fr).without_colour()):
        assert perceive_frame(cloud, cell_config(camera)).model.seeding is Seeding.NONE


def test_geometry_only_seeding_finds_the_person_without_colour(camera, frames):
    m = perceive_frame(_cloud(frames[2]).without_colour(), cell_config(camera)).model
    assert m.seeding is Seeding.GEOMETRY and len(m.planes) == 1 and m.n_spheres >= 5


def test_background_model_from_empty_frames_removes_the_table_objects(camera):
    scene = camera_mod.default_scene(distractor=True)
    empty = camera_mod.Scene(objects=scene.objects, person=None)
    cfg = cell_config(camera, require_torso=False, min_person_voxels=20, seeding="geometry")
    fr_empty = camera.render(empty, t=0.0)
    # Without a background model, an object on the table is "the largest cluster".
    assert perceive_frame(_cloud(fr_empty), cfg).model.seeding is Seeding.GEOMETRY
    bg = learn_background([_cloud(camera.render(empty, t=0.1 * k)) for k in range(3)], cfg)
    later = camera.render(empty, t=1.0)  # new noise, new holes
    m_later = perceive_frame(_cloud(later), cfg, background=bg).model
    assert m_later.seeding is Seeding.NONE and m_later.n_spheres == 0
    fr = camera.render(scene, t=1.2)
    m = perceive_frame(_cloud(fr), cfg, background=bg).model
    assert m.seeding is Seeding.GEOMETRY and m.n_spheres >= 5


@pytest.mark.parametrize("speed", [0.2, 0.5, 1.0])
def test_tracked_hand_velocity_is_within_20_percent_of_the_scripted_speed(speed):
    person = camera_mod.reaching_person(start_s=0.3, speed_m_s=speed)
    scene = camera_mod.default_scene(person)
    end = 0.3 + person.reach_duration_s
    errs, ids = [], []
    for cam_seed in (0, 1):  # two noise realisations: one reach's p90 is a handful of frames
        camera = camera_mod.SyntheticD415(seed=cam_seed)
        perc = Perception(cell_config(camera))
        for k in range(int(min(end, 1.2) * 30) + 1):
            t = k / 30
            fr = camera.render(scene, t=t)
            m = perc.process(_cloud(fr))
            if t < 0.3 + 5 / 30 or t > end:  # five frames for the filter to pick up the motion
                continue
            hand = next(c for c in fr.truth if c.name == "right_hand")
            i = int(np.argmin(np.linalg.norm(m.centers - hand.b, axis=1)))
            v_true = hand.velocity_b
            errs.append(np.linalg.norm(m.velocities[i] - v_true) / np.linalg.norm(v_true))
            ids.append((cam_seed, int(m.ids[i])))
    assert len(errs) >= 6
    assert np.median(errs) <= 0.20, np.round(errs, 2)
    # Worst frames over the reach (camera seeds 0-3 pooled: p90 0.21 / 0.16 / 0.22 at
    # 0.2 / 0.5 / 1.0 m/s; unchanged by the priors' slow-speed damping, 0.23 / 0.15 / 0.21).
    assert np.percentile(errs, 90) <= 0.25, np.round(errs, 2)
    assert len(set(ids)) <= max(4, len(ids) // 3)  # the hand sphere keeps its id


@pytest.mark.parametrize(
    ("seed", "position"), [(0, (0.85, 0.0)), (1, (0.80, -0.15)), (2, (0.90, 0.15))]
)
def test_a_standing_person_reads_near_zero_velocity_without_drift(seed, position):
    cam = camera_mod.SyntheticD415(seed=seed)
    person = camera_mod.reaching_person(start_s=100.0, position_xy=position)  # never moves
    scene = camera_mod.default_scene(person)
    speeds, vels, steps = [], [], []
    for steady_spheres in (True, False):
        perc = Perception(cell_config(cam), steady_spheres=steady_spheres)
        sp, v, off = [], [], []
        for k in range(45):
            m = perc.process(_cloud(cam.render(scene, t=k / 30)))
            if k >= 10:
                sp.append(np.linalg.norm(m.velocities[m.is_person], axis=1))
                v.append(m.velocities[m.is_person])
                assert len(m.planes) == 1
                off.append(m.planes[0].offset)  # the plane's distance from the robot base
        speeds.append(np.concatenate(sp))
        vels.append(np.concatenate(v))
        steps.append(np.abs(np.diff(off)).max())
    # The torso plane holds still: kept from frame to frame unless beaten (here 1 / 3 / 5 mm
    # largest step at the robot base; drawn afresh every frame 58 / 66 / 73 mm. 36 random
    # positions: <= 5 mm at 33, one-way switches toward the robot of 15-43 mm at 3; afresh
    # 39-93 mm and 4-8° of tilt at all).
    assert steps[0] <= 0.01 < steps[1], steps
    sp, v = speeds[0], vels[0]
    # Steady spheres and plane (seeded at last frame's centres, slow-speed prediction damped;
    # last frame's plane kept unless beaten), p90 over these three: 0.032, 0.027, 0.035 m/s.
    # 36 random positions (two seeds): median 0.031, worst 0.054, 35 of 36 <= 0.05; with the
    # plane drawn afresh 27 of 36, worst 0.175: spheres at the plane's cut came and went and
    # read as motion. Re-tiled every frame (thesis Algorithm 3.2 alone): 0.086, 0.092, 0.134.
    # The goal, p90 <= 0.05 m/s, at each of these positions.
    assert np.median(sp) <= 0.03 and np.percentile(sp, 90) <= 0.05, np.percentile(sp, [50, 90])
    assert np.percentile(sp, 90) < 0.8 * np.percentile(speeds[1], 90)
    assert np.linalg.norm(v.mean(axis=0)) <= 0.02  # no drift


def test_thesis_region_growing_at_10_degrees_loses_most_of_the_person(camera, frames):
    cfg = cell_config(camera)
    eu = perceive_frame(_cloud(frames[2]), cfg).debug
    rg = perceive_frame(_cloud(frames[2]), cfg.replace(segmentation="region_growing")).debug
    n_eu, n_rg = int((eu.person >= 0).sum()), int((rg.person >= 0).sum())
    assert n_rg < 0.5 * n_eu  # measured 561 of 1476 voxels: curved limbs break the 10° test
    wide = perceive_frame(
        _cloud(frames[2]), cfg.replace(segmentation="region_growing", rg_angle_deg=30)
    )
    assert (wide.debug.person >= 0).sum() > 0.9 * n_eu
