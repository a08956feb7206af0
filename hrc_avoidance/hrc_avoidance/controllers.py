"""Controller registry: ``make_controller(name, robot, params)`` for the runner, CLI and nodes.

Add a controller with :func:`register_controller` (NMPC registers ``"nmpc"`` here). A
factory takes ``(robot, params, period, delay_samples)`` and returns a
:class:`~hrc_avoidance.interface.Controller`; ``params`` is the scenario's mapping for that
controller and the factory validates it. The runner adds ``params["joint_limits"]`` (an
object with ``lower``, ``upper``, ``velocity``, ``acceleration`` arrays: the arm's limits),
which a factory should use instead of ``robot.limits`` when present.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from hrc_avoidance.errors import UnknownController
from hrc_avoidance.interface import Controller

__all__ = ["Factory", "available_controllers", "make_controller", "register_controller"]

Factory = Callable[[Any, Mapping[str, Any], float, int], Controller]
_FACTORIES: dict[str, Factory] = {}


def register_controller(name: str, factory: Factory) -> None:
    """Register ``factory`` under ``name`` (replacing an earlier one)."""
    _FACTORIES[name] = factory


def _with_recovery(
    make: Callable[[Mapping[str, Any]], Controller],
    robot: Any,
    params: Mapping[str, Any],
    defaults: Mapping[str, Any] | None = None,
) -> Controller:
    """``make(params without "recovery")`` wrapped in :class:`GoalRecovery` unless disabled.

    ``defaults``: this controller's recovery values under the scenario's ``recovery`` mapping.
    """
    from hrc_avoidance.recovery import GoalRecovery, RecoveryParams

    rest = dict(params)
    raw = rest.pop("recovery", None)
    if defaults and raw is not False:
        raw = {**defaults, **(raw if isinstance(raw, Mapping) else {})}
    rec = RecoveryParams.from_mapping(raw)
    ctrl = make(rest)
    if not rec.enabled:
        return ctrl
    return GoalRecovery(ctrl, robot, rec, joint_limits=params.get("joint_limits"))


def _clikfr_plain(robot: Any, params: Mapping[str, Any], period: float, delay: int) -> Any:
    from hrc_avoidance.clikfr import CLIKFR, CLIKFRParams

    return CLIKFR(
        robot,
        CLIKFRParams.from_mapping(params),
        period=period,
        delay_samples=delay,
        joint_limits=params.get("joint_limits"),
    )


def _pop_guard(rest: dict[str, Any], default: bool = True) -> Any:
    """Pop ``guard`` from ``rest``: its GuardParams, or None when the guard is off.

    The Smith predictor's filter is state a rollout would advance: with measured feedback
    the guard is off unless asked for (then PredictiveGuard refuses it).
    """
    from hrc_avoidance.guard import GuardParams

    raw = rest.pop("guard", None)
    gp = GuardParams.from_mapping(raw if raw is not None else default)
    if not gp.enabled or (raw is None and rest.get("measured_feedback") is True):
        return None
    return gp


def _guarded(robot: Any, params: Mapping[str, Any], period: float, delay: int) -> Any:
    """Plain CLIKFR, or CLIKFR behaviours under a PredictiveGuard when ``guard`` enables it."""
    from hrc_avoidance.guard import PredictiveGuard

    rest = dict(params)
    gp = _pop_guard(rest)
    if gp is None:
        return _clikfr_plain(robot, rest, period, delay)
    return PredictiveGuard(
        lambda over: _clikfr_plain(robot, {**rest, **over}, period, delay),
        robot,
        gp,
        joint_limits=params.get("joint_limits"),
        delay_samples=delay,
    )


def _clikfr(robot: Any, params: Mapping[str, Any], period: float, delay: int) -> Controller:
    from hrc_avoidance.recovery import CLIKFR_RECOVERY

    return _with_recovery(
        lambda p: _guarded(robot, p, period, delay), robot, params, CLIKFR_RECOVERY
    )


def _clikfr_thesis(robot: Any, params: Mapping[str, Any], period: float, delay: int) -> Controller:
    from hrc_avoidance.clikfr.params import THESIS_PRESET

    # The thesis's method has no recovery (its torso run was "stopped manually").
    ctrl = _clikfr_plain(robot, {**THESIS_PRESET, **params}, period, delay)
    ctrl.name = "clikfr_thesis"
    return ctrl  # type: ignore[no-any-return]


def _none(robot: Any, params: Mapping[str, Any], period: float, delay: int) -> Controller:
    from hrc_avoidance.tracking import TrackingController, TrackingParams

    return TrackingController(
        robot,
        TrackingParams.from_mapping(params),
        period=period,
        delay_samples=delay,
        joint_limits=params.get("joint_limits"),
    )


def _nmpc_guarded(robot: Any, params: Mapping[str, Any], period: float, delay: int) -> Any:
    """The NMPC, under a PredictiveGuard with CLIKFR behaviours when ``guard`` enables it."""
    from hrc_avoidance.guard import PredictiveGuard
    from hrc_avoidance.nmpc import make_nmpc

    rest = dict(params)
    gp = _pop_guard(rest, NMPC_GUARD_DEFAULT)
    if gp is None:
        return make_nmpc(robot, rest, period, delay)
    lim = params.get("joint_limits")
    return PredictiveGuard(
        lambda over: _clikfr_plain(robot, {"joint_limits": lim, **over}, period, delay),
        robot,
        gp,
        joint_limits=lim,
        delay_samples=delay,
        primary=make_nmpc(robot, rest, period, delay),
    )


#: Whether the NMPC runs under the guard when its parameters do not say.
NMPC_GUARD_DEFAULT = True


def _nmpc(robot: Any, params: Mapping[str, Any], period: float, delay: int) -> Controller:
    return _with_recovery(lambda p: _nmpc_guarded(robot, p, period, delay), robot, params)


register_controller("clikfr", _clikfr)
register_controller("clikfr_thesis", _clikfr_thesis)
register_controller("none", _none)
register_controller("nmpc", _nmpc)


def available_controllers() -> list[str]:
    """Names :func:`make_controller` accepts (``nmpc`` once hrc_avoidance.nmpc exists)."""
    names = set(_FACTORIES)
    try:
        import importlib.util

        if importlib.util.find_spec("hrc_avoidance.nmpc") is not None:
            names.add("nmpc")
    except (ImportError, ValueError):
        pass
    return sorted(names)


def make_controller(
    name: str,
    robot: Any,
    params: Mapping[str, Any] | None = None,
    *,
    period: float = 1.0 / 30.0,
    delay_samples: int = 0,
) -> Controller:
    """Build the controller registered as ``name`` for ``robot``."""
    if name == "nmpc" and name not in _FACTORIES and "nmpc" in available_controllers():
        register_controller("nmpc", _nmpc)
    if name not in _FACTORIES:
        raise UnknownController(name, available_controllers())
    return _FACTORIES[name](robot, dict(params or {}), period, delay_samples)
