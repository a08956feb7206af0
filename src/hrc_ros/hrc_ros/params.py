"""Declared, described and validated node parameters, one table per node (used by every hrc node).

Each node lists :class:`Param` specs; :func:`declare_params` declares them with their
description, validates the values the node starts with (params file, ``-p``), and installs
an ``add_on_set_parameters_callback`` that refuses out-of-range changes at run time.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from hrc_ros.errors import ParameterError

__all__ = ["Param", "declare_params", "finite", "in_range", "one_of", "positive", "string_list"]

Check = Callable[[Any], str | None]  # returns the reason a value is bad, or None


@dataclass(frozen=True)
class Param:
    """One node parameter: name, default, description, optional check, read-only at run time."""

    name: str
    default: Any
    description: str
    check: Check | None = None
    read_only: bool = False


def positive(v: Any) -> str | None:
    """Check: a finite number > 0."""
    ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v > 0
    return None if ok else f"must be a finite number > 0, got {v!r}"


def finite(v: Any) -> str | None:
    """Check: a finite number."""
    ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
    return None if ok else f"must be a finite number, got {v!r}"


def in_range(lo: float, hi: float) -> Check:
    """Check: a number in [lo, hi]."""

    def check(v: Any) -> str | None:
        bad = finite(v)
        return bad or (None if lo <= v <= hi else f"must be in [{lo}, {hi}], got {v!r}")

    return check


def one_of(*choices: str) -> Check:
    """Check: one of the given strings."""
    return lambda v: None if v in choices else f"must be one of {list(choices)}, got {v!r}"


def string_list(v: Any) -> str | None:
    """Check: a list of strings (an empty list is fine)."""
    ok = isinstance(v, list | tuple) and all(isinstance(s, str) for s in v)
    return None if ok else f"must be a list of strings, got {v!r}"


def declare_params(node: Node, specs: Sequence[Param]) -> dict[str, Any]:
    """Declare ``specs`` on ``node`` and return their validated start values.

    Raises:
        ParameterError: a start value fails its check (all failures are listed).
    """
    by_name = {s.name: s for s in specs}
    for s in specs:
        # Declared dynamically typed so a value of the wrong type (``-p shield:=off`` is a YAML
        # bool, ``-p max_age:=1`` an int) reaches the checks below and ends in a one-line
        # ParameterError, not in rclpy's InvalidParameterTypeException traceback.
        node.declare_parameter(
            s.name,
            list(s.default) if isinstance(s.default, list | tuple) else s.default,
            ParameterDescriptor(description=s.description, read_only=s.read_only,
                                dynamic_typing=True),
        )  # fmt: skip
    values = {s.name: _typed(s, _plain(node.get_parameter(s.name).value)) for s in specs}
    problems = [f"{s.name}: {why}" for s in specs if (why := _why(s, values[s.name])) is not None]
    if problems:
        raise ParameterError(node.get_name(), problems)

    def on_set(params: list[Parameter]) -> SetParametersResult:
        for p in params:
            s = by_name.get(p.name)
            why = _why(s, _typed(s, _plain(p.value))) if s is not None else None
            if why is not None:
                return SetParametersResult(successful=False, reason=f"{p.name}: {why}")
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    return values


def _typed(s: Param, v: Any) -> Any:
    """An int given for a float parameter is that float (``-p rate:=2`` means 2.0)."""
    if isinstance(s.default, float) and isinstance(v, int) and not isinstance(v, bool):
        return float(v)
    return v


def _why(s: Param, v: Any) -> str | None:
    """Why ``v`` is not a value of ``s`` (its default's type, then its check), or None."""
    kind = type(s.default)
    if kind in (bool, int, float, str) and type(v) is not kind:
        hint = (" (YAML reads off/on/yes/no/true/false as booleans: quote it, e.g. "
                f"-p {s.name}:=\"'off'\")" if kind is str and isinstance(v, bool) else "")  # fmt: skip
        return f"must be of type {kind.__name__}, got {v!r}{hint}"
    return s.check(v) if s.check else None


def _plain(v: Any) -> Any:
    """Parameter arrays arrive as array.array / tuples: hand out lists."""
    return list(v) if isinstance(v, list | tuple) or type(v).__name__ == "array" else v
