"""Every shipped model loads and its state agrees with fk/jacobian."""

import numpy as np
import pytest

from hrc_kinematics import load_robot, shipped_models


@pytest.mark.parametrize("name", ["elfin5", "elfin5_thesis", "planar3"])
def test_shipped_model_state_matches_fk_and_jacobian(name):
    robot = load_robot(name)
    assert name in shipped_models()
    q = robot.random_q(np.random.default_rng(0))
    st = robot.state(q)
    assert st.frames.shape == (robot.n + 2, 4, 4)
    np.testing.assert_allclose(st.tool, robot.fk(q))
    np.testing.assert_allclose(st.jacobian, robot.jacobian(q))
    assert st.capsule_segments.shape == (len(robot.capsules), 2, 3)
