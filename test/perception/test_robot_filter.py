"""Robot self-filter: the Elfin's link capsules, rendered by the synthetic D415, get no sphere."""

import numpy as np
import pytest
from hrc_kinematics.obstacles import Seeding
from hrc_perception.cloud import Cloud
from hrc_perception.errors import InvalidRobotBody
from hrc_perception.pipeline import Perception, perceive_frame
from hrc_perception.robot_filter import RobotBody, points_off_robot
from perception_helpers import cell_config, point_capsule_distance

camera_mod = pytest.importorskip("hrc_sim.camera")
# Elfin 5 pose whose tool tip (0.29, -0.03, 0.21) touches the reaching right hand at t = 2 s
# (hand tip (0.34, -0.04, 0.18)); found by a random search over q, fixed here.
Q_AT_HAND = np.array([-0.095, 1.326, 2.959, 0.0, 0.239, 0.0])


@pytest.fixture(scope="module")
def scene_with_robot():
    from hrc_kinematics.robot import load_robot

    state = load_robot("elfin5").state(Q_AT_HAND)
    base = camera_mod.default_scene()
    caps = tuple(
        (a, b, float(r))
        for (a, b), r in zip(state.capsule_segments, state.capsule_radii, strict=True)
    )
    scene = camera_mod.Scene(
        table_height_m=base.table_height_m, objects=base.objects, person=base.person,
        robot_capsules=caps,
    )  # fmt: skip
    cam = camera_mod.SyntheticD415(seed=0)
    return cam, cam.render(scene, t=2.0), state


def _distance_to(centers, capsules):
    return np.min([point_capsule_distance(centers, a, b, r) for a, b, r in capsules], axis=0)


@pytest.mark.parametrize("colour", [True, False])
def test_no_sphere_is_put_on_the_robot_with_the_self_filter(scene_with_robot, colour):
    cam, fr, state = scene_with_robot
    assert any(n.startswith("robot/") for n in fr.label_names)  # the camera sees the links
    cloud = Cloud(fr.xyz, fr.rgb, stamp=fr.stamp)
    cloud = cloud if colour else cloud.without_colour()
    robot = [
        (a, b, r) for (a, b), r in zip(state.capsule_segments, state.capsule_radii, strict=True)
    ]
    person = [(c.a, c.b, c.radius) for c in fr.truth]
    cfg = cell_config(cam)
    # Without the filter the links touching the hand join the person's cluster: spheres on them.
    bare = perceive_frame(cloud, cfg).model
    assert (_distance_to(bare.centers, robot) < _distance_to(bare.centers, person)).sum() >= 3
    res = perceive_frame(cloud, cfg, robot=RobotBody.from_state(state, margin_m=0.03))
    m = res.model
    assert m.seeding is (Seeding.SKIN if colour else Seeding.GEOMETRY)
    assert res.debug.robot_points > 500
    c = m.centers[m.is_person]
    to_person = _distance_to(c, person)
    assert to_person.max() <= 0.02  # every person sphere's centre is on the person
    assert (_distance_to(c, robot) > to_person).all()
    # The table objects are unknown obstacles; none of them is a piece of the robot.
    assert (_distance_to(m.centers[~m.is_person], robot) > 0.03).all()
    # The hand is still covered (the filter removes the robot, not the hand touching it).
    hand = next(c for c in fr.truth if c.name == "right_hand")
    assert np.min(np.linalg.norm(m.centers - hand.b, axis=1) - m.radii) < 0


def test_perception_uses_the_latest_robot_state_and_the_old_keywords_still_work(
    scene_with_robot,
):
    cam, fr, state = scene_with_robot
    cloud = Cloud(fr.xyz, fr.rgb, stamp=fr.stamp)
    perc = Perception(cell_config(cam, robot_margin_m=0.03))
    body = perc.set_robot_state(state, stamp=fr.stamp)
    a = perc.process(cloud)
    assert perc.last.debug.robot_points > 500
    b = perceive_frame(
        cloud, cell_config(cam), robot_segments=state.capsule_segments,
        robot_radii=state.capsule_radii, seed=0,
    ).model  # fmt: skip
    assert np.allclose(np.sort(a.radii), np.sort(b.radii)) and body.n == len(state.capsule_radii)
    perc.set_robot(None)
    perc.process(cloud)
    assert perc.last.debug.robot_points == 0


def test_self_filter_removes_points_within_radius_plus_margin_only():
    body = RobotBody.from_arrays([[[0, 0, 0], [1, 0, 0]]], [0.05], margin_m=0.03)
    p = np.array([[0.5, 0.079, 0], [0.5, 0.081, 0], [-0.079, 0, 0], [1.2, 0, 0], [0.5, 0, 0]])
    assert points_off_robot(p, body).tolist() == [False, True, False, True, False]
    with pytest.raises(InvalidRobotBody, match="do not match"):
        RobotBody(np.zeros((2, 2, 3)), np.zeros(3))
    with pytest.raises(InvalidRobotBody, match="margin"):
        RobotBody(np.zeros((1, 2, 3)), np.zeros(1), margin_m=-0.01)
    with pytest.raises(InvalidRobotBody, match="finite"):
        RobotBody(np.full((1, 2, 3), np.nan), np.zeros(1))
