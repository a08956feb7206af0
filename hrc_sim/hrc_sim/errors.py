"""Errors of hrc_sim: one root, :class:`SimError`."""

from __future__ import annotations

__all__ = ["InvalidArmParameters", "InvalidScenario", "SimError"]


class SimError(Exception):
    """Root of every hrc_sim error."""


class InvalidArmParameters(SimError, ValueError):  # noqa: N818 (style guide naming)
    """The simulated arm got a bad period, delay, limit or command."""


class InvalidScenario(SimError, ValueError):  # noqa: N818
    """A scenario file is unreadable or a field is missing or out of range.

    Attributes:
        source: the file (or "<mapping>") the scenario came from.
        field: dotted path of the offending field ("" when the whole file is bad).
    """

    def __init__(self, source: str, field: str, reason: str) -> None:
        self.source = source
        self.field = field
        where = f"{source}: {field}" if field else source
        self.reason = reason
        super().__init__(f"{where}: {reason}")

    def __reduce__(self) -> tuple[type, tuple[str, str, str]]:  # picklable across processes
        return type(self), (self.source, self.field, self.reason)
