"""Perception in the loop (hrc_sim.perceived): a crossing seen by the synthetic D415, scored
against the true body. A handful of short runs only (the sweep is hrc bench crossings
--perception)."""

from pathlib import Path

import numpy as np
import pytest
from hrc_avoidance.shield import Shield, ShieldParams
from hrc_kinematics.limits import JointLimits
from hrc_kinematics.obstacles import HumanModel
from hrc_kinematics.separation import separation
from hrc_sim.perceived import (
    CameraFamily,
    CellCameras,
    EmbodiedPerson,
    Timing,
    delayed_truth,
    graph_config,
    run_perceived,
)
from hrc_sim.runner import between_samples_min_distance, run_scenario
from hrc_sim.scenarios import load_scenario

from hrc_kinematics import load_robot

CROSSING = Path(__file__).parents[1] / "data/crossings/crossing_s0_000.yaml"


@pytest.fixture(scope="module")
def scn():
    return load_scenario(CROSSING)


@pytest.fixture(scope="module")
def robot():
    return load_robot("elfin5")


@pytest.fixture(scope="module")
def perceived(scn, robot):
    # 1.1 s covers the hand's approach (t_hit 1.0 s); 160x120 noise-free keeps it quick.
    return run_perceived(scn, "clikfr", seed=3, robot=robot, max_time_s=1.1, decimation=4,
                         noise=False)  # fmt: skip


def test_body_parts_are_the_scenario_spheres(scn, robot):
    person = EmbodiedPerson(scn)
    q = np.zeros(6)
    st = robot.state(q)
    for t in (0.0, 0.5, 1.0):
        exact = separation(st, scn.obstacles_at(t)).distance
        # The standing body is 2 m away: the closest part is a sphere (planes are exact too).
        assert person.distance(st, t) == pytest.approx(exact, abs=1e-4)
    names = [c.name for c in person.truth(0.5)]
    assert "torso_0" in names and any(n.startswith("hand_") for n in names)
    v = {c.name: c.velocity_a for c in person.truth(0.5)}
    moving = [n for n in v if n.startswith(("hand_", "forearm_", "head_"))]
    np.testing.assert_allclose(v[moving[0]], scn.obstacles_at(0.5).velocities[0])


def test_camera_family_varies_and_config_takes_its_extrinsic():
    fam = CameraFamily()
    poses = [fam.sample(np.random.default_rng(i)) for i in range(4)]
    assert len({tuple(np.round(p[:3, 3], 3)) for p in poses}) == 4
    for p in poses:
        R = p[:3, :3]
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-9)
        # Optical axis (z) points at the workspace, down from above the table.
        assert R[2, 2] < 0 and p[2, 3] > 0.5
    cfg = graph_config(poses[0])
    np.testing.assert_allclose(cfg.extrinsic, poses[0])
    assert cfg.base_frame == "elfin_base_link"


def test_perceived_run_sees_the_hand_and_scores_the_true_body(perceived, scn, robot):
    res = perceived.result
    assert perceived.frames == res.metrics.steps
    assert perceived.failed == 0
    # Scored against the body, not against what perception saw.
    person = EmbodiedPerson(scn)
    for i in (0, len(res.t) // 2, len(res.t) - 1):
        assert res.distance[i] == pytest.approx(person.distance(robot.state(res.q[i]), res.t[i]))
    # Between samples uses the same truth.
    assert between_samples_min_distance(res) <= float(res.distance.min()) + 1e-12
    # The hand came into view: some model had spheres, stamped at capture (age = lag).
    seen = [m for m in perceived.models if m.n_spheres]
    assert seen, "perception never saw the crossing hand"
    k = next(i for i, m in enumerate(perceived.models) if m.n_spheres)
    assert perceived.models[k].stamp == pytest.approx(k * scn.period_s - Timing().lag_s)
    # The budget adds up: seen − true = velocity + surface.
    b = perceived.budget
    assert b["seen"] - b["true"] == pytest.approx(b["velocity"] + b["surface"], abs=1e-9)


def test_deterministic_for_a_seed(perceived, scn, robot):
    again = run_perceived(scn, "clikfr", seed=3, robot=robot, max_time_s=1.1, decimation=4,
                          noise=False)  # fmt: skip
    np.testing.assert_array_equal(again.result.q, perceived.result.q)
    other = run_perceived(scn, "clikfr", seed=4, robot=robot, max_time_s=0.2, decimation=4,
                          noise=False)  # fmt: skip
    assert other.frames == 6


def test_truth_hook_scores_contacts_while_moving(scn, robot):
    far = run_scenario(scn, "none", robot=robot, max_time_s=0.5, truth=lambda st, t: 1.0)
    assert np.all(far.distance == 1.0) and far.metrics.contact_while_moving == 0
    inside = run_scenario(scn, "none", robot=robot, max_time_s=0.5, truth=lambda st, t: -0.01)
    assert inside.metrics.contact_while_moving > 0  # the arm moves from its first period
    assert between_samples_min_distance(inside) == -0.01


def test_delayed_truth_is_the_scenario_at_capture(scn):
    obs = delayed_truth(scn, 0.03, scn.period_s)(scn.obstacles_at(0.0), 10)
    ref = scn.obstacles_at(10 * scn.period_s - 0.03)
    np.testing.assert_allclose(obs.centers, ref.centers)
    assert obs.stamp == pytest.approx(ref.stamp)


def test_shield_treats_new_tracks_as_worst_case(robot):
    lim = JointLimits.from_robot(robot)
    q = np.array([0.0, -0.3, 1.3, 0.0, 1.5, 0.0])
    tool = robot.fk(q)[:3, 3]
    # A still sphere 0.21 m from the arm: safe if its zero velocity is trusted, not if it is
    # a new track (worst case 2 m/s over the braking time).
    model = HumanModel(centers=(tool + np.array([0.30, 0.0, 0.0]))[None], radii=[0.05], stamp=1.0,
                       ids=[7])  # fmt: skip
    v = np.zeros(6)
    plain = Shield(robot, lim, 1 / 30, 2, ShieldParams(mode="tracked"))
    young = Shield(robot, lim, 1 / 30, 2, ShieldParams(mode="tracked", new_track_s=0.2))
    assert plain.check(1.0, [q] * plain.sent_needed, q, v, model).verified
    assert not young.check(1.0, [q] * young.sent_needed, q, v, model).verified
    # The same track 0.3 s later is no longer new.
    old = HumanModel(centers=model.centers, radii=[0.05], stamp=1.3, ids=[7])
    assert young.check(1.3, [q] * young.sent_needed, q, v, old).verified


def test_cell_cameras_see_the_approach_from_every_side():
    """Where a crossing comes from (0.3–1.4 m around the arm, above the table): the cell's
    fused views cover most of it, the one behind-beside mount a third at best."""
    rng = np.random.default_rng(0)
    p = rng.uniform([-1.5, -1.5, 0.05], [1.5, 1.5, 1.2], (20000, 3))
    r = np.linalg.norm(p - [0.0, 0.0, 0.3], axis=1)
    p = p[(r > 0.3) & (r < 1.4)]
    cell = CellCameras()
    for s in range(4):
        g = np.random.default_rng(s)
        poses = cell.sample(g)
        assert len(poses) == cell.count
        for T in poses:  # each looks at the arm's working volume from beyond its reach (~1 m)
            to_target = np.asarray(cell.target) - T[:3, 3]
            assert T[:3, 2] @ to_target / np.linalg.norm(to_target) > 0.99
            assert np.hypot(*T[:2, 3]) >= 1.8
        seen = np.zeros(len(p), bool)
        for T in poses:
            seen |= _in_view(T, p, cell.max_range_m)
        single = _in_view(CameraFamily().sample(g), p, 6.0)
        assert seen.mean() >= 0.75 and seen.mean() >= 2.4 * single.mean()
    with pytest.raises(ValueError):
        CellCameras(count=0)


def _in_view(T, points, max_range):
    from hrc_sim.camera.intrinsics import CameraIntrinsics

    K = CameraIntrinsics.d415_640x480()
    Ti = np.linalg.inv(T)
    pc = points @ Ti[:3, :3].T + Ti[:3, 3]
    z = pc[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u, v = K.fx * pc[:, 0] / z + K.cx, K.fy * pc[:, 1] / z + K.cy
    return ((z > K.min_range_m) & (np.linalg.norm(pc, axis=1) < max_range) & (u >= 0)
            & (u < K.width) & (v >= 0) & (v < K.height))  # fmt: skip


def test_empty_cell_has_no_phantom_spheres_after_its_background():
    """D415 noise and the flying pixels on the table's edges are static scene once the
    cell's start-up background is learned (3–6 phantom spheres per frame without it)."""
    import dataclasses

    from hrc_perception.cloud import Cloud
    from hrc_perception.pipeline import Perception
    from hrc_sim.camera.render import SyntheticD415
    from hrc_sim.camera.scene import Scene
    from hrc_sim.perceived import _empty_cell_background

    cell = CellCameras()
    i = SyntheticD415().intrinsics
    k = cell.decimation
    small = dataclasses.replace(i, width=i.width // k, height=i.height // k, fx=i.fx / k,
                                fy=i.fy / k, cx=i.cx / k, cy=i.cy / k,
                                max_range_m=cell.max_range_m)  # fmt: skip
    rng = np.random.default_rng(1)
    cams = tuple(SyntheticD415(intrinsics=small, T_base_camera=T, seed=int(rng.integers(2**31)))
                 for T in cell.sample(rng))  # fmt: skip
    cfg = dataclasses.replace(graph_config(np.eye(4)), workspace_min=np.array(cell.workspace_min),
                              workspace_max=np.array(cell.workspace_max),
                              background_min_fraction=cell.background_min_fraction)  # fmt: skip
    per = Perception(cfg, _empty_cell_background(cams, cfg, cell.background_frames))
    for k in range(4):
        pts = [c.render(Scene(walls=False), t=k / 30).points_base() for c in cams]
        xyz = np.concatenate([a for a, _ in pts]).astype(np.float32)
        model = per.process(Cloud(xyz, np.concatenate([b for _, b in pts]), stamp=k / 30))
        assert model.n_spheres == 0, np.round(model.centers, 2)


def test_cell_run_sees_the_crossing_part(scn, robot):
    run = run_perceived(scn, "clikfr", seed=3, robot=robot, max_time_s=1.1, noise=False,
                        camera_family=CellCameras())  # fmt: skip
    assert run.frames == run.result.metrics.steps and run.failed == 0
    truth = [scn.obstacles_at(m.stamp) for m in run.models]
    # Every model with the part in the workspace has a sphere within its radius + 5 cm of it;
    # none has a sphere elsewhere (no phantom, no standing body: it is outside the crop).
    cell = CellCameras()
    hits = 0
    for m, o in zip(run.models, truth, strict=True):
        inside = np.all((o.centers >= cell.workspace_min) & (o.centers <= cell.workspace_max), 1)
        if m.n_spheres:
            d = np.linalg.norm(m.centers[:, None] - o.centers[None], axis=-1) - o.radii
            assert np.all(d.min(axis=1) < 0.1)
            hits += int(inside.any())
    assert hits >= 0.8 * sum(
        bool(
            np.all((o.centers >= cell.workspace_min) & (o.centers <= cell.workspace_max), 1).any()
        )
        for o in truth
    )
