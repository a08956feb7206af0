"""The checks every parameter record shares: unknown names, numbers, on/off mappings."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Mapping
from typing import Any

from hrc_avoidance.errors import InvalidParameter

#: Keys the runner passes beside a controller's own parameters (not dataclass fields).
PASSTHROUGH = frozenset({"joint_limits"})


def known_kwargs(
    cls: type,
    raw: Mapping[str, Any] | None,
    what: str,
    error: Callable[[str, Any, str], Exception] = InvalidParameter,
) -> dict[str, Any]:
    """``raw`` without the pass-through keys; raises ``error`` naming the first unknown key."""
    raw = {k: v for k, v in dict(raw or {}).items() if k not in PASSTHROUGH}
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(raw) - known)
    if unknown:
        name = unknown[0]
        raise error(name, raw[name], f"unknown {what} parameter; known: {sorted(known)}")
    return raw


def check_numbers(
    obj: Any,
    names: Iterable[str],
    *,
    prefix: str = "",
    positive: Iterable[str] = (),
    coerce: bool = True,
) -> None:
    """Each field ``names`` of the (frozen) dataclass ``obj`` a finite number ≥ 0.

    ``positive`` fields must be > 0; booleans are not numbers. ``coerce`` stores each as a
    float. Errors name the field as ``prefix + name``.
    """
    pos = frozenset(positive)
    for name in names:
        v = getattr(obj, name)
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise InvalidParameter(prefix + name, v, "must be a finite number")
        if v < 0 or (name in pos and v == 0):
            raise InvalidParameter(
                prefix + name, v, "must be > 0" if name in pos else "must be ≥ 0"
            )
        if coerce:
            object.__setattr__(obj, name, float(v))


def switchable(cls: type, raw: Mapping[str, Any] | bool | None, what: str) -> Any:
    """``cls`` from ``None`` (defaults), ``true``/``false`` (``enabled``) or a mapping."""
    if raw is None:
        return cls()
    if isinstance(raw, bool):
        return cls(enabled=raw)
    return cls(**known_kwargs(cls, dict(raw), what))
