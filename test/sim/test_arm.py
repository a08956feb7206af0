"""DelayedArm: delay exactly as thesis 3.20, limits exactly as 3.21–3.23 / 4.57–4.59."""

import numpy as np
import pytest
from hrc_sim.arm import ArmLimits, DelayedArm, braking_speed
from hrc_sim.errors import InvalidArmParameters

T = 1.0 / 30.0


def wide_limits(n=2):
    return ArmLimits(
        lower=-10 * np.ones(n),
        upper=10 * np.ones(n),
        velocity=1e3 * np.ones(n),
        acceleration=1e6 * np.ones(n),
    )


@pytest.mark.parametrize("delay", [0, 1, 2, 5])
def test_actual_joints_are_the_commands_delayed_by_tau_d_periods(delay):
    arm = DelayedArm(np.zeros(2), wide_limits(), period=T, delay=delay)
    commands = [np.array([0.01 * k, -0.02 * k]) for k in range(1, 12)]
    actual = [arm.step(c).q for c in commands]
    # θa(t+1) = θc(t+1−τd), with θc(t+1) = commands[t] and θc(≤0) = q0.
    for t in range(len(commands)):
        src = t - delay
        expected = commands[src] if src >= 0 else np.zeros(2)
        np.testing.assert_array_equal(actual[t], expected)


def test_measured_velocity_and_acceleration_are_backward_differences():
    arm = DelayedArm(np.zeros(1), wide_limits(1), period=T, delay=1)
    qs = [0.0]
    for c in [0.1, 0.3, 0.6, 0.6]:
        s = arm.step(np.array([c]))
        qs.append(s.q[0])
        np.testing.assert_allclose(s.dq[0], (qs[-1] - qs[-2]) / T)
    assert arm.state.t == pytest.approx(4 * T)


def test_position_command_is_clipped_to_the_limits_4_57():
    lim = ArmLimits(lower=[-1.0], upper=[1.0], velocity=[1e3], acceleration=[1e7])
    arm = DelayedArm(np.array([0.99]), lim, period=T)
    q, _ = arm.limit_command(np.array([5.0]))
    assert q[0] == pytest.approx(1.0)
    assert arm.step(np.array([5.0])).q[0] <= 1.0


def test_velocity_is_clipped_to_the_limit_4_58():
    lim = ArmLimits(lower=[-10.0], upper=[10.0], velocity=[0.5], acceleration=[1e7])
    arm = DelayedArm(np.zeros(1), lim, period=T)
    q, v = arm.limit_command(np.array([1.0]))
    assert v[0] == pytest.approx(0.5)
    assert q[0] == pytest.approx(0.5 * T)


def test_acceleration_is_clipped_against_the_previous_command_velocity_4_59():
    lim = ArmLimits(lower=[-10.0], upper=[10.0], velocity=[10.0], acceleration=[3.0])
    arm = DelayedArm(np.zeros(1), lim, period=T)
    s1 = arm.step(np.array([1.0]))
    assert s1.dq[0] == pytest.approx(3.0 * T)  # one period at a_max from rest
    s2 = arm.step(np.array([1.0]))
    assert s2.dq[0] == pytest.approx(2 * 3.0 * T)
    assert arm.ddq[0] == pytest.approx(3.0)


def test_full_speed_push_into_a_limit_never_violates_any_limit():
    lim = ArmLimits(
        lower=[-1.0, -1.0], upper=[1.0, 1.0], velocity=[1.5, 1.5], acceleration=[4.0, 4.0]
    )
    arm = DelayedArm(np.array([0.0, 0.9]), lim, period=T, delay=2)
    rng = np.random.default_rng(0)
    for k in range(300):
        target = np.array([5.0, -5.0]) if k < 150 else rng.uniform(-3, 3, 2)
        s = arm.step(target)
        assert np.all(s.q <= 1.0 + 1e-12) and np.all(s.q >= -1.0 - 1e-12)
        assert np.all(np.abs(s.dq) <= 1.5 + 1e-9)
        assert np.all(np.abs(arm.ddq) <= 4.0 + 1e-9)
    assert arm.clamp_events > 0


def test_braking_speed_stops_within_the_distance():
    v = float(braking_speed(np.array([0.2]), np.array([2.0]), T)[0])
    # Simulate: move one period at v, then decelerate at a_max per period.
    x, speed = v * T, v
    while speed > 0:
        speed = max(0.0, speed - 2.0 * T)
        x += speed * T
    assert x <= 0.2 + 1e-12


def test_bad_parameters_raise_typed_errors():
    with pytest.raises(InvalidArmParameters, match="delay"):
        DelayedArm(np.zeros(2), wide_limits(), delay=-1)
    with pytest.raises(InvalidArmParameters, match="period"):
        DelayedArm(np.zeros(2), wide_limits(), period=0.0)
    with pytest.raises(InvalidArmParameters, match="outside"):
        DelayedArm(np.array([20.0, 0.0]), wide_limits())
    with pytest.raises(ValueError, match="lower"):  # the one JointLimits record validates
        ArmLimits(lower=[1.0], upper=[0.0], velocity=[1.0], acceleration=[1.0])
    arm = DelayedArm(np.zeros(2), wide_limits())
    with pytest.raises(InvalidArmParameters, match="finite"):
        arm.step(np.array([np.nan, 0.0]))
