"""The avoidance node's last guards: no command outside the limits, braking within a_max."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from hrc_avoidance.ros.safety import brake_step, clamp_command

LIM = SimpleNamespace(lower=np.full(3, -1.0), upper=np.full(3, 1.0), velocity=np.full(3, 0.5),
                      acceleration=np.full(3, 2.0))  # fmt: skip
T = 1 / 30


def test_clamped_commands_respect_position_velocity_and_acceleration_limits():
    rng = np.random.default_rng(0)
    q, v = np.zeros(3), np.zeros(3)
    for _ in range(500):
        q2, v2 = clamp_command(rng.uniform(-5, 5, 3), q, v, LIM, T)
        assert np.all(q2 >= -1 - 1e-12) and np.all(q2 <= 1 + 1e-12)
        assert np.all(np.abs(v2) <= 0.5 + 1e-9)
        assert np.all(np.abs(v2 - v) <= 2.0 * T + 1e-9)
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
        assert np.all(np.abs(v2 - v) <= 2.0 * T + 1e-9)
        v, steps = v2, steps + 1
    assert steps == int(np.ceil(0.5 / (2.0 * T) - 1e-9))
