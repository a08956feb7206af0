"""The ROS 2 environment every hrc process runs in: Fast DDS shared-memory profile, domain, discovery.

The launcher, the demo, the benchmarks and the ROS tests all build their child environment
here, so a graph started by any of them behaves the same. Nothing here imports rclpy: the
variables must be set before ``rclpy.init`` creates the DDS participant.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Mapping
from importlib import resources
from pathlib import Path

__all__ = [
    "DEFAULT_RMW",
    "DomainIdError",
    "apply_ros_env",
    "clean_stale_shm",
    "dds_profile",
    "ros_env",
]

DEFAULT_RMW = "rmw_fastrtps_cpp"
# Fast DDS 2.x reads FASTRTPS_*, 3.x reads FASTDDS_*; set both so the profile survives an upgrade.
PROFILE_VARS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
# Highest domain id whose RTPS ports stay below the Linux ephemeral range (ROS 2 docs).
MAX_DOMAIN_ID = 101


class DomainIdError(ValueError):
    """A ROS domain id outside 0..101."""

    def __init__(self, value: object) -> None:
        self.value = value
        super().__init__(f"ROS_DOMAIN_ID must be an integer in 0..{MAX_DOMAIN_ID}, got {value!r}")


def dds_profile() -> Path:
    """Path of the shipped Fast DDS profile (large shared-memory segment, then UDPv4)."""
    path = Path(str(resources.files("hrc_bringup") / "config" / "fastdds_shm.xml"))
    if not path.is_file():
        raise FileNotFoundError(f"hrc_bringup is installed without its DDS profile {path}")
    return path


def ros_env(
    domain_id: int | None = None,
    *,
    base: Mapping[str, str] | None = None,
    localhost: bool = True,
    profile: bool = True,
) -> dict[str, str]:
    """Environment for a ROS process of the graph.

    Args:
        domain_id: ``ROS_DOMAIN_ID`` to use; None keeps the one in ``base`` (or DDS's 0).
        base: environment to start from (default: this process's).
        localhost: limit discovery to this machine (tests, the demo); a user running the
            real robot over a network passes False.
        profile: load the shipped shared-memory Fast DDS profile unless the user set one.

    Returns:
        A new dict; ``base`` is not modified.

    Raises:
        DomainIdError: ``domain_id`` (or ``base``'s) is not an integer in 0..101.
    """
    env = dict(os.environ if base is None else base)
    if domain_id is None and "ROS_DOMAIN_ID" in env:
        try:
            domain_id = int(env["ROS_DOMAIN_ID"])
        except ValueError:
            raise DomainIdError(env["ROS_DOMAIN_ID"]) from None
    if domain_id is not None:
        if isinstance(domain_id, bool) or not 0 <= int(domain_id) <= MAX_DOMAIN_ID:
            raise DomainIdError(domain_id)
        env["ROS_DOMAIN_ID"] = str(int(domain_id))
    env.setdefault("RMW_IMPLEMENTATION", DEFAULT_RMW)
    if localhost:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    if profile and not any(env.get(v) for v in PROFILE_VARS):
        path = str(dds_profile())
        for var in PROFILE_VARS:
            env[var] = path
    # Two cores shared by every node: no BLAS/OpenMP pools per process.
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(var, "1")
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


def apply_ros_env(domain_id: int | None = None, **kwargs: bool) -> dict[str, str]:
    """Set :func:`ros_env` in this process's ``os.environ`` (call before ``rclpy.init``)."""
    env = ros_env(domain_id, **kwargs)
    os.environ.update(env)
    return env


def clean_stale_shm() -> bool:
    """Remove Fast DDS shared-memory files left by killed processes (``fastdds shm clean``).

    Only segments no live process holds are removed, so this is safe while other graphs run.

    Returns:
        True when the clean-up ran.
    """
    exe = Path(sys.executable).with_name("fastdds")
    cmd = str(exe) if exe.exists() else shutil.which("fastdds")
    if cmd is None:
        return False
    try:
        subprocess.run(
            [cmd, "shm", "clean"],
            check=False,
            capture_output=True,
            timeout=20,
            env=ros_env(profile=False),
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return True
