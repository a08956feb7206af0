"""perception_node's watchdog: frames arriving but no models, or no frames while a camera is there.

Pure logic (no rclpy): :func:`check` turns the node's last-frame / last-model times into a
verdict; the node logs it and recovers (see :class:`hrc_perception.ros.perception_node.PerceptionNode`):

* ``NO_MODELS``: frame callbacks run but none produced a model for ``timeout_s`` (every frame
  stale, dropped or failing). Checked on an executor timer; the node logs an error and
  re-creates its camera subscription (drops whatever queued there).
* ``STALLED``: a camera publisher is matched and frames were coming, but no frame callback ran
  for ``stall_s``. This is how the stall of issue 13 looked from inside (the executor busy with
  something else, the subscription never served); it is checked from a plain thread, since the
  executor's own timers may be stuck behind the same backlog. The node logs an error and,
  with ``stall_exit``, ends its process with :data:`EXIT_STALLED` so the launcher (``respawn``)
  starts it again. A camera that stops publishing while its publisher stays up looks the same;
  the arm is braked on stale models either way.
"""

from __future__ import annotations

from enum import Enum
from typing import NamedTuple

__all__ = ["BUSY_LIMIT_S", "EXIT_STALLED", "Verdict", "WatchState", "check"]

EXIT_STALLED = 75  # EX_TEMPFAIL: try again (the launcher's respawn does)


class Verdict(Enum):
    """What the watchdog saw."""

    OK = "ok"
    NO_MODELS = "no_models"
    STALLED = "stalled"


class WatchState(NamedTuple):
    """Times (s, one monotonic clock) the node keeps for its watchdog; -inf = never."""

    started: float
    last_frame: float  # last camera callback of any outcome (fresh, stale, dropped)
    last_model: float  # last model published
    frames: int  # camera callbacks so far
    publishers: int  # camera publishers matched now
    busy_since: float | None = None  # a camera callback started then and has not returned


#: A camera callback that runs this long is a stall too (the first frame compiles the numba
#: kernels: seconds on a loaded machine, and no other frame is handled meanwhile).
BUSY_LIMIT_S = 30.0


def check(s: WatchState, now: float, timeout_s: float, stall_s: float) -> tuple[Verdict, float]:
    """The verdict at ``now`` and how long its condition has lasted (s).

    Args:
        s: the node's watch state.
        now: the current time on the same clock.
        timeout_s: frames but no model for longer than this: ``NO_MODELS``.
        stall_s: a matched camera that was sending, silent for longer than this: ``STALLED``.
    """
    since_frame = now - s.last_frame
    since_model = now - max(s.last_model, s.started)
    if s.busy_since is not None:  # inside our own callback: not a starved subscription
        busy = now - s.busy_since
        return (Verdict.STALLED, busy) if busy > max(BUSY_LIMIT_S, stall_s) else (Verdict.OK, 0.0)
    if s.frames > 0 and s.publishers > 0 and since_frame > stall_s:
        return Verdict.STALLED, since_frame
    if s.frames > 0 and since_frame <= timeout_s and since_model > timeout_s:
        return Verdict.NO_MODELS, since_model
    return Verdict.OK, 0.0
