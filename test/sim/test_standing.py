"""hrc_sim.standing: a standing person seen by the synthetic D415 reads as standing still."""

import pytest
from hrc_sim.standing import StandingCase, standing_person_case, standing_person_cases


def test_a_standing_person_case_is_scored_and_reads_still():
    (case,) = standing_person_cases(1, seed=11, frames=30)
    assert isinstance(case, StandingCase) and case.frames_without_plane == 0
    assert 0.78 <= case.position_xy[0] <= 0.95 and abs(case.position_xy[1]) <= 0.2
    # The goal, and the steady plane's few-millimetre steps (before: 39-93 mm).
    assert case.speed_p90 <= 0.05 and case.speed_p50 <= case.speed_p90
    assert case.plane_step_max_m <= 0.01


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="frames > settle"):
        standing_person_cases(1, frames=5, settle=10)


# The worst of 12 cases of seeds 13 and 7 with the old 30 mm plane tolerance (0.132 / 0.054 m/s):
# the sloping upper arms tilt the torso plane ~8°, the top of the torso front lies 30-40 mm in
# front of it and its few voxels got spheres that re-tiled every frame.
@pytest.mark.parametrize(
    ("position", "camera_seed"),
    [
        ((0.918381108272519, -0.0008530366669951273), 117),
        ((0.8182852222984006, -0.0799334860355098), 775),
    ],
)
def test_the_torso_front_above_a_tilted_plane_no_longer_reads_as_motion(position, camera_seed):
    case = standing_person_case(position, camera_seed)
    assert case.speed_p90 <= 0.05 and case.frames_without_plane == 0, case
    old = standing_person_case(position, camera_seed, config={"plane_tolerance_m": 0.03})
    assert old.speed_p90 > 0.05, old
