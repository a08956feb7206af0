"""The avoidance node's parameter table (declared, described and validated by declare_params)."""

from __future__ import annotations

from typing import Any

import numpy as np
import yaml
from hrc_ros.errors import ParameterError
from hrc_ros.params import Param, in_range, one_of, positive

from hrc_avoidance.controllers import available_controllers
from hrc_avoidance.shield import PERCEIVED_NEW_TRACK_S, ShieldMode

__all__ = ["PARAMS"]


def _poses(v: Any) -> str | None:
    ok = isinstance(v, list) and len(v) >= 6 and len(v) % 6 == 0 and np.isfinite(v).all()
    return None if ok else f"must be 6k finite numbers [x, y, z, roll, pitch, yaw]..., got {v!r}"


PARAMS = (
    Param("robot", "elfin5", "Robot model name or file.", read_only=True),
    Param("controller", "clikfr", "Controller: " + ", ".join(available_controllers()),
          lambda v: one_of(*available_controllers())(v), read_only=True),
    Param("controller_config", "", "Optional YAML mapping of controller parameters.", read_only=True),
    Param("shield", "tracked", "Safety shield: off, tracked or worst_case (hrc_avoidance/SHIELD.md).",
          one_of(*(m.value for m in ShieldMode)), read_only=True),
    Param("shield_new_track_s", PERCEIVED_NEW_TRACK_S, "tracked: a sphere whose track is younger "
          "than this (s) grows at the worst-case speed (perception's new tracks start at 0 m/s).",
          in_range(0.0, 2.0), read_only=True),
    Param("rate_hz", 30.0, "Control rate (Hz).", in_range(1.0, 500.0), read_only=True),
    Param("delay_samples", 0, "Command delay of the arm in periods (τ_d).", read_only=True),
    Param("poses", [0.4, 0.1, 0.3, np.pi, 0.0, np.pi / 2], "Task poses, 6 per pose "
          "[x, y, z (m), roll, pitch, yaw (rad)] in the base frame, visited in turn.", _poses,
          read_only=True),
    Param("cycle", False, "Start again at the first pose after the last one.", read_only=True),
    Param("duration", 4.0, "Reference duration (s) of each move.", positive, read_only=True),
    Param("tolerance_position", 0.005, "Goal reached below this tool position error (m).", positive, read_only=True),
    Param("tolerance_orientation", 0.05, "… and this orientation error (rad).", positive, read_only=True),
    Param("max_model_age", 0.1, "Brake when the human model would be older than this (s) "
          "before the next step.", positive, read_only=True),
    Param("joint_state_timeout", 0.1, "Brake when joint states are older than this (s).", positive, read_only=True),
    Param("future_skew", 0.05, "Stamps up to this far (s) in the future are accepted.", in_range(0.0, 1.0), read_only=True),
    Param("max_sphere_speed", 3.0, "Drop models with a faster sphere (m/s).", positive, read_only=True),
    Param("max_spheres", 64, "Drop models with more spheres (checked before decoding).", positive, read_only=True),
    Param("sync_max_adjust", 0.04, "ε: the period may change by this fraction per step to "
          "phase-lock the loop to the model arrivals (0: a free-running 1/rate_hz timer).",
          in_range(0.0, 0.2), read_only=True),
    Param("sync_margin", 0.0015, "Step this long (s) after the learned sync_quantile of the "
          "model arrivals.", in_range(0.0, 0.015), read_only=True),
    Param("sync_quantile", 1.0, "Quantile of the model arrival jitter the step waits for.",
          in_range(0.5, 1.0), read_only=True),
    Param("servo_guard", 0.003, "Keep each command this far (s) from the arm's servo ticks "
          "(seen as /joint_states at rate_hz; 0: off).", in_range(0.0, 0.008), read_only=True),
    Param("sync_early", True, "With the servo ticks known (servo_guard > 0, /joint_states "
          "at rate_hz): step as soon as the model is in, within the servo period the "
          "scheduled command falls in.", read_only=True),
    Param("exit_after_goal", -1.0, "End the node this many seconds after the final goal is "
          "reached (< 0: never; the demo uses it to end the run).", read_only=True),
)  # fmt: skip


def load_controller_config(path: str) -> dict[str, Any]:
    """The ``controller_config`` YAML mapping ({} when no file is given); ParameterError if bad."""
    if not path:
        return {}
    try:
        with open(path) as f:
            cfg = yaml.safe_load(f) or {}
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        reason = str(exc).replace("\n", " ")
        raise ParameterError("avoidance_node", [f"controller_config: {reason}"]) from None
    if not isinstance(cfg, dict):
        raise ParameterError("avoidance_node", ["controller_config: must hold a mapping"])
    return cfg
