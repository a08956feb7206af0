"""The pipeline on real captures: five people in a corridor (Kinect) and a TUM desk with nobody."""

import numpy as np
import pytest
from hrc_kinematics.obstacles import Seeding
from hrc_perception.config import load_config
from hrc_perception.pipeline import perceive_frame
from hrc_perception.skin import skin_mask


def _inside(points, lo, hi):
    return np.all((points[:, None] >= lo[None]) & (points[:, None] <= hi[None]), axis=2)


@pytest.mark.parametrize("colour", [True, False])
def test_five_people_are_found_and_no_sphere_lands_off_a_person(five_people, person_boxes, colour):
    cloud = five_people if colour else five_people.without_colour()
    res = perceive_frame(cloud, load_config("five_people"))
    m, d = res.model, res.debug
    lo, hi = person_boxes
    assert m.seeding is (Seeding.SKIN if colour else Seeding.GEOMETRY)
    # Each found person's voxels sit in one hand-labelled box, a different box per person.
    found = []
    for i in range(len(m.planes)):
        vox = d.grid.centroids[d.person == i]
        in_box = _inside(vox, lo, hi).mean(axis=0)
        assert in_box.max() > 0.99
        found.append(int(np.argmax(in_box)))
    assert sorted(found) == [0, 1, 2, 3, 4]  # 5 of 5 people
    # Every plane's inliers lie on a person; every sphere's visible centre is inside a box.
    assert _inside(d.grid.centroids[d.plane_inlier], lo, hi).any(axis=1).all()
    assert _inside(d.visible_centers, lo, hi).any(axis=1).all()  # 0 spheres off people
    assert m.n_spheres >= 5 * 5
    # The people walk away from the camera (and the pretend robot): torso normals point back.
    assert all(p.normal[0] < -0.8 for p in m.planes)


def test_the_thesis_skin_rule_alone_would_mark_the_empty_desk(tum_desk):
    frac = skin_mask(tum_desk.rgb[tum_desk.valid_mask()]).mean()
    assert frac == pytest.approx(0.246, abs=0.01)  # the data README's 24.6 %


@pytest.mark.parametrize("colour", [True, False])
def test_the_empty_tum_desk_reports_no_human(tum_desk, colour):
    cloud = tum_desk if colour else tum_desk.without_colour()
    res = perceive_frame(cloud, load_config("tum_desk"))
    assert res.model.seeding is Seeding.NONE and res.model.is_empty
    d = res.debug
    if colour:
        # Skin blobs exist and some pass the blob tests; the clusters fail the person tests
        # (the partition + desk cluster is > max_person_voxels, objects have no torso plane).
        assert any(b.accepted for b in d.blobs)
        assert any("extent" in b.reason for b in d.blobs)
        assert any("flat" in b.reason for b in d.blobs)


def test_without_the_person_size_cap_the_desk_partition_becomes_a_person(tum_desk):
    cfg = load_config("tum_desk").replace(max_person_voxels=100_000)
    res = perceive_frame(tum_desk, cfg)
    assert res.model.seeding is Seeding.SKIN  # why the cap exists


def test_unorganized_input_gives_the_same_people(five_people):
    from hrc_perception.cloud import Cloud

    cfg = load_config("five_people")
    org = perceive_frame(five_people, cfg).model  # stride 2 on the grid
    strided = Cloud(five_people.xyz[::2, ::2], five_people.rgb[::2, ::2])
    flat = perceive_frame(strided.unorganized(), cfg).model  # the same points, no grid
    assert len(org.planes) == len(flat.planes) == 5
    assert org.n_spheres == flat.n_spheres
    assert np.allclose(np.sort(org.radii), np.sort(flat.radii))
