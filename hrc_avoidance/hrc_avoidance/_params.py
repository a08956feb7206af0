"""One check for every controller's ``from_mapping``: unknown parameter names are errors."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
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
