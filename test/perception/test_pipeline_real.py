"""The pipeline on real captures: five people in a corridor (Kinect) and a TUM desk with nobody."""

import numpy as np
import pytest
from hrc_kinematics.obstacles import UNKNOWN_OBJECT, Seeding
from hrc_perception.config import load_config
from hrc_perception.pipeline import learn_background, perceive_frame
from hrc_perception.skin import skin_mask


def _inside(points, lo, hi):
    return np.all((points[:, None] >= lo[None]) & (points[:, None] <= hi[None]), axis=2)


def _people_found(res, lo, hi):
    """Box index of each found person (each person's voxels must sit in one box)."""
    d = res.debug
    found = []
    for i in range(int(d.person.max()) + 1):
        in_box = _inside(d.grid.centroids[d.person == i], lo, hi).mean(axis=0)
        assert in_box.max() > 0.99
        found.append(int(np.argmax(in_box)))
    return found


@pytest.mark.parametrize("stride", [1, 2])
@pytest.mark.parametrize("colour", [True, False])
def test_five_people_are_found_and_no_sphere_lands_off_a_person(
    five_people, person_boxes, colour, stride
):
    cloud = five_people if colour else five_people.without_colour()
    res = perceive_frame(cloud, load_config("five_people").replace(pixel_stride=stride))
    m, d = res.model, res.debug
    lo, hi = person_boxes
    assert m.seeding is (Seeding.SKIN if colour else Seeding.GEOMETRY)
    # Each found person's voxels sit in one hand-labelled box, a different box per person.
    assert sorted(_people_found(res, lo, hi)) == [0, 1, 2, 3, 4]  # 5 of 5 people
    assert len(m.planes) == 5 and not d.oversize
    if stride == 1:
        # White and grey shirts touch: one 6.1k-voxel cluster (> max_person_voxels), split in two.
        assert len(d.split) == 2 and min(d.split) > 2500
    # Every plane's inliers lie on a person; every sphere's visible centre is inside a box.
    assert _inside(d.grid.centroids[d.plane_inlier], lo, hi).any(axis=1).all()
    assert _inside(d.visible_centers[m.is_person], lo, hi).any(axis=1).all()  # 0 off people
    assert m.n_spheres >= 5 * 5
    # The people walk away from the camera (and the pretend robot): torso normals point back.
    assert all(p.normal[0] < -0.8 for p in m.planes)


def test_merged_people_the_split_cannot_separate_are_still_reported(five_people, person_boxes):
    # One peak per 3 m: the split never cuts, so white + grey stay one over-size cluster. The
    # 30 mm plane tolerance of before leaves more points in front of the planes: 50 spheres,
    # more than one person's cap (40), which is what this checks (45 mm: 33).
    cfg = load_config("five_people").replace(
        pixel_stride=1, split_min_separation_m=3.0, plane_tolerance_m=0.03
    )
    res = perceive_frame(five_people, cfg)
    d, lo, hi = res.debug, *person_boxes
    assert len(d.oversize) == 1 and len(res.model.planes) == 4
    merged = d.grid.centroids[d.person == d.oversize[0]]
    assert merged.shape[0] > cfg.max_person_voxels
    assert _inside(merged, lo[2:4], hi[2:4]).any(axis=1).mean() > 0.99  # white + grey boxes
    sph = res.person_of_sphere == d.oversize[0]
    assert sph.sum() > cfg.max_spheres  # more spheres than one person may have
    assert _inside(d.visible_centers[res.model.is_person], lo, hi).any(axis=1).all()


def test_the_thesis_skin_rule_alone_would_mark_the_empty_desk(tum_desk):
    frac = skin_mask(tum_desk.rgb[tum_desk.valid_mask()]).mean()
    assert frac == pytest.approx(0.246, abs=0.01)  # the data README's 24.6 %


@pytest.mark.parametrize("stride", [1, 2])
@pytest.mark.parametrize("colour", [True, False])
def test_the_empty_tum_desk_reports_no_human(tum_desk, colour, stride):
    cloud = tum_desk if colour else tum_desk.without_colour()
    res = perceive_frame(cloud, load_config("tum_desk").replace(pixel_stride=stride))
    m = res.model
    assert m.seeding is Seeding.NONE and not m.planes and not m.is_person.any()
    # Without a background model the desk objects (bottles, globe, shelf) are obstacles.
    assert m.n_spheres > 0 and (m.person == UNKNOWN_OBJECT).all()
    d = res.debug
    # The partition + desk cluster is over-size and gets split; every part's plane is a
    # piece of a plane wider than a torso (0.85–1.3 m) or it holds no plane at all.
    assert d.split
    if colour:
        # Skin blobs exist and some pass the blob tests; the clusters fail the person tests.
        assert any(b.accepted for b in d.blobs)
        assert any("extent" in b.reason for b in d.blobs)
        assert any("flat" in b.reason for b in d.blobs)


@pytest.mark.parametrize("stride", [1, 2])
def test_no_mlesac_seed_makes_a_person_of_the_tum_desk(tum_desk, stride):
    # Stride 2 before the wall-width refit: a person in 3 of 40 seeds (a partition part's plane
    # tilted off the wall measured 0.68 m wide instead of 0.92 m).
    cfg = load_config("tum_desk").replace(pixel_stride=stride)
    for cloud in (tum_desk, tum_desk.without_colour()):
        people = [s for s in range(40) if perceive_frame(cloud, cfg, seed=s).model.is_person.any()]
        assert people == []


def test_without_the_person_size_cap_the_desk_partition_becomes_a_person(tum_desk):
    cfg = load_config("tum_desk").replace(max_person_voxels=100_000)
    res = perceive_frame(tum_desk, cfg)
    assert res.model.seeding is Seeding.SKIN  # why the cap exists


def test_unorganized_input_gives_the_same_people(five_people):
    from hrc_perception.cloud import Cloud

    cfg = load_config("five_people")
    org = perceive_frame(five_people, cfg).model  # stride 2 on the grid
    strided = Cloud(five_people.xyz[::2, ::2], five_people.rgb[::2, ::2])
    # The same points, no grid (stride 1: the points are strided already).
    flat = perceive_frame(strided.unorganized(), cfg.replace(pixel_stride=1)).model
    assert len(org.planes) == len(flat.planes) == 5
    assert org.n_spheres == flat.n_spheres
    assert np.allclose(np.sort(org.radii), np.sort(flat.radii))
    # The full unorganized cloud (every 4th of its points at stride 2): the same five people.
    full = perceive_frame(five_people.unorganized(), cfg)
    assert len(full.model.planes) == 5 and int(full.debug.person.max()) == 4


@pytest.mark.parametrize("stride", [1, 2, 3])
def test_with_a_background_model_learned_from_it_the_tum_desk_has_no_sphere(tum_desk, stride):
    cfg = load_config("tum_desk").replace(pixel_stride=stride)
    bg = learn_background([tum_desk], cfg)
    for cloud in (tum_desk, tum_desk.without_colour()):
        res = perceive_frame(cloud, cfg, background=bg)
        assert res.model.n_spheres == 0 and not res.model.planes
        assert res.debug.background_points > 10_000
