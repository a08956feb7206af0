"""GoalRecovery: far behind the running task after a dodge and clear of every sphere, the arm
gets a fresh line to the goal (``lag_m``); not while a sphere is still on its way."""

from __future__ import annotations

import numpy as np
import pytest
from hrc_avoidance.controllers import make_controller
from hrc_avoidance.errors import InvalidParameter
from hrc_avoidance.interface import ArmState
from hrc_avoidance.recovery import RecoveryParams
from hrc_kinematics.obstacles import HumanModel
from hrc_kinematics.trajectory import LinePoseReference

from hrc_kinematics import load_robot

Q0 = np.array([0.3, 0.4, -1.2, 0.3, 0.9, 0.2])


@pytest.fixture(scope="module")
def elfin():
    return load_robot("elfin5")


def _lagging_task(elfin):
    """A task whose reference starts 0.3 m from the arm: the arm lags it from the first step."""
    start = elfin.fk(Q0 + np.array([0.45, 0.0, 0.0, 0.0, 0.0, 0.0]))
    goal = elfin.fk(Q0 + np.array([0.1, 0.1, 0.1, 0.0, 0.0, 0.0]))
    assert np.linalg.norm(start[:3, 3] - elfin.fk(Q0)[:3, 3]) > 0.25
    return LinePoseReference(start, goal, 3.0)


def _run(ctrl, ref, human, steps=6):
    ctrl.reset(ArmState(Q0, np.zeros(6), 0.0))
    for i in range(steps):
        cmd = ctrl.step(ArmState(Q0, np.zeros(6), i / 30), human, ref)
    return cmd


def test_a_lagging_arm_clear_of_spheres_gets_a_line_to_the_goal(elfin):
    ref = _lagging_task(elfin)
    ctrl = make_controller("clikfr", elfin, {"recovery": {"lag_m": 0.15}})
    _run(ctrl, ref, HumanModel())
    assert ctrl.plans == 1  # once: the arm follows the plan, no lag to it
    plan = ctrl._plan
    assert isinstance(plan, LinePoseReference) and 0.0 <= plan.t_start < 0.1
    np.testing.assert_allclose(plan.goal, ref.goal)
    assert plan.duration < ref.duration  # the goal is nearer than the task's start
    off = make_controller("clikfr", elfin, {"recovery": {"lag_m": 0.0}})  # only after the end
    _run(off, ref, HumanModel())
    assert off.plans == 0


def test_clikfr_recovers_during_the_task_by_default_and_a_scenario_overrides_it(elfin):
    rp = make_controller("clikfr", elfin, {}).recovery_params
    assert (rp.lag_m, rp.max_speed_m_s) == (0.15, 1.0)
    rp = make_controller("clikfr", elfin, {"recovery": {"lag_m": 0.0}}).recovery_params
    assert (rp.lag_m, rp.max_speed_m_s) == (0.0, 1.0)
    assert not hasattr(make_controller("clikfr", elfin, {"recovery": False}), "recovery_params")
    assert RecoveryParams().lag_m == 0.0  # the NMPC's (and any other controller's) default


def test_no_plan_while_a_sphere_is_still_on_its_way(elfin):
    ref = _lagging_task(elfin)
    tool = elfin.fk(Q0)[:3, 3]
    # 1.0 m away now, at the tool in 1 s: outside clear_m now and 0.5 s ahead, not 1.5 s
    c0 = tool + np.array([-1.0, 0.0, 0.0])  # from the side away from the arm
    human = HumanModel(centers=c0[None], radii=np.array([0.05]),
                       velocities=np.array([[1.0, 0.0, 0.0]]), stamp=0.0)  # fmt: skip
    waits = make_controller("clikfr", elfin, {"recovery": {"lag_m": 0.15}})
    _run(waits, ref, human, steps=3)
    assert waits.plans == 0
    short = make_controller("clikfr", elfin, {"recovery": {"lag_m": 0.15, "lag_lookahead_s": 0.4}})
    _run(short, ref, human, steps=3)
    assert short.plans == 1


def test_lag_params_are_validated():
    assert RecoveryParams.from_mapping({"lag_m": 0.2}).lag_m == 0.2
    for bad in ({"lag_m": -0.1}, {"lag_lookahead_s": float("nan")}):
        with pytest.raises(InvalidParameter):
            RecoveryParams.from_mapping(bad)


def test_no_plan_whose_own_path_runs_into_a_sphere_or_that_arrives_later(elfin):
    start = elfin.fk(Q0 + np.array([-0.45, 0.0, 0.0, 0.0, 0.0, 0.0]))
    goal = elfin.fk(Q0 + np.array([0.6, 0.0, 0.0, 0.0, 0.0, 0.0]))
    ref = LinePoseReference(start, goal, 3.0)
    free = make_controller("clikfr", elfin, {"recovery": {"lag_m": 0.15}})
    _run(free, ref, HumanModel(), steps=2)
    assert free.plans == 1
    # a still sphere at the goal: clear of the arm now and 1.5 s on, not of the plan's end
    parked = HumanModel(centers=goal[:3, 3][None], radii=np.array([0.05]),
                        velocities=np.zeros((1, 3)), stamp=0.0)  # fmt: skip
    st = elfin.state(Q0)
    seg = st.capsule_segments
    from hrc_kinematics.geometry import capsule_sphere

    now = capsule_sphere(seg[:, 0], seg[:, 1], st.capsule_radii, goal[:3, 3][None], [0.05])
    assert float(np.min(now.distance)) > 0.12
    blocked = make_controller("clikfr", elfin, {"recovery": {"lag_m": 0.15}})
    _run(blocked, ref, parked, steps=2)
    assert blocked.plans == 0
    # the task ends in 0.2 s and tracking "returns" at 10 m/s: a plan cannot arrive sooner
    short = LinePoseReference(start, goal, 0.2)
    late = make_controller("clikfr", elfin, {"recovery": {"lag_m": 0.15, "return_speed_m_s": 10}})
    _run(late, short, HumanModel(), steps=2)
    assert late.plans == 0
