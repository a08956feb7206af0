"""hrc_sim.standing: a standing person seen by the synthetic D415 reads as standing still."""

import pytest
from hrc_sim.standing import StandingCase, standing_person_cases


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
