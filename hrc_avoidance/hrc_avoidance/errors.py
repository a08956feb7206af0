"""Errors of hrc_avoidance: one root, :class:`AvoidanceError`."""

from __future__ import annotations

from typing import Any

__all__ = ["AvoidanceError", "InvalidParameter", "UnknownController"]


class AvoidanceError(Exception):
    """Root of every error raised by hrc_avoidance."""


class InvalidParameter(AvoidanceError, ValueError):  # noqa: N818 (style guide naming)
    """A controller parameter is missing, unknown or out of range.

    Attributes:
        name: parameter name.
        value: the offending value.
    """

    def __init__(self, name: str, value: Any, reason: str) -> None:
        self.name = name
        self.value = value
        self.reason = reason
        super().__init__(f"parameter {name!r} = {value!r}: {reason}")

    def __reduce__(self) -> tuple[type, tuple[str, Any, str]]:  # picklable across processes
        return type(self), (self.name, self.value, self.reason)


class UnknownController(AvoidanceError, KeyError):  # noqa: N818
    """No controller is registered under this name.

    Attributes:
        name: the requested name.
        known: registered names.
    """

    def __init__(self, name: str, known: list[str]) -> None:
        self.name = name
        self.known = known
        super().__init__(f"unknown controller {name!r}; known: {', '.join(known)}")

    def __reduce__(self) -> tuple[type, tuple[str, list[str]]]:  # picklable across processes
        return type(self), (self.name, self.known)

    def __str__(self) -> str:
        return str(self.args[0])
