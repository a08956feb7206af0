"""Errors of the hrc_sim ROS layer: bags that cannot be read or written."""

from __future__ import annotations

from hrc_sim.errors import SimError

__all__ = ["BagError"]


class BagError(SimError):
    """A bag that is missing, unreadable, lacks a requested topic, or would be overwritten."""
