"""Speed-dependent separation pad (ISO/TS 15066 form) and the Smith-predictor correction."""

from __future__ import annotations

import numpy as np
import pytest
from hrc_avoidance.controllers import make_controller
from hrc_avoidance.errors import InvalidParameter
from hrc_avoidance.interface import ArmState
from hrc_avoidance.nmpc import InvalidNmpcParameter, NmpcController, NmpcParams
from hrc_avoidance.separation import SeparationPad
from hrc_avoidance.smith import MeasuredOffset
from hrc_kinematics.geometry import capsule_sphere
from hrc_kinematics.transforms import homogeneous, rpy_to_matrix
from hrc_sim.arm import ArmLimits, DelayedArm, ServoMismatch

from hrc_kinematics import HumanModel, LinePoseReference, load_robot

ELFIN = load_robot("elfin5")
T_S = 1.0 / 30.0
# VM NMPC with a budget no load can overrun: identical runs take identical solver paths (a loaded
# machine turned one solve of one run into a budget fallback, and the runs differed by 1e-3 rad).
_NMPC_EXACT = {"codegen": False, "time_budget_s": 60.0}


def _task() -> tuple[np.ndarray, LinePoseReference]:
    T0 = homogeneous(rpy_to_matrix([np.pi, 0, 0]), [-0.45, -0.2, 0.3])
    T1 = homogeneous(rpy_to_matrix([np.pi, 0, 0]), [0.1, -0.5, 0.3])
    return ELFIN.ik(T0).q, LinePoseReference(T0, T1, 2.0)


def test_the_pad_grows_linearly_with_arm_speed_obstacle_speed_and_prediction_time() -> None:
    pad = SeparationPad(margin_m=0.02, time_s=0.1, velocity_error=0.2)
    assert pad(0.0, 0.0, 0.3) == pytest.approx(0.02)  # at rest: the constant margin
    assert pad(1.0, 0.0, 0.3) == pytest.approx(0.02 + 0.1)  # t_u·‖v_arm‖
    assert pad(0.0, 2.0, 0.0) == pytest.approx(0.02 + 0.1 * 2.0)  # t_u·‖ĉ‖
    assert pad(0.0, 2.0, 0.3) == pytest.approx(0.02 + (0.1 + 0.2 * 0.3) * 2.0)
    grid = pad(np.linspace(0, 2, 5)[:, None], np.linspace(0, 3, 4)[None], 0.2)
    assert grid.shape == (5, 4) and np.all(np.diff(grid, axis=0) > 0)
    assert np.all(np.diff(grid, axis=1) > 0)
    assert SeparationPad(0.02).is_constant and not pad.is_constant
    with pytest.raises(InvalidParameter, match="time_s"):
        SeparationPad(time_s=-0.1)
    with pytest.raises(InvalidNmpcParameter, match="pad_velocity_error"):
        NmpcParams(pad_velocity_error=float("nan"))


def test_nmpc_sphere_pads_follow_the_critical_point_speed_of_the_plan() -> None:
    q0, ref = _task()
    ctrl = NmpcController(ELFIN, NmpcParams(delay_steps=2, codegen=False))
    st = ArmState(q0, np.zeros(6), 0.0)
    ctrl.reset(st)
    tool = ELFIN.fk(q0)[:3, 3]
    v = np.array([0.0, 1.5, 0.0])
    hm = HumanModel(
        centers=[tool + np.array([0.0, -0.4, 0.05])], radii=[0.05], velocities=[v], stamp=0.0
    )
    x_prev = ctrl._fixed_states(st, q0)
    rng = np.random.default_rng(1)
    plan = q0 + np.cumsum(rng.uniform(-0.02, 0.02, (ctrl.problem.N, 6)), axis=0)
    data = ctrl._data(st, x_prev, hm, ref, ctrl.problem.pack_w(plan))
    pads = data.sphere_pads
    assert pads is not None and pads.shape == (ctrl.problem.N, ctrl.chain.m, 8)
    prev = x_prev[1]
    for i, x in enumerate(plan):  # independent check: geometry's critical point, moved rigidly
        seg, seg0 = ELFIN.capsule_segments(x), ELFIN.capsule_segments(prev)
        c = data.centers[i, :1]
        cs = capsule_sphere(seg[:, 0], seg[:, 1], ELFIN.capsule_radii, c, np.array([0.05]))
        for j in range(ctrl.chain.m):
            ab = seg[j, 1] - seg[j, 0]
            t = np.clip((cs.point_on_axis[j, 0] - seg[j, 0]) @ ab / (ab @ ab), 0, 1)
            p_now = seg[j, 0] + t * ab
            p_before = seg0[j, 0] + t * (seg0[j, 1] - seg0[j, 0])
            speed = np.linalg.norm(p_now - p_before) / ctrl.problem.dts[i]  # step length
            t_i = (2 + ctrl.problem.offsets[i]) * T_S
            expected = 0.02 + 0.1 * speed + (0.1 + 0.2 * t_i) * 1.5
            if i >= ctrl.params.horizon and (c[0] - p_now) @ v > 0:
                expected = 0.02  # receding at a coarse knot: d_s only
            assert pads[i, j, 0] == pytest.approx(expected, rel=1e-9)
        prev = x
    at_rest = ctrl._data(
        st, x_prev, hm, ref, ctrl.problem.pack_w(np.tile(q0, (ctrl.problem.N, 1)))
    )
    t_i = (2 + ctrl.problem.offsets) * T_S  # 3 … 11 samples, then the coarse knots 14 … 23
    expected = np.tile((0.02 + (0.1 + 0.2 * t_i) * 1.5)[:, None], (1, ctrl.chain.m))
    seg = ELFIN.capsule_segments(q0)  # (t_u + ε·t_i)·‖ĉ‖ only, d_s where receding
    for i in range(ctrl.params.horizon, ctrl.problem.N):
        c = at_rest.centers[i, :1]
        cs = capsule_sphere(seg[:, 0], seg[:, 1], ELFIN.capsule_radii, c, np.array([0.05]))
        for j in range(ctrl.chain.m):
            if (c[0] - cs.point_on_axis[j, 0]) @ v > 0:
                expected[i, j] = 0.02
    assert (expected == 0.02).any() and (expected[ctrl.params.horizon :] > 0.02).any()
    np.testing.assert_allclose(at_rest.sphere_pads[:, :, 0], expected)


def test_the_measured_offset_predicts_an_arm_with_one_unknown_sample_of_delay() -> None:
    lim = ArmLimits(-3 * np.ones(2), 3 * np.ones(2), 10 * np.ones(2), 100 * np.ones(2))
    arm = DelayedArm(np.zeros(2), lim, period=T_S, delay=2, mismatch=ServoMismatch(1))
    obs = MeasuredOffset(2, 2, T_S)
    obs.reset(np.zeros(2))
    sent = [np.zeros(2)] * 3
    for k in range(30):
        d = obs.update(arm.state.q)
        if k >= 6:  # a ramp: last command + offset is where the arm is τ_d samples on
            actual_later = sent[-1] - np.array([0.01, -0.02])  # true delay 3 = one behind
            np.testing.assert_allclose(sent[-1] + d, actual_later, atol=1e-12)
        u = np.array([0.01, -0.02]) * (k + 1)
        sent.append(u)
        obs.record(u)
        arm.step(u)
    with pytest.raises(InvalidParameter, match="feedback_filter_s"):
        MeasuredOffset(2, 2, T_S, filter_s=-1.0)


@pytest.mark.parametrize("name", ["clikfr", "nmpc"])
def test_the_smith_correction_is_zero_for_an_exact_arm_and_commands_are_identical(
    name: str,
) -> None:
    q0, ref = _task()
    v = np.array([-0.4, 0.0, 0.0])
    c0 = ref.sample(1.0).pose[:3, 3] + [0.0, 0.0, 0.02] - v
    runs = []
    for feedback in (False, True):
        prm = {"measured_feedback": feedback, **(_NMPC_EXACT if name == "nmpc" else {})}
        ctrl = make_controller(name, ELFIN, prm, period=T_S, delay_samples=2)
        arm = DelayedArm(q0, ArmLimits.from_robot(ELFIN), period=T_S, delay=2)
        ctrl.reset(arm.state)
        cmds = []
        for _ in range(40):
            t = arm.state.t
            hm = HumanModel(centers=[c0 + v * t], radii=[0.05], velocities=[v], stamp=t)
            cmd = ctrl.step(arm.state, hm, ref)
            cmds.append(cmd.q)
            arm.step(cmd.q)
        assert arm.clamp_events == 0
        if feedback:
            assert not np.any(ctrl.measured_offset.offset)  # type: ignore[attr-defined]
        runs.append(np.array(cmds))
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.mark.parametrize("name", ["clikfr", "nmpc"])
def test_the_smith_correction_sees_a_servo_lag(name: str) -> None:
    q0, ref = _task()
    prm = {"measured_feedback": True, **(_NMPC_EXACT if name == "nmpc" else {})}
    ctrl = make_controller(name, ELFIN, prm, period=T_S, delay_samples=2)
    arm = DelayedArm(
        q0, ArmLimits.from_robot(ELFIN), period=T_S, delay=2, mismatch=ServoMismatch(lag_s=0.05)
    )
    ctrl.reset(arm.state)
    for _ in range(20):
        cmd = ctrl.step(arm.state, HumanModel(), ref)
        arm.step(cmd.q)
    # the arm trails its commands by ≈ τ_s·q̇; the offset is that trail, seen in the readings
    off = ctrl.measured_offset.offset  # type: ignore[attr-defined]
    assert np.linalg.norm(off) > 1e-3
    np.testing.assert_allclose(off, -0.05 * arm.state.dq, atol=0.3 * np.abs(off).max())
