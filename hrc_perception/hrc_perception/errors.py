"""Errors of hrc_perception: one root, :class:`PerceptionError`, and specific subclasses."""

from __future__ import annotations

from pathlib import Path

__all__ = [
    "EmptyCloud",
    "InvalidBackground",
    "InvalidCloud",
    "InvalidConfig",
    "InvalidRobotBody",
    "PcdFormatError",
    "PerceptionError",
]


class PerceptionError(Exception):
    """Root of every error raised by hrc_perception."""


class InvalidConfig(PerceptionError):  # noqa: N818 (style guide naming)
    """A perception parameter (YAML field or keyword) is missing or out of range.

    Attributes:
        source: file (or ``"<dict>"``) that was being read.
        field: dotted path of the offending field, e.g. ``workspace.min``.
        reason: what is wrong with it.
    """

    def __init__(self, source: str | Path, field: str, reason: str) -> None:
        self.source = str(source)
        self.field = field
        self.reason = reason
        super().__init__(f"{self.source}: field '{field}': {reason}")

    def __reduce__(self) -> tuple[type, tuple[str, str, str]]:  # picklable across processes
        return type(self), (self.source, self.field, self.reason)


class InvalidCloud(PerceptionError):  # noqa: N818 (style guide naming)
    """A point cloud or depth/colour image has the wrong shape, dtype or values.

    Attributes:
        reason: what is wrong.
    """

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(reason)


class EmptyCloud(InvalidCloud):
    """A cloud has no valid (finite, non-zero-depth) point at all."""


class InvalidRobotBody(PerceptionError):  # noqa: N818 (style guide naming)
    """Robot capsules for the self-filter have the wrong shape or values.

    Attributes:
        reason: what is wrong.
    """

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(reason)


class PcdFormatError(PerceptionError):
    """A PCD file cannot be read (bad header, unsupported field layout, truncated data).

    Attributes:
        path: the file.
        reason: what is wrong with it.
    """

    def __init__(self, path: str | Path, reason: str) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")

    def __reduce__(self) -> tuple[type, tuple[str, str]]:  # picklable across processes
        return type(self), (self.path, self.reason)


class InvalidBackground(PerceptionError):  # noqa: N818 (style guide naming)
    """A background model file that cannot be read, or one learned for another camera or grid."""

    def __init__(self, source: str | Path, reason: str) -> None:
        self.source = str(source)
        self.reason = reason
        super().__init__(f"{self.source}: {reason}")

    def __reduce__(self) -> tuple[type, tuple[str, str]]:  # picklable across processes
        return type(self), (self.source, self.reason)
