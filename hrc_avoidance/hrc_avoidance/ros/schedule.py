"""When the avoidance node steps (pure, no rclpy): synced to the human model's arrival.

A free-running 30 Hz timer beside a 30 Hz camera leaves each model waiting for the next step
by a phase that is random per run and nearly constant within it (measured 0–33 ms; 12.7 ms in
one run with camera → command 25.5 ms median). Stepping when the model arrives removes that
wait (camera → command 13 ms median in the same graph, hrc bench graph). The rate stays the
camera's: a model triggers a step once ``min_frac·T`` has passed since the last; without one
the next step comes ``max_frac·T`` after the last (one late model), then every T.

Measured (hrc demo, 2 loaded cores): model arrivals jitter ±4 ms (perception compute), so a
[0.9, 1.1]·T window made 1 model in 4 wait up to a period; [0.7, 1.2]·T lets arrivals lead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["ModelSync", "model_is_fresh"]


def model_is_fresh(age_s: float, period_s: float, max_age_s: float) -> bool:
    """True when the model stays within ``max_age_s`` over the period its command runs."""
    return math.isfinite(age_s) and age_s + period_s <= max_age_s


@dataclass
class ModelSync:
    """Step times for a loop of period ``period_s`` led by model arrivals (times in s).

    Attributes:
        period_s: nominal control period T.
        min_frac: a model triggers a step once this many periods passed since the last one.
        max_frac: the first step without a new model comes this many periods after the last.
        enabled: False gives a plain timer (every T, models never trigger).
    """

    period_s: float
    min_frac: float = 0.7
    max_frac: float = 1.2
    enabled: bool = True
    last_step: float = -math.inf
    last_model: float = -math.inf

    def __post_init__(self) -> None:
        if not (self.period_s > 0 and 0 < self.min_frac <= 1.0 <= self.max_frac):
            raise ValueError(
                f"need period > 0 and 0 < min_frac <= 1 <= max_frac, got {self.period_s}, "
                f"{self.min_frac}, {self.max_frac}"
            )

    def on_model(self, now: float) -> bool:
        """A model arrived at ``now``: step now?"""
        self.last_model = now
        return self.enabled and now - self.last_step >= self.min_frac * self.period_s

    def on_timer(self, now: float) -> bool:
        """The timer fired at ``now``: step now?"""
        return not self.enabled or now - self.last_step >= self.min_frac * self.period_s

    def stepped(self, now: float) -> float:
        """Record a step at ``now``; returns the timer period (s) until the next one."""
        self.last_step = now
        # A model within the last ~period: the next one should lead this step (once).
        if self.enabled and now - self.last_model < 0.5 * (1.0 + self.max_frac) * self.period_s:
            return self.max_frac * self.period_s
        return self.period_s
