"""The background model: learn, save, load, refuse a wrong one; people and moved objects found."""

import numpy as np
import pytest
from hrc_perception.background import load_background
from hrc_perception.cloud import Cloud
from hrc_perception.errors import InvalidBackground, InvalidCloud
from hrc_perception.pipeline import Perception, learn_background, perceive_frame
from perception_helpers import cell_config, point_capsule_distance

camera_mod = pytest.importorskip("hrc_sim.camera")
scenes = pytest.importorskip("hrc_sim.camera.obstacle_scenes")


def _cloud(fr):
    return Cloud(fr.xyz, fr.rgb, stamp=fr.stamp)


@pytest.fixture(scope="module")
def cell():
    cam = camera_mod.SyntheticD415(seed=3)
    empty = camera_mod.Scene(objects=camera_mod.default_objects(distractor=True), person=None)
    return cam, empty, cell_config(cam)


def test_save_and_load_give_the_same_model_and_a_wrong_one_is_refused(cell, tmp_path):
    cam, empty, cfg = cell
    bg = learn_background([_cloud(cam.render(empty, t=0.1 * k)) for k in range(4)], cfg)
    assert bg.frames == 4 and bg.ids.size > 500
    path = tmp_path / "bg.npz"
    bg.save(path)
    back = load_background(path, cfg)
    assert np.array_equal(back.ids, bg.ids) and back.frames == 4 and back.matches(cfg)
    assert np.allclose(back.extrinsic, cfg.extrinsic)
    # Another workspace or a moved camera: refused with the reason, by the loader and the core.
    with pytest.raises(InvalidBackground, match="workspace"):
        load_background(path, cfg.replace(workspace_max=cfg.workspace_max + 0.1))
    moved = cfg.extrinsic.copy()
    moved[0, 3] += 0.05
    with pytest.raises(InvalidBackground, match="extrinsic"):
        load_background(path, cfg.replace(extrinsic=moved))
    with pytest.raises(InvalidCloud, match="extrinsic"):
        perceive_frame(
            _cloud(cam.render(empty, t=0.0)), cfg.replace(extrinsic=moved), background=bg
        )
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(InvalidBackground):
        load_background(tmp_path / "junk.npz")
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    with pytest.raises(InvalidBackground, match="not a background"):
        load_background(tmp_path / "other.npz")
    with pytest.raises(InvalidBackground, match="cannot read"):
        load_background(tmp_path / "missing.npz")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_model_is_robust_to_d415_noise_and_holes(seed):
    """Learned from 5 empty frames, later empty frames (new noise, new holes) give no sphere."""
    cam = camera_mod.SyntheticD415(seed=seed)
    empty = camera_mod.Scene(objects=camera_mod.default_objects(distractor=True), person=None)
    cfg = cell_config(cam)
    bg = learn_background([_cloud(cam.render(empty, t=0.1 * k)) for k in range(5)], cfg)
    for t in (1.0, 2.0, 3.0):
        for cloud in (
            _cloud(cam.render(empty, t=t)),
            _cloud(cam.render(empty, t=t)).unorganized(),
        ):
            m = perceive_frame(cloud, cfg, background=bg).model
            assert m.n_spheres == 0 and not m.planes, (seed, t)


def test_something_seen_in_one_learning_frame_only_is_not_background(cell):
    """A voxel must be occupied in >= background_min_fraction (0.3) of the frames (noise,
    flying pixels, someone passing by while learning are not the static scene)."""
    cam, empty, cfg = cell
    cube = camera_mod.Box.from_bounds(
        "cube", [0.25, -0.2, 0.0], [0.35, -0.1, 0.1], camera_mod.colours.WHITE
    )
    once = camera_mod.Scene(objects=(*empty.objects, cube), person=None)
    frames = [cam.render(once if k == 2 else empty, t=0.1 * k) for k in range(5)]
    bg = learn_background([_cloud(f) for f in frames], cfg)
    m = perceive_frame(_cloud(cam.render(once, t=1.0)), cfg, background=bg).model
    assert m.n_spheres >= 1 and np.all(np.abs(m.centers[:, :2] - [0.3, -0.15]) < 0.15)
    everything = learn_background(
        [_cloud(f) for f in frames], cfg.replace(background_min_fraction=0.1)
    )
    assert perceive_frame(_cloud(cam.render(once, t=1.0)), cfg.replace(background_min_fraction=0.1),
                          background=everything).model.n_spheres == 0  # fmt: skip


def test_a_person_entering_after_learning_is_found_and_nothing_else(cell):
    cam, empty, cfg = cell
    perc = Perception(cfg, learn_background_frames=5)
    for k in range(5):
        perc.process(_cloud(cam.render(empty, t=k / 30)))
        assert (perc.learning == 0) == (k == 4)
    assert perc.background is not None and perc.background.frames == 5
    scene = camera_mod.Scene(
        objects=empty.objects, person=camera_mod.reaching_person(start_s=0.3, speed_m_s=0.5)
    )
    for k in range(5, 40, 5):
        fr = cam.render(scene, t=k / 30)
        m = perc.process(_cloud(fr))
        assert m.is_person.sum() >= 5 and len(m.planes) == 1
        d = np.min(
            [point_capsule_distance(m.centers, c.a, c.b, c.radius) for c in fr.truth], axis=0
        )
        assert d.max() <= 0.02  # every sphere is on the person: none on the table objects


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_a_moved_chair_is_found_as_an_unknown_object(seed):
    case = scenes.obstacle_case("moved_chair", seed)
    cam = camera_mod.SyntheticD415(seed=seed)
    lo, hi = case.workspace
    cfg = cell_config(cam).replace(workspace_min=np.array(lo), workspace_max=np.array(hi))
    bg = learn_background([_cloud(cam.render(case.empty, t=0.1 * k)) for k in range(5)], cfg)
    fr = cam.render(case.scene, t=1.0)
    m = perceive_frame(_cloud(fr), cfg, background=bg).model
    T = fr.T_base_camera
    P = fr.xyz[fr.label_mask("chair/") & fr.valid].astype(float) @ T[:3, :3].T + T[:3, 3]
    P = P[np.all((P >= lo) & (P <= hi), axis=1)]
    assert P.shape[0] > 300
    inside = (np.linalg.norm(P[:, None] - m.centers[None], axis=2) <= m.radii).any(axis=1)
    assert inside.mean() >= 0.95 and not m.is_person.any()
    # Where the chair stood is empty now: every sphere touches the chair at its new place.
    d = np.linalg.norm(m.centers[:, None] - P[None], axis=2).min(axis=1)
    assert (d <= m.radii).all()
    # Without a background model the table top is a support plane, not an obstacle.
    res = perceive_frame(_cloud(fr), cfg)
    assert res.debug.support.sum() > 500
