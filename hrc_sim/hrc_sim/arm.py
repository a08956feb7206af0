"""Simulated arm with command delay and command limits (thesis 3.20–3.23, 4.57–4.59).

The arm takes one joint-position command per period. Before a command is applied it is
limited (4.57–4.59), in this order:

1. position: ``q_c ← clip(q_c, lower, upper)`` (4.57);
2. velocity: ``v = (q_c − q_prev)/T`` clipped to ``±v_max`` and to the *braking bound*, the
   largest speed toward a position limit from which the joint can still stop at ``a_max``
   before reaching it (4.58; without it an acceleration-limited joint overshoots 4.57);
3. acceleration: ``a = (v − v_prev)/T`` clipped to ``±a_max`` (4.59); the applied command is
   ``q_prev + T·(v_prev + T·a)``.

``q_prev`` and ``v_prev`` are those of the previously *applied* command. The actual joints
follow the applied commands with a delay of ``τ_d`` periods (3.20):
``θ_a(t+1) = θ_c(t+1−τ_d)``, where ``θ_c(t+1)`` is the command issued at step ``t``. The
reported joint velocity and acceleration are backward differences of the actual positions,
which is what a position-controlled robot's encoders give.

That nominal arm is an exact delay line, so a controller that knows τ_d predicts it
perfectly. :class:`ServoMismatch` (off by default; the nominal path above is unchanged when
it is off) adds what a real Elfin does and the controller is not told: extra delay, a
first-order servo lag after the delay, command-period jitter (late commands) and joint
measurement noise. See :class:`ServoMismatch` for each model.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
from hrc_avoidance.interface import ArmState
from hrc_kinematics.limits import JointLimits, braking_speed, clamp_command
from numpy.typing import NDArray

from hrc_sim.errors import InvalidArmParameters

__all__ = ["ArmLimits", "DelayedArm", "ServoMismatch", "braking_speed"]

FloatArray = NDArray[np.float64]


#: The simulated arm's limits are the one :class:`hrc_kinematics.limits.JointLimits` record
#: (``ArmLimits`` is kept as its name here for existing callers).
ArmLimits = JointLimits


@dataclass(frozen=True)
class ServoMismatch:
    """What the real arm does beyond the nominal delay line (3.20); every field off by default.

    Applied after the command limits (4.57–4.59), in this order: delay line (with extra delay
    and late commands), then the servo lag; the noise is on the reading only.

    Attributes:
        extra_delay: periods of delay beyond the arm's ``delay`` (true τ = delay + extra; the
            controller still assumes ``delay``).
        lag_s: time constant τ_s (s) of a first-order servo ``τ_s·θ̇_a = r − θ_a`` after the
            delay. The set-point r ramps linearly from one delayed command to the next over a
            period (what the nominal arm does: linear motion between samples), and the step
            is the exact solution for that ramp:
            ``θ_a(t+1) = e·θ_a(t) + (1−e)·r(t) + (r(t+1)−r(t))·(1 − (τ_s/T)(1−e))``,
            ``e = exp(−T/τ_s)``; τ_s → 0 gives the nominal ``θ_a(t+1) = r(t+1)``. On a
            ramp the arm trails by ``τ_s·v`` (a 50 ms lag ≈ 1.5 extra periods at 30 Hz).
            The filter is a positive, unit-gain LTI kernel, so it keeps the commands'
            position, velocity and acceleration bounds (no new limit violations).
        noise_rad: σ (rad) of white Gaussian noise on the *measured* joint positions; the
            measured velocity is the backward difference of the noisy readings (encoder
            differentiation). The actual joints (``actual_state``) are noise-free.
        late_probability: command-period jitter: each command arrives one period late with
            this probability. The servo then holds the previous set-point for that cycle and,
            when two commands arrive in the same cycle, takes the newer one (the older is
            skipped) — what a fixed-rate servo does with a jittery command stream. Holds and
            skips double or zero the set-point step, so this can show as velocity or
            acceleration limit violations on the actual joints (the stream, not the
            controller, breaks them); a lag smooths them.
        seed: seed of the noise and jitter draws (reproducible runs).
    """

    extra_delay: int = 0
    lag_s: float = 0.0
    noise_rad: float = 0.0
    late_probability: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.extra_delay, bool) or int(self.extra_delay) != self.extra_delay:
            raise InvalidArmParameters(
                f"extra_delay must be a whole number, got {self.extra_delay}"
            )
        if self.extra_delay < 0:
            raise InvalidArmParameters(f"extra_delay must be ≥ 0, got {self.extra_delay}")
        for name in ("lag_s", "noise_rad"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise InvalidArmParameters(f"{name} must be a finite number ≥ 0, got {v}")
        if not 0.0 <= self.late_probability < 1.0:
            raise InvalidArmParameters(
                f"late_probability must be in [0, 1), got {self.late_probability}"
            )
        object.__setattr__(self, "extra_delay", int(self.extra_delay))

    @property
    def is_nominal(self) -> bool:
        """True when every option is off (the arm is the exact 3.20 delay line)."""
        return (
            self.extra_delay == 0
            and self.lag_s == 0.0
            and self.noise_rad == 0.0
            and self.late_probability == 0.0
        )


class DelayedArm:
    """A position-controlled arm: limited commands, ``τ_d``-period delay (thesis 3.20–3.23).

    Attributes:
        limits: joint limits applied to every command.
        period: control period T (s).
        delay: τ_d, number of whole periods between a command and its execution.
        mismatch: servo effects beyond the delay line (``None`` = nominal, thesis 3.20).
        clamp_events: number of commands changed by the limits so far.
    """

    def __init__(
        self,
        q0: FloatArray,
        limits: ArmLimits,
        *,
        period: float = 1.0 / 30.0,
        delay: int = 0,
        mismatch: ServoMismatch | None = None,
    ) -> None:
        if not (np.isfinite(period) and period > 0):
            raise InvalidArmParameters(
                f"period must be a positive number of seconds, got {period}"
            )
        if int(delay) != delay or delay < 0:
            raise InvalidArmParameters(f"delay must be a whole number of periods ≥ 0, got {delay}")
        try:
            self.limits = JointLimits.coerce(limits).require_finite("arm limits")
        except ValueError as exc:
            raise InvalidArmParameters(str(exc)) from None
        self.period = float(period)
        self.delay = int(delay)
        self.mismatch = None if mismatch is None or mismatch.is_nominal else mismatch
        self.reset(q0)

    def reset(self, q0: FloatArray) -> None:
        """Put the arm at rest at ``q0`` (clipped into the position limits)."""
        q0 = np.asarray(q0, dtype=float).reshape(-1)
        if q0.size != self.limits.n or not np.all(np.isfinite(q0)):
            raise InvalidArmParameters(f"q0 must be {self.limits.n} finite angles, got {q0}")
        if np.any(q0 < self.limits.lower) or np.any(q0 > self.limits.upper):
            raise InvalidArmParameters(f"q0 {q0} is outside the position limits")
        self.k = 0
        self.clamp_events = 0
        self._cmd_q = q0.copy()  # last applied command
        self._cmd_v = np.zeros_like(q0)
        # Commands waiting to be executed: θ_a(t+1) = θ_c(t+1−τ_d).
        self._queue: deque[FloatArray] = deque(q0.copy() for _ in range(self.delay))
        self._q = q0.copy()
        self._dq = np.zeros_like(q0)
        self._ddq = np.zeros_like(q0)
        mm = self.mismatch
        if mm is not None:
            self._rng = np.random.default_rng(mm.seed)
            self._true_delay = self.delay + mm.extra_delay
            self._pending: list[tuple[int, int, FloatArray]] = []  # (arrival, issue, q)
            self._sp, self._sp_issue = q0.copy(), -1  # servo set-point and its command index
            self._q_meas = self._read(self._q)
            self._dq_meas = np.zeros_like(q0)

    # Public API.

    @property
    def state(self) -> ArmState:
        """Measured joint state now (positions, backward-difference velocities, time)."""
        if self.mismatch is not None:
            return ArmState(q=self._q_meas.copy(), dq=self._dq_meas.copy(), t=self.k * self.period)
        return ArmState(q=self._q.copy(), dq=self._dq.copy(), t=self.k * self.period)

    @property
    def actual_state(self) -> ArmState:
        """Actual (noise-free) joint state now; equals ``state`` unless ``noise_rad`` > 0."""
        return ArmState(q=self._q.copy(), dq=self._dq.copy(), t=self.k * self.period)

    @property
    def ddq(self) -> FloatArray:
        """Backward-difference joint acceleration of the actual joints (rad/s²)."""
        return self._ddq.copy()

    @property
    def last_command(self) -> FloatArray:
        """The last applied (limited) position command (rad)."""
        return self._cmd_q.copy()

    def limit_command(self, q_cmd: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Apply 4.57–4.59 to ``q_cmd`` against the last applied command; returns (q, v).

        The one rule of :func:`hrc_kinematics.limits.clamp_command` (position, velocity with
        the braking bound, acceleration).
        """
        return clamp_command(q_cmd, self._cmd_q, self._cmd_v, self.limits, self.period)

    def step(self, q_cmd: FloatArray) -> ArmState:
        """Apply one position command and advance one period; returns the new measured state."""
        q_cmd = np.asarray(q_cmd, dtype=float).reshape(-1)
        if q_cmd.size != self.limits.n or not np.all(np.isfinite(q_cmd)):
            raise InvalidArmParameters(
                f"command must be {self.limits.n} finite angles, got {q_cmd}"
            )
        q_new, v_new = self.limit_command(q_cmd)
        if np.max(np.abs(q_new - q_cmd)) > 1e-12:
            self.clamp_events += 1
        self._cmd_q, self._cmd_v = q_new, v_new
        if self.mismatch is not None:
            return self._step_mismatch(self.mismatch, q_new)
        self._queue.append(q_new)
        q_next = self._queue.popleft()
        dq_next = (q_next - self._q) / self.period
        self._ddq = (dq_next - self._dq) / self.period
        self._q, self._dq = q_next, dq_next
        self.k += 1
        return self.state

    # Private methods.

    def _read(self, q: FloatArray) -> FloatArray:
        """A joint reading: ``q`` plus white noise of σ = ``noise_rad``."""
        mm = self.mismatch
        if mm is None or mm.noise_rad == 0.0:
            return q.copy()
        return q + self._rng.normal(0.0, mm.noise_rad, q.shape)

    def _step_mismatch(self, mm: ServoMismatch, q_new: FloatArray) -> ArmState:
        """One period of the mismatched servo (see :class:`ServoMismatch`)."""
        T = self.period
        # Command k (issued now) is θ_c(k+1); nominally it is the set-point of sample
        # k+1+τ (3.20 with τ = τ_d + extra), one sample later when it is late.
        late = mm.late_probability > 0.0 and self._rng.random() < mm.late_probability
        self._pending.append((self.k + 1 + self._true_delay + int(late), self.k, q_new))
        due = [p for p in self._pending if p[0] <= self.k + 1]
        self._pending = [p for p in self._pending if p[0] > self.k + 1]
        sp_prev = self._sp
        newest = max(due, key=lambda p: p[1], default=None)
        if newest is not None and newest[1] > self._sp_issue:
            self._sp, self._sp_issue = newest[2], newest[1]
        if mm.lag_s > 0.0:
            e = float(np.exp(-T / mm.lag_s))
            ramp = 1.0 - (mm.lag_s / T) * (1.0 - e)
            q_next = e * self._q + (1.0 - e) * sp_prev + (self._sp - sp_prev) * ramp
        else:
            q_next = self._sp.copy()
        dq_next = (q_next - self._q) / T
        self._ddq = (dq_next - self._dq) / T
        self._q, self._dq = q_next, dq_next
        q_meas = self._read(q_next)
        self._dq_meas = (q_meas - self._q_meas) / T
        self._q_meas = q_meas
        self.k += 1
        return self.state
