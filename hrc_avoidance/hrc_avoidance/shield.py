"""Safety shield: a command is accepted only if the arm can still brake to rest in time.

"In time": before the person could reach it (design, assumptions and the bound between
samples: SHIELD.md next to this file).

The arm's path from now is known to the loop: the commands already sent (τ_d in flight; the
arm executes a command τ_d + 1 periods after it is sent, as :class:`hrc_sim.arm.DelayedArm`),
the candidate, then braking at ``a_max`` to rest (:func:`hrc_kinematics.limits.braking_trajectory`).
The person's *reachable occupancy* at time t after the model's stamp s:

* ``worst_case``: every sphere grown by ``v_h·(t − s + latency)`` (2.0 m/s, ISO 13855's
  hand/arm speed), every plane moved toward the robot by ``v_plane·(t − s + latency)``
  (1.6 m/s, the walking speed); the measured velocities are not used;
* ``tracked``: each sphere moves with its measured velocity and grows by the bounded error
  ``(e_abs + e_rel·|v|)·(t − s + latency)``; planes move at ``tracked_plane_speed``.

Every path point j is checked against the occupancy over ``[t_{j−1}, t_{j+1} + lag]`` with
each capsule grown by half its largest motion to a neighbouring point (a bound from the
joint steps and the links' reach), so no contact hides between samples. ``lag`` covers an arm
that trails its commands (servo lag, one more period of delay, the servo sampling the newest
command up to a period later).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, NamedTuple

import numpy as np
from hrc_kinematics.limits import JointLimits, clamp_command
from hrc_kinematics.obstacles import HumanModel
from numpy.typing import NDArray

from hrc_avoidance._params import check_numbers
from hrc_avoidance._shield_kernel import (
    PROPOSAL_CONTROLLER,
    REPEL_SHARES,
    evasive_into,
    path_kernel,
    period_kernel,
    verify_kernel,
)
from hrc_avoidance.errors import InvalidParameter

__all__ = [
    "PROPOSAL_CONTROLLER",
    "REPEL_SHARES",
    "Shield",
    "ShieldDecision",
    "ShieldMode",
    "ShieldParams",
    "ShieldVerdict",
    "link_reach",
]

FloatArray = NDArray[np.float64]

# REPEL_SHARES (0.5, 0.2): shares of the largest repulsion gradient above which a joint takes
# part in an evasive command (one proposal each, in this order; see
# :meth:`Shield.evasive_velocities`); defined with the kernel that uses them.


class ShieldMode(StrEnum):
    """How the person's reachable occupancy is bounded."""

    OFF = "off"
    TRACKED = "tracked"
    WORST_CASE = "worst_case"


#: ``new_track_s`` for models from hrc perception (s): a new track's velocity starts at 0 and
#: the tracker's Kalman filter (σ_z 3 cm, q 2 (m/s²)²·s, σ_v0 1 m/s) needs 4–5 frames to settle
#: on a constant velocity (1.3 m/s: 0, 0.51, 0.96, 1.16, 1.25 m/s in frames 1–5), so for 6
#: frames (0.2 s) a track grows at the worst-case sphere speed on top of it. The avoidance node's
#: default (``shield_new_track_s``) and ``hrc_sim.perceived``'s.
PERCEIVED_NEW_TRACK_S = 0.2


@dataclass(frozen=True)
class ShieldParams:
    """Shield parameters (SI units). See the module docstring and SHIELD.md.

    Attributes:
        mode: off | tracked | worst_case.
        sphere_speed: v_h of spheres in worst_case (m/s; ISO 13855 hands/arms 2.0).
        plane_speed: v_h of planes in worst_case (m/s; ISO 13855 body 1.6).
        velocity_error_abs: tracked: absolute sphere velocity error bound (m/s).
        velocity_error_rel: tracked: relative sphere velocity error bound (of |v|).
        tracked_plane_speed: tracked: plane speed toward the robot (m/s; planes carry no
            measured velocity, so this is their error bound, as velocity_error_abs).
        margin: added to every sphere radius and plane (m; measurement error).
        latency: time (s) from the event to the model stamp (exposure, readout), added to
            every prediction time.
        lag: time (s) the arm may trail its command path (servo lag, extra delay, servo
            sampling); the path is checked for this much longer.
        settle: time (s) a servo may still creep onto the rest after the command path has
            stopped (and the lag passed): the last points stay occupied this much longer. A
            first-order servo lag τ_s decays as e^(−t/τ_s): 0.3 s takes a 50 ms lag's speed
            to e^(−6) ≈ 0.25 % (below 1 mm/s from ≤ 0.4 m/s). 0: an exact position servo.
        new_track_s: tracked: a sphere whose track id was first seen less than this long
            before the model's stamp grows at ``sphere_speed`` (worst case) on top of its
            velocity: a new track's velocity estimate starts at 0 and needs a few frames to
            converge (``hrc bench crossings --perception``: a 1.3 m/s hand seen at 0, 0.26,
            0.54, 0.78 m/s in its first frames, far outside the e_abs + e_rel·|v| bound).
            0: off.
        evade: when the controller's command fails, first try evasive commands (moving the
            arm point nearest the person straight away from it; the controller's own
            acceleration at the limit), each verified exactly as a candidate, before braking.
    """

    mode: ShieldMode = ShieldMode.TRACKED
    sphere_speed: float = 2.0
    plane_speed: float = 1.6
    velocity_error_abs: float = 0.15
    velocity_error_rel: float = 0.25
    tracked_plane_speed: float = 0.15
    margin: float = 0.01
    latency: float = 0.0
    lag: float = 0.1
    settle: float = 0.3
    new_track_s: float = 0.0
    evade: bool = True

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "mode", ShieldMode(self.mode))
        except ValueError:
            raise InvalidParameter(
                "shield", self.mode, f"must be one of {[m.value for m in ShieldMode]}"
            ) from None
        if not isinstance(self.evade, bool):
            raise InvalidParameter("evade", self.evade, "must be true or false")
        numbers = [n for n in self.__dataclass_fields__ if n not in ("mode", "evade")]
        check_numbers(self, numbers, coerce=False)


@dataclass(frozen=True)
class ShieldVerdict:
    """One check: verified or not, the smallest clearance (m) and its path point, the time."""

    verified: bool
    clearance: float
    point: int
    check_time_s: float


class ShieldDecision(NamedTuple):
    """What :meth:`Shield.decide` decided: the command, its verdict and the proposal used.

    ``proposal``: −1 the controller's (clamped) command, else the evasive proposal published
    (its index in :data:`REPEL_SHARES`, or :data:`PROPOSAL_CONTROLLER`). Not verified (the
    caller brakes): (q, v) is the last command (with ``evade``) or the clamped one (without),
    ``verdict`` the controller's command's failed check. ``verdict.check_time_s`` is the
    whole call's.
    """

    q: FloatArray
    v: FloatArray
    verdict: ShieldVerdict
    proposal: int

    @property
    def evaded(self) -> bool:
        """A verified evasive command replaces the controller's."""
        return self.proposal >= 0 and self.verdict.verified


class _KernelArgs(NamedTuple):
    """The constant arguments of the kernel calls for one model (:meth:`Shield._kernel_args`)."""

    tracked: bool
    check_head: tuple[Any, ...]  # verify_kernel's, before now − stamp
    check_tail: tuple[Any, ...]  # after it, before stop_below
    period: tuple[Any, ...]  # period_kernel's, after now − stamp and repel_dt


class _ModelArrays(NamedTuple):
    """The kernels' view of one model (see :meth:`Shield._arrays`)."""

    centers: FloatArray  # (k, 3) as measured
    velocities: FloatArray  # (k, 3) of the prediction (zero in worst_case)
    radii: FloatArray  # (k,) + margin
    grow: FloatArray  # (k,) growth speed of each radius
    normals: FloatArray  # (p, 3)
    offsets: FloatArray  # (p,) − margin
    plane_grow: float
    raw_radii: FloatArray  # (k,) without the margin (the repel gradient's)
    raw_offsets: FloatArray  # (p,) without the margin


def link_reach(robot: Any) -> FloatArray:
    """(n, c) bound ρ[i, c] on the distance of capsule c's points from joint i's axis (m).

    Zero for joints that do not move the capsule. Triangle inequality over the chain's
    constant joint-origin distances, so it holds at every configuration: a joint step Δq
    moves any point of capsule c by at most ``Σ_i |Δq_i|·ρ[i, c]``.
    """
    from hrc_kinematics._kernels import state_kernel

    q = np.zeros(robot.n)
    _, _, _, origins, segs = state_kernel(
        q, robot._mats, robot._axes, robot._cap_frames, robot._cap_offsets
    )
    n, nc = robot.n, len(robot.capsules)
    step = np.linalg.norm(np.diff(origins, axis=0), axis=1)  # |o_{i+1} − o_i|, constant
    rho = np.zeros((n, nc))
    for c, cap in enumerate(robot.capsules):
        last = min(cap.link, n)  # joints 0..last−1 move the capsule
        if last <= 0:
            continue
        tail = max(float(np.linalg.norm(segs[c, e] - origins[last - 1])) for e in (0, 1))
        for i in range(last):
            rho[i, c] = float(np.sum(step[i : last - 1])) + tail
    return rho


class Shield:
    """Verifies candidate commands against the reachable occupancy (see the module docstring)."""

    def __init__(
        self, robot: Any, limits: JointLimits, period: float, delay: int, params: ShieldParams
    ) -> None:
        self.robot, self.limits, self.params = robot, limits, params
        self.period, self.delay = float(period), int(delay)
        self.rho = link_reach(robot)
        self.history = max(1, math.ceil(params.lag / self.period))
        self._args = (robot._mats, robot._axes, robot._cap_frames, robot._cap_offsets,
                      np.ascontiguousarray(robot.capsule_radii, dtype=float))  # fmt: skip
        self._cap_last = np.array([min(c.link, robot.n) for c in robot.capsules], dtype=np.int64)
        self._lim = tuple(np.array(getattr(limits, k), dtype=float)
                          for k in ("lower", "upper", "velocity", "acceleration"))  # fmt: skip
        self._dv = self._lim[3] * self.period
        self.last_verdict: ShieldVerdict | None = None
        self._first_seen: dict[int, float] = {}  # track id -> first model stamp (new_track_s)
        self._cached_args: tuple[HumanModel, ShieldParams, _KernelArgs] | None = None
        # capsule segments of the joint rows decide() last saw (next period's history)
        self._fk_keys = np.full((self.sent_needed + 1, robot.n), np.nan)
        self._fk_segs = np.zeros((self.sent_needed + 1, len(robot.capsules), 2, 3))

    @property
    def enabled(self) -> bool:
        """False when the mode is ``off``."""
        return self.params.mode != ShieldMode.OFF

    @property
    def sent_needed(self) -> int:
        """How many of the last sent commands :meth:`check` needs (oldest first)."""
        return self.delay + 1 + self.history

    def _young(self, model: HumanModel) -> NDArray[np.bool_]:
        """(k,) spheres whose track is younger than ``new_track_s`` at the model's stamp."""
        ids = [int(i) for i in model.ids]
        first = {i: self._first_seen.get(i, model.stamp) for i in ids}
        self._first_seen = first  # forget tracks that ended
        return np.array([model.stamp - first[i] < self.params.new_track_s for i in ids])

    def path(self, sent: Sequence[FloatArray], q: FloatArray, v: FloatArray) -> FloatArray:
        """Joint path from the oldest sent command: sent…, candidate, braking to rest."""
        lo, up, _, amax = self._lim
        return path_kernel(_rows(sent), _vec(q), _vec(v), lo, up, amax, self.period, 1000)

    @property
    def now_index(self) -> int:
        """Index in :meth:`path` of the command the arm is at now (nominal model)."""
        return self.history

    def check(
        self,
        now: float,
        sent: Sequence[FloatArray],
        q: FloatArray,
        v: FloatArray,
        model: HumanModel | None,
        stop_below: float = -math.inf,
    ) -> ShieldVerdict:
        """Is the arm safe following ``sent`` (oldest first), then (q, v), then braking?

        ``stop_below``: stop at the first path point whose clearance is below it (0: only
        the verdict is wanted; the clearance is then that point's, not the minimum).
        """
        t_start = time.perf_counter()
        args = self._kernel_args(model)
        if args is None:  # off, or nobody there
            verdict = ShieldVerdict(True, math.inf, -1, time.perf_counter() - t_start)
            self.last_verdict = verdict
            return verdict
        assert model is not None
        best, j = verify_kernel(_rows(sent), _vec(q), _vec(v), *args.check_head,
                                float(now - model.stamp), *args.check_tail, float(stop_below))  # fmt: skip
        verdict = ShieldVerdict(best >= 0.0, best, j, time.perf_counter() - t_start)
        self.last_verdict = verdict
        return verdict

    def decide(
        self,
        now: float,
        want: FloatArray,
        q_last: FloatArray,
        v_last: FloatArray,
        sent: FloatArray | Sequence[FloatArray],
        model: HumanModel | None,
    ) -> ShieldDecision:
        """The loop's shield period in one compiled call (``period_kernel``).

        The controller's wanted position ``want`` is clamped from the last command
        (``clamp_command``) and checked (:meth:`check`); if that fails and ``evade`` is on,
        the :meth:`evasive_velocities` (predicted to the time the command executes in
        ``tracked``), in order, each clamped from the last command and checked with
        ``stop_below = 0``; the first verified one is published. Decides exactly as that
        composition; ``check_time_s`` is the whole call's (clamps and proposals included).
        ``sent``: the last :attr:`sent_needed` commands, oldest first ((h, n) array best).
        """
        t_start = time.perf_counter()
        args = self._kernel_args(model)
        if args is None:  # off, or nobody there: the clamp alone
            q, v = clamp_command(want, q_last, v_last, self.limits, self.period)
            verdict = ShieldVerdict(True, math.inf, -1, time.perf_counter() - t_start)
            self.last_verdict = verdict
            return ShieldDecision(q, v, verdict, -1)
        assert model is not None
        repel_dt = math.nan  # worst_case: the spheres as measured
        if args.tracked:  # where the arm will be when the command executes
            repel_dt = float((now + (self.delay + 1) * self.period) - model.stamp)
        q, v, best, j, proposal, ok = period_kernel(
            _vec(want), _vec(q_last), _vec(v_last), _rows(sent), float(now - model.stamp),
            repel_dt, *args.period,
        )  # fmt: skip
        verdict = ShieldVerdict(ok, best, j, time.perf_counter() - t_start)
        self.last_verdict = verdict
        return ShieldDecision(q, v, verdict, proposal)

    def _kernel_args(self, model: HumanModel | None) -> _KernelArgs | None:
        """The kernels' constant arguments for ``model`` (built once per model and params).

        None when there is nothing to check (mode off, no model or an empty one).
        """
        c = self._cached_args
        if c is not None and c[0] is model and c[1] is self.params:
            return c[2]
        if not self.enabled or model is None or model.is_empty:
            return None
        a, p = self._arrays(model), self.params
        lo, up, vmax, amax = self._lim
        lag, latency, settle = float(p.lag), float(p.latency), float(p.settle)
        geometry = (self.rho, *self._args)
        people = (a.centers, a.velocities, a.radii, a.grow, a.normals, a.offsets, a.plane_grow)
        args = _KernelArgs(
            tracked=p.mode == ShieldMode.TRACKED,
            check_head=(lo, up, amax, self.period, self.history),
            check_tail=(lag, latency, settle, *geometry, *people),
            period=(lo, up, vmax, amax, self.period, self.history, lag, latency, settle,
                    p.evade, *geometry, self._cap_last, *people, a.raw_radii, a.raw_offsets,
                    self._fk_keys, self._fk_segs),
        )  # fmt: skip
        self._cached_args = (model, self.params, args)
        return args

    def _arrays(self, model: HumanModel) -> _ModelArrays:
        """The kernels' arrays of ``model`` (by :meth:`_kernel_args`, once per model).

        Models are immutable; the track ages (``new_track_s``) are updated when a new model
        arrives — checking one model again would find them unchanged.
        """
        p = self.params
        k = model.n_spheres
        centers = np.array(model.centers, dtype=float)
        if p.mode == ShieldMode.WORST_CASE:
            vel = np.zeros((k, 3))
            grow = np.full(k, p.sphere_speed)
            plane_grow = p.plane_speed
        else:
            vel = np.array(model.velocities, dtype=float)
            grow = p.velocity_error_abs + p.velocity_error_rel * np.linalg.norm(vel, axis=1)
            plane_grow = p.tracked_plane_speed
            if p.new_track_s > 0 and k:
                grow = grow + p.sphere_speed * self._young(model)
        if model.planes:
            normals = np.array([pl.normal for pl in model.planes], dtype=float)
            raw_offsets = np.array([pl.offset for pl in model.planes], dtype=float)
            offsets = np.array([pl.offset - p.margin for pl in model.planes], dtype=float)
        else:
            normals, offsets, raw_offsets = np.zeros((0, 3)), np.zeros(0), np.zeros(0)
        arrays = _ModelArrays(
            centers, vel, np.ascontiguousarray(model.radii + p.margin, dtype=float),
            np.ascontiguousarray(grow, dtype=float), normals, offsets, float(plane_grow),
            np.array(model.radii, dtype=float), raw_offsets,
        )  # fmt: skip
        return arrays

    def evasive_velocities(
        self,
        q_last: FloatArray,
        v_last: FloatArray,
        v_candidate: FloatArray,
        model: HumanModel,
        t_model: float | None,
    ) -> list[FloatArray]:
        """Velocities to try, in order, when the controller's command fails the check.

        1. **repel**, once per share in :data:`REPEL_SHARES`: the corner of the box
           ``v_last ± a_max·T`` that moves the arm point nearest the person (at ``q_last``;
           spheres predicted to ``t_model`` on the model's clock, None: as measured)
           straight away from it: joints whose gradient ``|Jᵀn|`` is at least that share of
           the largest accelerate along it at the limit, the others brake (few joints: a
           short, direct dodge; more: a larger one that moves more of the arm);
        2. **controller**: the controller's own change of velocity, scaled up to the limit
           (its evasive intent, continued harder).

        Each is only a proposal: the caller clamps it and verifies it like any candidate.
        """
        if model.is_empty:
            centers, radii = np.zeros((0, 3)), np.zeros(0)
            normals, offsets = np.zeros((0, 3)), np.zeros(0)
        else:
            centers = model.centers if t_model is None else model.predicted_centers(t_model)
            centers = np.array(centers, dtype=float)
            radii = np.array(model.radii, dtype=float)
            if model.planes:
                normals = np.array([pl.normal for pl in model.planes], dtype=float)
                offsets = np.array([pl.offset for pl in model.planes], dtype=float)
            else:
                normals, offsets = np.zeros((0, 3)), np.zeros(0)
        out = np.empty((3, self.robot.n))
        kinds = np.empty(3, dtype=np.int64)
        count = evasive_into(_vec(q_last), _vec(v_last), _vec(v_candidate), self._dv,
                             *self._args, self._cap_last, centers, radii, normals, offsets,
                             out, kinds)  # fmt: skip
        return list(out[:count])


_F64 = np.dtype(np.float64)


def _vec(x: Any) -> FloatArray:
    """``x`` as a C-contiguous, aligned, writeable float64 array (one kernel signature)."""
    if type(x) is np.ndarray and x.dtype is _F64 and x.flags.carray:
        return x
    return np.array(x, dtype=float)


_rows = _vec  # the sent commands: (h, n)
