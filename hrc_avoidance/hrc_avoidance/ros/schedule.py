"""When the avoidance node steps (pure, no rclpy): a fixed-rate loop phase-locked to the models.

The command stream must be regular. The Elfin driver (like hrc_sim's sim_node) samples the
newest ``/hrc/joint_command`` at its own fixed servo rate, and each command is planned one
period T after the previous one (position steps ≤ v_max·T, velocity changes ≤ a_max·T). Two
commands in one servo period skip a set-point (a jump of up to 2·v_max·T: twice the velocity
limit); a period without one repeats a set-point (the velocity dips to 0 and back: an
acceleration spike). The earlier schedule stepped when a model arrived (single periods 0.7–1.2
T) and gave exactly that: ``hrc demo`` saw 25 servo periods without and 25 with two commands
out of 150, command intervals 25–54 ms (p1–p99), see src/hrc_bringup/README.md.

So the loop keeps the nominal period T and only nudges its phase, each period within
[1 − ε, 1 + ε]·T, until the step comes a small margin after the model's expected arrival:

* :class:`PhaseTracker` follows a nearly periodic stream of events (model arrivals; the arm's
  joint states): an alpha-beta filter on the arrival times gives the expected arrival and the
  residuals (arrival jitter). It counts as locked only while the stream runs at 1/T within
  ``rate_tolerance`` (median interval), so a camera at 15 or 60 Hz, or none, leaves the loop
  at exactly T: there is nothing to follow.
* :class:`PhaseLock` schedules the steps: the target lag after the expected arrival is the
  learned ``quantile`` of the arrival jitter plus ``margin_s``, so every model is in before
  the step that should use it (a model arriving after it waits a whole period, and if the
  next one is on time it is never used: a dropped frame). The default quantile 1.0 is the
  largest residual of the last 150 arrivals (5 s), outliers beyond 0.3 T excluded: in
  ``hrc bench graph`` 0.99 dropped 1 of 285 frames, 1.0 none, at the same latency within
  run-to-run noise (p99 19.4 vs 19.0 ms at 160×120). When
  the arm's servo ticks are known (its joint states at the same rate), a command whose
  expected publish time falls within ``servo_guard_s`` of a tick is moved just past it (a few
  ms later), so that clock jitter cannot flip it between two servo periods. Then the
  scheduled time is a deadline: a model that is in sooner is stepped on at once, or as
  soon as that servo period has begun (:meth:`PhaseLock.early_step`), so the command
  waits for the servo tick, not for the worst-case arrival of the model (``hrc bench
  graph``, 640×480, 6 + 6 interleaved runs: the wait after the model ≤ 1 ms median in 4 of
  6 runs against 7.7–14.8 ms, p99 latency 25.6–28.0 ms in 5 of 6 against 30.6–36.5 ms). A
  phase with the servo tick shortly after the models' arrival still waits for that tick:
  each servo period's command is already out (the one before), and putting the command
  before the tick would drop every model later than it (up to ~15 ms, the same as without).

The keep-out needs the servo at 1/T. Han's Robot's driver publishes joint states at its
controller's 50 Hz, ros2_control setups often at 125-250 Hz: then the servo tracker never
locks and the keep-out is off, on purpose. 30 Hz commands on a 50 Hz servo fall on three
phases of its period (0, 6.7, 13.3 ms mod 20 ms), so no single command phase keeps all of
them 3 ms from a tick; and a trajectory controller interpolates each one-point trajectory
over its ``time_from_start``, so a command that moves by one fast servo tick (4-8 ms) shifts
its segment by that tick, not by a set-point. The model lock itself does not depend on the
joint-state rate (tested at 30, 50, 125 and 250 Hz).

Camera and arm clocks that drift apart cannot both be followed: then the step follows the
camera and, each time the drift carries a servo tick across the command phase, the arm sees
one repeated or skipped set-point (at the end of the keep-out zone, not jitter-driven flicker).
"""

from __future__ import annotations

import itertools
import math
import statistics
from collections import deque
from dataclasses import dataclass, field

import numpy as np

__all__ = ["PhaseLock", "PhaseTracker", "model_is_fresh"]


def model_is_fresh(age_s: float, period_s: float, max_age_s: float) -> bool:
    """True when the model stays within ``max_age_s`` over the period its command runs."""
    return math.isfinite(age_s) and age_s + period_s <= max_age_s


@dataclass
class PhaseTracker:
    """Expected arrival times of a nearly periodic event stream (alpha-beta filter, times in s).

    Attributes:
        period_s: nominal period T of the stream.
        rate_tolerance: locked only while the median interval is within this fraction of T.
        alpha: phase gain of the filter (per event).
        beta: period gain of the filter (per event).
        window: residuals kept for the jitter quantile.
        min_events: filtered events needed before the tracker counts as locked.
        stale_periods: no event for this many periods → unlocked (the stream stopped).
        gate: a residual beyond this fraction of T is an outlier (not filtered); three in a
            row restart the filter at the new phase.
    """

    period_s: float
    rate_tolerance: float = 0.01
    alpha: float = 0.15
    beta: float = 0.01
    window: int = 150
    min_events: int = 8
    stale_periods: float = 3.0
    gate: float = 0.3
    _last: float = field(default=-math.inf, init=False, repr=False)
    _phase: float = field(default=math.nan, init=False, repr=False)
    _period: float = field(default=math.nan, init=False, repr=False)
    _events: int = field(default=0, init=False, repr=False)
    _outliers: int = field(default=0, init=False, repr=False)
    _near: bool = field(default=False, init=False, repr=False)
    _matched: bool = field(default=False, init=False, repr=False)
    _times: deque[float] = field(default_factory=lambda: deque(maxlen=31), init=False,
                                 repr=False)  # fmt: skip
    _residuals: deque[float] = field(default_factory=deque, init=False, repr=False)

    def __post_init__(self) -> None:
        if not (self.period_s > 0 and 0 < self.rate_tolerance < 0.5):
            raise ValueError(
                f"need period > 0 and 0 < rate_tolerance < 0.5, got {self.period_s}, "
                f"{self.rate_tolerance}"
            )
        self._residuals = deque(maxlen=self.window)

    def update(self, t: float) -> None:
        """An event arrived at ``t``."""
        if t - self._last > self.stale_periods * self.period_s:
            self._times.clear()  # the stream (re)starts: forget its old rate
        self._times.append(t)
        self._last = t
        self._near, self._matched = self._near_period(), self._rate_matched()
        if self._events == 0 or not self._near:
            self._restart(t)
            return
        k = round((t - self._phase) / self._period)
        pred = self._phase + k * self._period
        r = t - pred
        if k < 1 or abs(r) > self.gate * self.period_s:
            self._outliers += 1
            if self._outliers >= 3:  # the phase moved for good (a camera restart): follow it
                self._restart(t)
            return
        self._outliers = 0
        self._phase = pred + self.alpha * r
        lo, hi = (
            (1 - self.rate_tolerance) * self.period_s,
            (1 + self.rate_tolerance) * self.period_s,
        )
        self._period = float(np.clip(self._period + self.beta * r / k, lo, hi))
        self._residuals.append(r)
        self._events += 1

    def _restart(self, t: float) -> None:
        self._phase, self._period, self._events, self._outliers = t, self.period_s, 1, 0
        self._residuals.clear()

    def _near_period(self) -> bool:
        """Coarse: the median interval is within 20 % of T (not 15 or 60 Hz for T = 1/30 s)."""
        if len(self._times) < 5:
            return False
        t = self._times
        dt = [t[i + 1] - t[i] for i in range(len(t) - 1)]
        return abs(statistics.median(dt) / self.period_s - 1.0) <= 0.2

    def rate_matched(self) -> bool:
        """The stream runs at 1/T within ``rate_tolerance`` (over its recent events)."""
        return self._matched

    def _rate_matched(self) -> bool:
        """Whether the stream runs at 1/T.

        The rate is the median, over pairs of events half the window apart, of their time
        difference over the whole periods between them (each interval rounded to periods, so
        a dropped frame counts as two and a duplicate as none): a single interval is blurred
        by the arrival jitter (±4 ms is ±12 % of T), and one odd early interval (the first
        frames of a replay came 8 ms apart) would bias a plain span.
        """
        if not self._near:
            return False
        # Plain Python (statistics): the whole loop costs 90 µs per period vs 190 µs with numpy
        # medians of these ~30 numbers.
        t = list(self._times)
        idx = [0]
        for a, b in itertools.pairwise(t):
            idx.append(idx[-1] + round((b - a) / self.period_s))
        h = max(len(t) // 2, 2)
        rates = [(t[i + h] - t[i]) / (idx[i + h] - idx[i])
                 for i in range(len(t) - h) if idx[i + h] > idx[i]]  # fmt: skip
        if not rates:
            return False
        return abs(statistics.median(rates) / self.period_s - 1.0) <= self.rate_tolerance

    def locked(self, now: float) -> bool:
        """Events arrive at 1/T, recently, and the filter has settled."""
        return (
            now - self._last <= self.stale_periods * self.period_s
            and self.rate_matched()
            and self._events >= self.min_events
        )

    @property
    def last_s(self) -> float:
        """Time of the newest event (−inf before any)."""
        return self._last

    def expected(self, t: float) -> float:
        """The expected event time nearest to ``t`` (meaningful when locked)."""
        return self._phase + round((t - self._phase) / self._period) * self._period

    def jitter_quantile(self, q: float, default: float) -> float:
        """The ``q`` quantile of the arrival residuals (s), ``default`` before 20 of them."""
        if len(self._residuals) < 20:
            return default
        return float(np.quantile(np.asarray(self._residuals), q))


@dataclass
class PhaseLock:
    """Step times of a loop at period T phase-locked to model arrivals (times in s).

    Call :meth:`on_model` when a model arrives, :meth:`on_servo` when the arm's joint state
    arrives, :meth:`step` at each step (it returns the delay to the next one) and
    :meth:`published` when that step's command went out.

    Attributes:
        period_s: nominal control period T.
        max_adjust: ε: each period stays within [1 − ε, 1 + ε]·T (0: a plain timer).
        margin_s: lag after the learned jitter quantile of the model arrivals.
        quantile: the arrival-jitter quantile the step waits for (0.5: the mean arrival).
        servo_guard_s: keep a command's publish time this far from the arm's servo ticks
            (0: off).
        gain: fraction of the phase error corrected per period (before the ε clamp).
        rate_tolerance: model/servo streams count as "at 1/T" within this fraction.
        default_jitter_s: the jitter quantile assumed before enough arrivals were seen. High on
            purpose: the learned lag then mostly shrinks, and a shrinking lag never carries a
            command across a servo tick (a pushed one stays at the zone's far edge), while a
            growing one can (measured: a lag learned up from 4 ms crossed once in hrc demo).
        hysteresis_s: a command moved past a servo tick stays there until its unmoved
            publish time is this much earlier than the keep-out zone.
        early: with the servo ticks known, step as soon as the model is in (within the
            servo period the scheduled command falls in): :meth:`early_step`.
    """

    period_s: float
    max_adjust: float = 0.04
    margin_s: float = 0.0015
    quantile: float = 1.0
    servo_guard_s: float = 0.003
    gain: float = 0.5
    rate_tolerance: float = 0.01
    default_jitter_s: float = 0.008
    hysteresis_s: float = 0.004
    early: bool = True
    models: PhaseTracker = field(init=False, repr=False)
    servo: PhaseTracker = field(init=False, repr=False)
    next_due: float = field(default=math.nan, init=False)
    last_step: float = field(default=math.nan, init=False)
    locked: bool = field(default=False, init=False)
    _pushed: bool = field(default=False, init=False, repr=False)
    _last_pub: float = field(default=-math.inf, init=False, repr=False)
    _waiting: float = field(default=math.nan, init=False, repr=False)  # unused model's arrival
    _lag: float = field(default=math.nan, init=False, repr=False)
    _delays: deque[float] = field(default_factory=lambda: deque(maxlen=30), init=False,
                                  repr=False)  # fmt: skip

    def __post_init__(self) -> None:
        problems = [
            name
            for name, ok in (
                ("period_s > 0", self.period_s > 0),
                ("0 <= max_adjust <= 0.2", 0 <= self.max_adjust <= 0.2),
                ("0 <= margin_s < T/2", 0 <= self.margin_s < self.period_s / 2),
                ("0.5 <= quantile <= 1", 0.5 <= self.quantile <= 1),
                ("0 <= servo_guard_s < T/4", 0 <= self.servo_guard_s < self.period_s / 4),
                ("0 < gain <= 1", 0 < self.gain <= 1),
            )
            if not ok
        ]
        if problems:
            got = (f"period_s={self.period_s}, max_adjust={self.max_adjust}, margin_s="
                   f"{self.margin_s}, quantile={self.quantile}, servo_guard_s="
                   f"{self.servo_guard_s}, gain={self.gain}")  # fmt: skip
            raise ValueError(f"PhaseLock needs {', '.join(problems)}; got {got}")
        self.models = PhaseTracker(self.period_s, self.rate_tolerance)
        self.servo = PhaseTracker(self.period_s, self.rate_tolerance)

    def on_model(self, t: float) -> None:
        """A human model arrived at ``t``."""
        self.models.update(t)
        self._waiting = t

    def on_servo(self, t: float) -> None:
        """A joint state of the arm (one per servo tick) arrived at ``t``."""
        self.servo.update(t)

    def early_step(self, now: float) -> float:
        """When to step for the newest model (call on a model and on a joint state): ≥ now or inf.

        The scheduled step waits for the model's worst-case arrival (the lag). With the
        arm's servo ticks known (``servo_guard_s`` > 0 and the servo locked) a model that
        is in sooner need not wait: the step runs now, or once the servo period the
        scheduled command would be published in has begun (``servo_guard_s`` after its
        tick, or once that tick's joint state is in), so each servo tick still gets exactly
        one new command. inf: keep the
        schedule (no known servo, the step already ran this servo period, or nothing
        gained, or the model is not the one the scheduled step waits for). Without known servo ticks (a driver's joint states at 50-1000 Hz) the
        command intervals stay the phase lock's, as a trajectory controller wants them.
        """
        T = self.period_s
        if not self._early_on(now):
            return math.inf
        fire = self.fire_time(now)
        if not (math.isfinite(self.next_due) and now < fire):
            return math.inf
        # Only for the step that waits for this model: its expected arrival + the lag. A model
        # later than its own step is not brought to the next one (that step's model may be
        # on time), else every step could run a period early with the model before it.
        arrived = self._waiting
        if not (math.isfinite(arrived) and self.models.locked(now) and math.isfinite(self._lag)):
            return math.inf  # no model waiting for a step
        if abs(self.next_due - (self.models.expected(arrived) + self._lag)) >= 0.5 * T:
            return math.inf
        prev = self._servo_tick_before_scheduled()
        # Its servo period has begun once that tick's joint state is in (the servo reads its
        # command before it reports; a real arm's driver likewise); until then, g past it.
        seen = self.servo.last_s >= prev - 0.5 * self.servo_guard_s
        start = now if seen else prev + self.servo_guard_s
        if self._last_pub >= prev - self.servo_guard_s:
            return math.inf  # the last command may be this servo period's (a slow step)
        t = max(now, start)
        return t if t < fire else math.inf

    def _early_on(self, now: float) -> bool:
        """Early steps apply: asked for, with the keep-out on and the servo ticks known."""
        return self.early and self.servo_guard_s > 0 and self.servo.locked(now)

    def _servo_tick_before_scheduled(self) -> float:
        """The servo tick before the scheduled step's publish (``next_due`` + median delay)."""
        pub = self.next_due + (statistics.median(self._delays) if self._delays else 0.0)
        tick = self.servo.expected(pub)
        return tick if tick <= pub else tick - self.period_s

    def published(self, t: float) -> None:
        """The command of the last step was published at ``t``."""
        if math.isfinite(self.last_step) and t >= self.last_step:
            self._delays.append(t - self.last_step)
        self._last_pub = t

    def lag_s(self) -> float:
        """Target time from the model's expected arrival to the step (smoothed per step)."""
        q = self.models.jitter_quantile(self.quantile, self.default_jitter_s)
        lag = float(np.clip(q, 0.0, self.period_s / 2 - self.margin_s)) + self.margin_s
        # A window quantile jumps when an extreme arrival leaves the window: follow it slowly.
        self._lag = lag if math.isnan(self._lag) else self._lag + 0.05 * (lag - self._lag)
        return self._lag

    def step(self, now: float) -> float:
        """A step runs at ``now``; returns the delay (s) until the next step."""
        T = self.period_s
        # The grid, not the callback time, carries the phase (callback latency does not add
        # up); a tick late by over T/2 (a stalled executor) restarts the grid at ``now``.
        base = now if not now - self.next_due <= 0.5 * T else self.next_due
        self.last_step = now
        self._waiting = math.nan  # the newest model is used
        nominal = base + T
        target = nominal
        self.locked = self.models.locked(now)
        if self.locked:
            lag = self.lag_s()
            target = self.models.expected(nominal - lag) + lag
        if self.servo_guard_s > 0 and self.servo.locked(now):
            target = self._keep_out(target)
        limit = self.max_adjust * T
        self.next_due = nominal + float(np.clip(self.gain * (target - nominal), -limit, limit))
        return max(self.fire_time(now) - now, 0.0)

    def stale_timer(self, now: float) -> bool:
        """True for a timer callback well before :meth:`fire_time` soon after a step.

        An early step re-arms the timer, but a timer event the executor had already queued
        still arrives: stepping on it would put a second command in this servo period and
        move the grid a whole period on (the next period then gets none).
        """
        T = self.period_s
        if not (math.isfinite(self.last_step) and now - self.last_step < 0.5 * T):
            return False
        return now < self.fire_time(now) - 0.002

    def fire_time(self, now: float) -> float:
        """When the next step runs if its model is not in sooner (≥ ``next_due``).

        With early steps (:meth:`early_step`) the phase-locked time matters only for a late
        model, so the step waits for it as long as its command still goes out before the
        servo tick it is due for (2 ``servo_guard_s`` before it, with the slowest recent step
        time), at most T/4: a model later than the phase lock's lag is used, not dropped,
        unless it would miss that tick too. Otherwise ``next_due``.
        """
        T = self.period_s
        if not (self._early_on(now) and self.models.locked(now) and self._delays):
            return self.next_due
        nxt = self._servo_tick_before_scheduled() + T  # the tick this command is due for
        # 2 g before that tick: a command sent later could count as the next period's and
        # hold back the next model's early step (every step would then come here)
        latest = nxt - 2.0 * self.servo_guard_s - max(self._delays)
        # at most T/4 late: past T/2 (with the timer's own lateness) step() would take it
        # for a stalled executor and restart the grid at that late step
        return max(self.next_due, min(latest, self.next_due + 0.25 * T))

    def _keep_out(self, target: float) -> float:
        """Move ``target`` so its command is published ``servo_guard_s`` past a servo tick."""
        delay = statistics.median(self._delays) if self._delays else 0.0
        pub = target + delay
        tick = self.servo.expected(pub)
        g = self.servo_guard_s
        lo = tick - g - (self.hysteresis_s if self._pushed else 0.0)
        self._pushed = lo < pub < tick + g
        return target + (tick + g - pub) if self._pushed else target
