"""Errors of the synthetic camera: one root, :class:`CameraError`, and specific subclasses."""

from __future__ import annotations

__all__ = ["CameraError", "InvalidCameraConfig", "InvalidScene", "UnreachableTarget"]


class CameraError(Exception):
    """Root of every error raised by :mod:`hrc_sim.camera`."""


class InvalidCameraConfig(CameraError):  # noqa: N818 (style guide naming)
    """Intrinsics, pose or noise parameters are out of range.

    Attributes:
        field: name of the offending parameter.
        value: the value given.
        reason: what is wrong with it.
    """

    def __init__(self, field: str, value: object, reason: str) -> None:
        self.field = field
        self.value = value
        self.reason = reason
        super().__init__(f"camera parameter '{field}' = {value!r}: {reason}")

    def __reduce__(self) -> tuple[type, tuple[str, object, str]]:  # picklable across processes
        return type(self), (self.field, self.value, self.reason)


class InvalidScene(CameraError):  # noqa: N818 (style guide naming)
    """A scene element (shape, person, table) has bad geometry.

    Attributes:
        element: name of the element.
        reason: what is wrong with it.
    """

    def __init__(self, element: str, reason: str) -> None:
        self.element = element
        self.reason = reason
        super().__init__(f"scene element '{element}': {reason}")

    def __reduce__(self) -> tuple[type, tuple[str, str]]:  # picklable across processes
        return type(self), (self.element, self.reason)


class UnreachableTarget(InvalidScene):
    """A scripted reach asks the arm for a wrist position it cannot reach even when leaning.

    Attributes:
        target: the requested wrist position (m, base frame).
        distance_m: distance from the (leaning) shoulder to the target.
        reach_m: the arm's reach (upper arm + forearm).
    """

    def __init__(self, target: object, distance_m: float, reach_m: float) -> None:
        self.target = target
        self.distance_m = distance_m
        self.reach_m = reach_m
        super().__init__(
            "person",
            f"reach target {_fmt(target)} is {distance_m:.3f} m from the shoulder, "
            f"beyond the arm's reach {reach_m:.3f} m even at full lean",
        )

    def __reduce__(self) -> tuple[type, tuple[object, float, float]]:  # type: ignore[override]
        return type(self), (self.target, self.distance_m, self.reach_m)


def _fmt(v: object) -> str:
    try:
        return "(" + ", ".join(f"{float(x):.3f}" for x in v) + ")"  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        return repr(v)
