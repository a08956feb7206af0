"""The set-point path a one-point trajectory stream gives a servo faster than the commands (pure).

A JointTrajectoryController that receives a one-point trajectory (``time_from_start`` = one
control period T) moves its set-point linearly from where the set-point is *now* to the point
over T. hrc_sim's sim_node does that in its ``joint_trajectory`` mode, and the arm adapter does
the same when it streams ``forward_position`` commands at the controller's rate (a forward
position controller writes each array to the hardware as it comes: a 30 Hz staircase into a
250 Hz position interface would ask for a step of up to v_max·T in one servo tick).

A stream planned at T within a_max (4.59) changes its velocity by up to a_max·T at each point;
sampled by a servo at T_s < T, the linear path puts that whole change into one servo tick, an
acceleration of up to a_max·T/T_s. :func:`servo_rate_limits` is the limit record a servo-rate
arm model needs so that it follows every such path exactly (measured: with the plain a_max a
DelayedArm at 50-250 Hz behind this path tracks a limit-respecting 30 Hz stream with 0.7 rad
median error, i.e. it oscillates; test/avoidance/test_setpoint.py).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from hrc_kinematics.limits import JointLimits
from numpy.typing import NDArray

__all__ = ["Segment", "next_segment", "servo_rate_limits"]

FloatArray = NDArray[np.float64]


class Segment(NamedTuple):
    """Linear set-point motion from ``start`` (at ``t0``) to ``end`` over ``duration`` (s)."""

    t0: float
    start: FloatArray
    end: FloatArray
    duration: float

    def at(self, t: float) -> FloatArray:
        """The set-point at time ``t`` (``start`` before ``t0``, ``end`` after the segment)."""
        if self.duration <= 0:
            return self.end.copy()
        s = min(max((t - self.t0) / self.duration, 0.0), 1.0)
        return self.start + s * (self.end - self.start)


def next_segment(
    current: Segment | None, hold: FloatArray, t: float, point: FloatArray, duration: float
) -> Segment:
    """The segment a new point received at ``t`` starts.

    It runs from the set-point now (``hold`` when there was no segment) to ``point`` over
    ``duration``.
    """
    start = np.asarray(hold, float).copy() if current is None else current.at(t)
    return Segment(float(t), start, np.asarray(point, float).copy(), float(duration))


def servo_rate_limits(
    limits: JointLimits, servo_period: float, command_period: float
) -> JointLimits:
    """Limits of an arm model stepped at ``servo_period`` behind a path planned at ``command_period``.

    Acceleration × T/T_s when T_s < T (see the module docstring); position and velocity
    limits unchanged.
    """
    if not (servo_period > 0 and command_period > 0):
        raise ValueError(f"periods must be > 0, got {servo_period}, {command_period}")
    scale = max(command_period / servo_period, 1.0)
    lim = JointLimits.coerce(limits)
    return lim.with_overrides(acceleration=lim.acceleration * scale)
