"""ROS test fixtures: the graph's DDS environment and one ROS domain per test."""

from __future__ import annotations

import itertools
import os
import random

import pytest
from hrc_bringup.ros_env import apply_ros_env, clean_stale_shm

# Before any rclpy.init: shared-memory profile, localhost-only discovery.
apply_ros_env()
clean_stale_shm()

# Distinct domain ids per test; the start is random so two concurrent `make test` runs on this
# machine are unlikely to share one.
_IDS = itertools.count(random.Random(os.getpid()).randrange(100))


@pytest.fixture
def domain_id() -> int:
    return 1 + next(_IDS) % 100


@pytest.fixture
def ros_context(domain_id):
    """An initialized rclpy context on this test's own domain (shut down afterwards)."""
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    yield ctx
    ctx.try_shutdown()
