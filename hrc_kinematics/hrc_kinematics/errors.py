"""Errors of hrc_kinematics: one root, :class:`KinematicsError`, and specific subclasses."""

from __future__ import annotations

from pathlib import Path

__all__ = ["InvalidRobotModel", "KinematicsError", "UnsupportedChain"]


class KinematicsError(Exception):
    """Root of every error raised by hrc_kinematics."""


class InvalidRobotModel(KinematicsError):  # noqa: N818 (name fixed by the API)
    """A robot description (YAML or URDF) is missing a field or has a bad value.

    Attributes:
        source: file (or model name) that was being read.
        field: dotted path of the offending field, e.g. ``chain.joints[2].axis``.
        reason: what is wrong with it.
    """

    def __init__(self, source: str | Path, field: str, reason: str) -> None:
        self.source = str(source)
        self.field = field
        self.reason = reason
        super().__init__(f"{self.source}: field '{field}': {reason}")

    def __reduce__(self) -> tuple[type, tuple[str, str, str]]:  # picklable across processes
        return type(self), (self.source, self.field, self.reason)


class UnsupportedChain(KinematicsError):  # noqa: N818
    """The requested operation needs a chain structure this robot does not have.

    Example: analytic IK on an arm without a spherical wrist.
    """
