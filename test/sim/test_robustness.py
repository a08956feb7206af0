"""Mismatch options of the simulated arm and the robustness sweep (hrc_sim.robustness)."""

import dataclasses

import numpy as np
import pytest
from hrc_kinematics.obstacles import HumanModel
from hrc_sim.arm import ArmLimits, DelayedArm, ServoMismatch
from hrc_sim.errors import InvalidArmParameters
from hrc_sim.metrics import count_limit_violations
from hrc_sim.robustness import (
    CASES,
    InvalidMismatch,
    Mismatch,
    build_controller,
    case_by_name,
    explain_closest,
    run_case,
    sweep,
    variant,
    velocity_error_observer,
)
from hrc_sim.runner import between_samples_min_distance, run_scenario
from hrc_sim.scenarios import load_scenario

from hrc_kinematics import load_robot

T = 1.0 / 30.0


def wide_limits(n=2):
    return ArmLimits(
        lower=-10 * np.ones(n),
        upper=10 * np.ones(n),
        velocity=1e3 * np.ones(n),
        acceleration=1e6 * np.ones(n),
    )


def tight_limits(n=2):
    return ArmLimits(
        lower=-np.ones(n), upper=np.ones(n), velocity=1.5 * np.ones(n), acceleration=4 * np.ones(n)
    )


def random_commands(n_steps, n=2, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-3, 3, n) for _ in range(n_steps)]


def test_an_all_off_mismatch_is_the_exact_nominal_arm():
    a = DelayedArm(np.zeros(2), tight_limits(), period=T, delay=2)
    b = DelayedArm(np.zeros(2), tight_limits(), period=T, delay=2, mismatch=ServoMismatch())
    for c in random_commands(100):
        sa, sb = a.step(c), b.step(c)
        np.testing.assert_array_equal(sa.q, sb.q)
        np.testing.assert_array_equal(sa.dq, sb.dq)
        np.testing.assert_array_equal(a.ddq, b.ddq)
    assert b.mismatch is None


@pytest.mark.parametrize(("delay", "extra"), [(2, 1), (0, 3), (1, 2)])
def test_extra_delay_makes_each_command_appear_that_many_samples_later(delay, extra):
    arm = DelayedArm(
        np.zeros(2), wide_limits(), period=T, delay=delay, mismatch=ServoMismatch(extra)
    )
    commands = [np.array([0.01 * k, -0.02 * k]) for k in range(1, 12)]
    actual = [arm.step(c).q for c in commands]
    tau = delay + extra
    for t in range(len(commands)):
        expected = commands[t - tau] if t >= tau else np.zeros(2)
        np.testing.assert_array_equal(actual[t], expected)


def test_extra_delay_equals_a_nominal_arm_with_the_longer_delay_under_limits():
    a = DelayedArm(np.zeros(2), tight_limits(), period=T, delay=3)
    b = DelayedArm(np.zeros(2), tight_limits(), period=T, delay=2, mismatch=ServoMismatch(1))
    for c in random_commands(120, seed=3):
        np.testing.assert_array_equal(a.step(c).q, b.step(c).q)


@pytest.mark.parametrize("lag", [0.03, 0.05, 0.08])
def test_servo_lag_step_response_is_the_first_order_response_to_the_ramped_step(lag):
    delay = 2
    arm = DelayedArm(
        np.zeros(1), wide_limits(1), period=T, delay=delay, mismatch=ServoMismatch(lag_s=lag)
    )
    ys = [arm.step(np.array([1.0])).q[0] for _ in range(40)]
    # Set-point ramps 0 → 1 over sample interval [delay, delay+1], then holds:
    # y(t) = 1 − (τ/T)(e^{T/τ} − 1)·e^{−(t − delay·T)/τ} for t ≥ (delay + 1)·T.
    for k, y in enumerate(ys, start=1):
        t = k * T
        if k <= delay:
            assert y == 0.0
        else:
            s = t - delay * T
            expected = 1.0 - (lag / T) * (np.exp(T / lag) - 1.0) * np.exp(-s / lag)
            assert y == pytest.approx(expected, abs=1e-12)
    assert ys[-1] == pytest.approx(1.0, abs=1e-6)


def test_servo_lag_trails_a_ramp_by_the_time_constant_times_the_speed():
    lag, v = 0.05, 0.6
    arm = DelayedArm(
        np.zeros(1), wide_limits(1), period=T, delay=0, mismatch=ServoMismatch(lag_s=lag)
    )
    for k in range(1, 61):
        s = arm.step(np.array([v * k * T]))
    assert v * 60 * T - s.q[0] == pytest.approx(v * lag, rel=1e-6)
    assert s.dq[0] == pytest.approx(v, rel=1e-6)


def test_servo_lag_keeps_every_limit_of_the_commands():
    lim = tight_limits()
    arm = DelayedArm(
        np.array([0.0, 0.9]), lim, period=T, delay=2, mismatch=ServoMismatch(lag_s=0.05)
    )
    q, dq, ddq = [], [], []
    for c in random_commands(300, seed=1):
        s = arm.step(c)
        q.append(s.q)
        dq.append(s.dq)
        ddq.append(arm.ddq)
    assert count_limit_violations(np.array(q), np.array(dq), np.array(ddq), lim) == 0
    assert arm.clamp_events > 0


def test_joint_noise_has_the_set_rms_on_the_readings_only():
    sigma = 1e-3
    arm = DelayedArm(
        np.zeros(6),
        wide_limits(6),
        period=T,
        delay=2,
        mismatch=ServoMismatch(noise_rad=sigma, seed=7),
    )
    err, prev = [], arm.state.q
    for k in range(400):
        s = arm.step(np.full(6, 0.001 * k))
        err.append(s.q - arm.actual_state.q)
        np.testing.assert_allclose(s.dq, (s.q - prev) / T)  # differentiated readings
        prev = s.q
        np.testing.assert_array_equal(arm.actual_state.q, np.full(6, 0.001 * max(k - 2, 0)))
    rms = float(np.sqrt(np.mean(np.square(err))))
    assert rms == pytest.approx(sigma, rel=0.05)  # 2400 draws: 1.4 % standard error
    assert abs(float(np.mean(err))) < 0.1 * sigma


def test_late_commands_hold_the_set_point_and_are_skipped_by_newer_ones():
    delay, p = 1, 0.3
    arm = DelayedArm(
        np.zeros(1),
        wide_limits(1),
        period=T,
        delay=delay,
        mismatch=ServoMismatch(late_probability=p, seed=3),
    )
    commands = [0.01 * k for k in range(1, 401)]  # value = (issue index + 1) / 100
    issued = [round(100 * arm.step(np.array([c])).q[0]) - 1 for c in commands]
    holds = skips = 0
    for t in range(delay + 1, len(commands)):
        # The set-point is the command of issue t−τ (on time) or t−τ−1 (late), never older
        # than the last one used.
        assert issued[t] in (t - delay, t - delay - 1)
        assert issued[t] >= issued[t - 1]
        holds += issued[t] == issued[t - 1]
        skips += issued[t] - issued[t - 1] == 2
    assert holds == skips or abs(holds - skips) <= 1
    assert 0.5 * p < holds / len(commands) < 1.5 * p  # a hold when on-time follows late


def test_mismatch_and_arm_parameters_are_validated():
    with pytest.raises(InvalidArmParameters, match="lag_s"):
        ServoMismatch(lag_s=-0.01)
    with pytest.raises(InvalidArmParameters, match="extra_delay"):
        ServoMismatch(extra_delay=1.5)
    with pytest.raises(InvalidArmParameters, match="late_probability"):
        ServoMismatch(late_probability=1.0)
    with pytest.raises(InvalidMismatch, match="velocity_scale"):
        Mismatch("x", velocity_scale=-1.0)
    with pytest.raises(InvalidMismatch, match="no such case"):
        case_by_name("bogus")


def test_velocity_error_observer_scales_and_adds_noise_of_the_set_rms():
    rng = np.random.default_rng(0)
    v = np.tile([1.0, -0.5, 0.2], (4, 1))
    obs = HumanModel(centers=np.ones((4, 3)), radii=np.full(4, 0.05), velocities=v, stamp=1.0)
    exact = velocity_error_observer(0.8, 0.0, rng)(obs, 0)
    np.testing.assert_allclose(exact.velocities, 0.8 * v)
    np.testing.assert_array_equal(exact.centers, obs.centers)
    noisy = velocity_error_observer(1.0, 0.04, rng)
    err = np.array([noisy(obs, k).velocities - v for k in range(500)])
    assert float(np.sqrt(np.mean(err**2))) == pytest.approx(0.04, rel=0.05)


@pytest.fixture(scope="module")
def headon():
    s = load_scenario("elfin5_dynamic_headon").with_overrides(speed_mm_s=1000)
    return s, load_robot(s.robot)


def test_the_runner_records_the_actual_joints_not_the_noisy_readings(headon):
    scn, robot = headon
    run = run_case(
        scn, "none", Mismatch("noisy", joint_noise_rad=0.01), robot=robot, max_time_s=1.0
    )
    # Readings with σ = 0.01 rad differentiate to ~0.4 rad/s of velocity noise; the recorded
    # traces are the actual joints: backward differences of q, and within every limit.
    np.testing.assert_allclose(run.dq[1:], np.diff(run.q, axis=0) / scn.period_s, atol=1e-9)
    assert run.metrics.limit_violations == 0


def test_the_controller_sees_the_observed_obstacles_and_the_metrics_the_true_ones(headon):
    scn, robot = headon

    def hide(obs, _k):  # the controller is told the sphere is 10 m away
        return dataclasses.replace(obs, centers=obs.centers + 10.0)

    seen = run_case(scn, "clikfr", Mismatch(), robot=robot, max_time_s=1.5)
    blind = run_case(scn, "clikfr", Mismatch(), robot=robot, max_time_s=1.5, observe=hide)
    assert seen.metrics.min_distance_m > 0.05
    assert blind.metrics.min_distance_m < -0.05  # true distance: it drove into the sphere
    lagged = run_case(scn, "none", case_by_name("lag50ms"), robot=robot, max_time_s=1.0)
    nominal = run_scenario(scn, "none", robot=robot, max_time_s=1.0)
    assert np.max(np.abs(lagged.q - nominal.q)) > 1e-3


def test_a_clikfr_run_with_velocity_error_is_reproducible_by_seed(headon):
    scn, robot = headon
    case = case_by_name("combined")
    a = run_case(scn, "clikfr", case, seed=5, robot=robot, max_time_s=1.2)
    b = run_case(scn, "clikfr", case, seed=5, robot=robot, max_time_s=1.2)
    c = run_case(scn, "clikfr", case, seed=6, robot=robot, max_time_s=1.2)
    np.testing.assert_array_equal(a.q, b.q)
    assert not np.array_equal(a.q, c.q)


def test_the_robustness_sweep_runs_every_case_at_one_speed_with_zero_limit_violations(headon):
    scn, robot = headon
    rows = sweep(
        scn,
        ["none", "clikfr"],
        [1000],
        CASES,
        seeds=(0, 1),
        robot=robot,
        max_time_s=1.5,
        substeps=2,
    )
    assert [(r["controller"], r["case"]) for r in rows] == [
        (c, m.name) for m in CASES for c in ("none", "clikfr")
    ]
    for r in rows:
        assert r["runs"] == (2 if case_by_name(r["case"]).random else 1)
        assert r["limit_violations"] == 0
        if r["controller"] == "none":
            assert r["worst_min_distance_between_samples_mm"] < -50  # the scenario is dangerous
        else:
            assert r["worst_min_distance_between_samples_mm"] > 0
            assert r["closest_link"]


def test_the_sweep_runs_nmpc_in_every_case_without_limit_violations(headon):
    scn, robot = headon
    rows = sweep(scn, ["nmpc"], [1000], CASES, seeds=(0,), robot=robot, max_time_s=1.0, substeps=2)
    assert [r["case"] for r in rows] == [c.name for c in CASES]
    assert all(r["limit_violations"] == 0 and r["runs"] == 1 for r in rows)


def test_under_the_combined_mismatch_at_1000_mm_s_both_controllers_keep_separation(headon):
    """True delay 3, 50 ms lag, joint noise, velocity −20 % + noise; controllers assume 2."""
    scn, robot = headon
    for name in ("clikfr", "nmpc"):
        run = run_case(scn, name, case_by_name("combined"), seed=0, robot=robot)
        m = run.metrics
        assert between_samples_min_distance(run, 5) >= 0.0, name
        assert m.reached and m.limit_violations == 0, name


def test_variants_run_a_controller_with_other_parameters(headon):
    scn, robot = headon
    ctrl = variant("nmpc", {"pad_time_s": 0.0, "pad_velocity_error": 0.0})(scn, robot)
    assert ctrl.params.pad_time_s == 0.0 and ctrl.params.budget_clock == "thread"
    plain = build_controller(scn, "nmpc", robot)
    assert plain.params.pad_time_s > 0.0  # the scenario's defaults: the pad is on


def test_explain_closest_puts_the_lost_separation_on_the_arm_under_lag_and_nowhere_nominally(
    headon,
):
    scn, robot = headon
    nominal = explain_closest(scn, "clikfr", Mismatch(), robot=robot)
    assert nominal["planned_mm"] == pytest.approx(nominal["actual_mm"], abs=1e-6)
    assert abs(nominal["lost_to_arm_mm"]) < 1e-6 and abs(nominal["lost_to_obstacle_mm"]) < 1e-6
    lag = explain_closest(scn, "clikfr", case_by_name("lag50ms"), robot=robot)
    assert lag["arm_error_mm"] > 5.0 and lag["obstacle_error_mm"] < 1e-6
    slow = explain_closest(scn, "clikfr", Mismatch("slow", velocity_scale=0.5), robot=robot)
    assert slow["obstacle_error_mm"] > 10.0 and slow["arm_error_mm"] < 1e-6
