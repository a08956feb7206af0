"""The set-point path behind a fast servo (hrc_avoidance.setpoint) and the arm model that follows it.

Issue 12: behind the JointTrajectoryController-like sim at 50 Hz and the forward-position sim
at 250 Hz the graph did not reach its goal. The cause, reproduced here without ROS: the
simulated arm stepped at the servo rate with the plain acceleration limit cannot follow a
linear set-point path of a limit-respecting 30 Hz command stream (each command period's
velocity change lands in one servo tick); it falls behind and oscillates.
"""

from __future__ import annotations

import numpy as np
import pytest
from hrc_avoidance.setpoint import Segment, next_segment, servo_rate_limits
from hrc_kinematics.limits import clamp_command
from hrc_sim.arm import ArmLimits, DelayedArm

from hrc_kinematics import load_robot

T = 1 / 30
LIM = ArmLimits.from_robot(load_robot("elfin5"))


def _commands(seed: int, k: int = 300) -> np.ndarray:
    """A 30 Hz stream at the limits: jumps to random goals, clamped like the avoidance loop."""
    rng = np.random.default_rng(seed)
    q, v = np.zeros(6), np.zeros(6)
    out = [q]
    for i in range(k):
        if i % 20 == 0:
            goal = rng.uniform(-1, 1, 6)
        q, v = clamp_command(goal, q, v, LIM, T)
        out.append(q)
    return np.array(out)


def _follow(cmds: np.ndarray, hz: float, limits, jitter: float, seed: int) -> np.ndarray:
    """Tracking error (max over joints) of a DelayedArm at ``hz`` behind the set-point path."""
    rng = np.random.default_rng(seed)
    t_cmd = np.arange(len(cmds)) * T + rng.uniform(-jitter, jitter, len(cmds))
    arm = DelayedArm(cmds[0], limits, period=1 / hz)
    seg, j, err = None, 0, []
    for ts in np.arange(rng.uniform(0, 1 / hz), (len(cmds) - 1) * T, 1 / hz):
        while j < len(cmds) and t_cmd[j] <= ts:
            seg = next_segment(seg, cmds[0], t_cmd[j], cmds[j], T)
            j += 1
        target = cmds[0] if seg is None else seg.at(ts)
        err.append(np.abs(arm.step(target).q - target).max())
    return np.array(err)


def test_a_segment_runs_from_the_set_point_now_to_the_point():
    a, b = np.zeros(2), np.array([1.0, -2.0])
    s = next_segment(None, a, 10.0, b, 0.5)
    np.testing.assert_allclose(s.at(9.0), a)
    np.testing.assert_allclose(s.at(10.25), [0.5, -1.0])
    np.testing.assert_allclose(s.at(11.0), b)
    # A new point half-way starts from where the set-point is, not from the old point.
    s2 = next_segment(s, a, 10.25, np.zeros(2), 0.5)
    np.testing.assert_allclose(s2.start, [0.5, -1.0])
    np.testing.assert_allclose(Segment(0.0, a, b, 0.0).at(-1.0), b)


@pytest.mark.parametrize("hz", [50.0, 125.0, 250.0])
def test_the_plain_limit_at_the_servo_rate_cannot_follow_the_path(hz):
    err = _follow(_commands(0), hz, LIM, 0.0, 0)
    assert np.median(err) > 0.3  # rad: it oscillates (measured 0.7 at each rate)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("hz", [30.0, 50.0, 125.0, 250.0])
def test_servo_rate_limits_follow_the_path(hz, seed):
    lim = servo_rate_limits(LIM, 1 / hz, T)
    np.testing.assert_allclose(lim.velocity, LIM.velocity)
    assert np.allclose(lim.acceleration, LIM.acceleration * max(T * hz, 1.0))
    assert _follow(_commands(seed), hz, lim, 0.0, seed).max() < 1e-4  # on the path (0.1 mrad)
    if hz > 30.0:  # command jitter (±8 ms: segments start mid-way): bounded, no oscillation
        err = _follow(_commands(seed), hz, lim, 0.008, seed)
        assert np.percentile(err, 99) < 0.06 and err.max() < 0.1  # measured ≤ 0.04 rad
    # Open: at the commands' own rate a jittered path still makes the clamp oscillate
    # (measured 0.9 rad at 30 Hz, ±4 ms): the clamp chases its set-point without braking.


def test_servo_rate_limits_need_positive_periods():
    with pytest.raises(ValueError, match="periods"):
        servo_rate_limits(LIM, 0.0, T)
