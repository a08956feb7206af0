"""The one limits module: clamp, braking and the validated record, from any measured state."""

from __future__ import annotations

import numpy as np
import pytest
from hrc_kinematics.limits import (
    InvalidJointLimits,
    JointLimits,
    brake_step,
    braking_speed,
    braking_trajectory,
    clamp_command,
)
from hypothesis import given, settings
from hypothesis import strategies as st

from hrc_kinematics import load_robot

LIM = JointLimits(lower=np.full(3, -1.0), upper=np.full(3, 1.0), velocity=np.full(3, 0.5),
                  acceleration=np.full(3, 2.0))  # fmt: skip
T = 1 / 30
TOL = 1e-9


def test_clamped_commands_respect_position_velocity_and_acceleration_limits():
    rng = np.random.default_rng(0)
    q, v = np.zeros(3), np.zeros(3)
    for _ in range(500):
        q2, v2 = clamp_command(rng.uniform(-5, 5, 3), q, v, LIM, T)
        assert np.all(q2 >= -1 - 1e-12) and np.all(q2 <= 1 + 1e-12)
        assert np.all(np.abs(v2) <= 0.5 + TOL)
        assert np.all(np.abs(v2 - v) <= 2.0 * T + TOL)
        q, v = q2, v2


def test_a_reachable_command_passes_unchanged():
    q, _ = clamp_command(
        np.array([0.01, 0.0, -0.01]), np.zeros(3), np.array([0.3, 0, -0.3]), LIM, T
    )
    np.testing.assert_allclose(q, [0.01, 0.0, -0.01])


def test_braking_reaches_zero_velocity_in_v_over_a_without_exceeding_a_max():
    q, v = np.zeros(3), np.array([0.5, -0.4, 0.0])
    steps = 0
    while np.any(v != 0):
        q, v2 = brake_step(q, v, LIM, T)
        assert np.all(np.abs(v2 - v) <= 2.0 * T + TOL)
        v, steps = v2, steps + 1
    assert steps == int(np.ceil(0.5 / (2.0 * T) - 1e-9))


def test_braking_speed_stops_within_the_distance():
    v = float(braking_speed(np.array([0.2]), np.array([2.0]), T)[0])
    assert v * T + v * v / 4.0 == pytest.approx(0.2)
    assert float(braking_speed(np.array([-0.1]), np.array([2.0]), T)[0]) == 0.0


@settings(max_examples=300, deadline=None)
@given(
    q0=st.lists(st.floats(-1.5, 1.5), min_size=3, max_size=3),
    targets=st.lists(st.lists(st.floats(-5, 5), min_size=3, max_size=3), min_size=1, max_size=60),
)
def test_from_any_measured_state_commands_stay_within_velocity_and_acceleration(q0, targets):
    """Issue 13 defect 4: a first state past a limit once gave 2·v_max; now the joint comes
    back at ≤ v_max, |Δv| ≤ a_max·T, and once inside it stays inside."""
    q, v = np.array(q0), np.zeros(3)
    inside = (q >= -1) & (q <= 1)
    for tgt in targets:
        q2, v2 = clamp_command(np.array(tgt), q, v, LIM, T)
        assert np.all(np.abs(v2) <= 0.5 + TOL)
        assert np.all(np.abs(v2 - v) <= 2.0 * T + TOL)
        # outside: never further out; inside: stays inside
        assert np.all(np.where(q > 1, q2 <= q + 1e-12, True))
        assert np.all(np.where(q < -1, q2 >= q - 1e-12, True))
        assert np.all(np.where(inside, (q2 >= -1 - 1e-12) & (q2 <= 1 + 1e-12), True))
        inside |= (q2 >= -1) & (q2 <= 1)
        q, v = q2, v2


def test_an_out_of_limit_state_is_brought_back_inside_at_bounded_speed():
    q, v = np.array([1.1, 0.0, -1.2]), np.zeros(3)
    for _ in range(60):
        q, v2 = clamp_command(np.zeros(3), q, v, LIM, T)
        assert np.all(np.abs(v2) <= 0.5 + TOL) and np.all(np.abs(v2 - v) <= 2.0 * T + TOL)
        v = v2
    assert LIM.within(q)


@settings(max_examples=200, deadline=None)
@given(
    q0=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
    v0=st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3),
)
def test_the_braking_trajectory_stays_within_every_limit_and_ends_at_rest(q0, v0):
    # a state the loop can reach: from rest, a few clamped commands toward a target (a state
    # that breaks the braking bound, e.g. v_max just short of a limit, cannot stop in time)
    q, v = np.array(q0), np.zeros(3)
    for _ in range(12):
        q, v = clamp_command(q + np.array(v0) * 4 * T, q, v, LIM, T)
    path = braking_trajectory(q, v, LIM, T)
    vel = np.diff(np.vstack([q, path]), axis=0) / T
    acc = np.diff(np.vstack([v, vel]), axis=0) / T
    assert np.all(path >= -1 - 1e-12) and np.all(path <= 1 + 1e-12)
    assert np.all(np.abs(vel) <= 0.5 + TOL) and np.all(np.abs(acc) <= 2.0 + 1e-6)
    assert np.allclose(vel[-1], 0.0)


def test_the_record_is_validated_and_shared_by_the_robot_and_the_arm():
    from hrc_sim.arm import ArmLimits

    assert ArmLimits is JointLimits
    assert isinstance(load_robot("elfin5").limits, JointLimits)
    for bad in (
        dict(lower=[1.0], upper=[0.0], velocity=[1.0], acceleration=[1.0]),
        dict(lower=[0.0], upper=[1.0], velocity=[0.0], acceleration=[1.0]),
        dict(lower=[0.0, 0.0], upper=[1.0], velocity=[1.0], acceleration=[1.0]),
        dict(lower=[np.nan], upper=[1.0], velocity=[1.0], acceleration=[1.0]),
    ):
        with pytest.raises(InvalidJointLimits):
            JointLimits(**bad)
    with pytest.raises(InvalidJointLimits, match="finite"):
        JointLimits([-np.inf], [np.inf], [1.0], [1.0]).require_finite()
    assert LIM.with_overrides(velocity=0.2).velocity.tolist() == [0.2] * 3
