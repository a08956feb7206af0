"""Obstacles first: every foreground object is avoided, person or not (hrc_sim.camera scenes).

Each family (hrc_sim.camera.obstacle_scenes) is drawn with several seeds (positions, sizes,
poses) and seen by the synthetic D415 with and without colour. What must hold: >= 95 % of the
obstacle's visible surface points lie inside a sphere or >= sphere_margin_m behind a published
plane; with a background model learned from the empty scene, no sphere lies on the static scene.
"""

import numpy as np
import pytest
from hrc_perception.cloud import Cloud
from hrc_perception.config import PerceptionConfig
from hrc_perception.pipeline import learn_background, perceive_frame

camera_mod = pytest.importorskip("hrc_sim.camera")
scenes = pytest.importorskip("hrc_sim.camera.obstacle_scenes")
SEEDS = (0, 1, 2)


def _config(case, camera, **kw):
    lo, hi = case.workspace
    return PerceptionConfig(
        extrinsic=camera.T_base_camera, workspace_min=lo, workspace_max=hi, **kw
    )


def _cloud(fr, colour=True):
    c = Cloud(fr.xyz, fr.rgb, stamp=fr.stamp)
    return c if colour else c.without_colour()


def _obstacle_points(fr, case, cfg):
    """The obstacle's visible surface points in the workspace (base frame)."""
    mask = np.zeros(fr.labels.shape, dtype=bool)
    for prefix in case.obstacle:
        mask |= fr.label_mask(prefix)
    mask &= fr.valid
    T = fr.T_base_camera
    p = fr.xyz[mask].astype(float) @ T[:3, :3].T + T[:3, 3]
    inside = np.all((p >= cfg.workspace_min) & (p <= cfg.workspace_max), axis=1)
    return p[inside]


def _covered(P, m, margin):
    if m.n_spheres:
        d = np.linalg.norm(P[:, None] - m.centers[None], axis=2)
        ok = (d <= m.radii).any(axis=1)
    else:
        ok = np.zeros(P.shape[0], dtype=bool)
    for pl in m.planes:
        ok |= pl.signed_distance(P) <= -margin
    return ok


def _case_frames(kind, seed):
    case = scenes.obstacle_case(kind, seed)
    cam = camera_mod.SyntheticD415(seed=seed)
    return case, cam, cam.render(case.scene, t=0.5)


@pytest.mark.parametrize("colour", [True, False])
@pytest.mark.parametrize("kind", scenes.KINDS)
def test_every_obstacle_is_covered_person_or_not(kind, colour):
    for seed in SEEDS:
        case, cam, fr = _case_frames(kind, seed)
        cfg = _config(case, cam)
        P = _obstacle_points(fr, case, cfg)
        assert P.shape[0] > 300, (kind, seed)  # the obstacle is in view
        m = perceive_frame(_cloud(fr, colour), cfg).model
        frac = _covered(P, m, cfg.sphere_margin_m).mean()
        assert frac >= 0.95, (kind, seed, colour, frac)


def test_a_head_with_no_torso_in_view_is_an_unknown_object_the_old_rule_missed():
    no_torso = 0
    for seed in range(6):
        case, cam, fr = _case_frames("leaning_head", seed)
        cfg = _config(case, cam)
        P = _obstacle_points(fr, case, cfg)
        m = perceive_frame(_cloud(fr, False), cfg).model
        assert _covered(P, m, cfg.sphere_margin_m).mean() >= 0.95
        if m.planes:  # geometry seeding found a torso-like plane on the rounded shoulders
            continue
        no_torso += 1
        assert not m.is_person.any() and m.n_spheres > 0
        # The thesis's behaviour (people only, a torso required): nothing covers the head.
        old = perceive_frame(_cloud(fr, False), cfg.replace(obstacles=False)).model
        assert old.n_spheres == 0 and _covered(P, old, cfg.sphere_margin_m).mean() < 0.1
    assert no_torso >= 3, no_torso


@pytest.mark.parametrize("kind", scenes.KINDS)
def test_with_a_background_model_no_sphere_lies_on_the_static_scene(kind):
    for seed in SEEDS:
        case, cam, fr = _case_frames(kind, seed)
        cfg = _config(case, cam)
        empty = [_cloud(cam.render(case.empty, t=0.1 * k)) for k in range(5)]
        bg = learn_background(empty, cfg)
        m = perceive_frame(_cloud(fr), cfg, background=bg).model
        P = _obstacle_points(fr, case, cfg)
        assert _covered(P, m, cfg.sphere_margin_m).mean() >= 0.95, (kind, seed)
        # Every sphere touches the obstacle (centre within its radius of an obstacle point).
        d = np.linalg.norm(m.centers[:, None] - P[None], axis=2).min(axis=1)
        assert m.n_spheres > 0 and (d <= m.radii).all(), (kind, seed, d - m.radii)
