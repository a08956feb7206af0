"""Errors of the NMPC controller, under the package root :class:`AvoidanceError`."""

from __future__ import annotations

from hrc_avoidance.errors import AvoidanceError, InvalidParameter

__all__ = ["InvalidNmpcParameter", "NmpcError"]


class NmpcError(AvoidanceError):
    """Root of every error raised by :mod:`hrc_avoidance.nmpc`."""


class InvalidNmpcParameter(NmpcError, InvalidParameter):  # noqa: N818 (style guide naming)
    """An NMPC parameter (or input) is out of range; keeps ``name`` and ``value``."""
