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
from typing import Any

import numpy as np
from hrc_kinematics.limits import JointLimits
from hrc_kinematics.obstacles import HumanModel
from numpy.typing import NDArray

from hrc_avoidance._shield_kernel import path_kernel, repel_kernel, verify_kernel
from hrc_avoidance.errors import InvalidParameter

__all__ = [
    "Shield",
    "ShieldMode",
    "ShieldParams",
    "ShieldVerdict",
    "link_reach",
]

FloatArray = NDArray[np.float64]

#: Shares of the largest repulsion gradient above which a joint takes part in an evasive
#: command (one proposal each, in this order; see :func:`evasive_velocities`).
REPEL_SHARES = (0.5, 0.2)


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
        for name in self.__dataclass_fields__:
            if name == "mode":
                continue
            if name == "evade":
                if not isinstance(self.evade, bool):
                    raise InvalidParameter("evade", self.evade, "must be true or false")
                continue
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise InvalidParameter(name, v, "must be a finite number")
            if v < 0:
                raise InvalidParameter(name, v, "must be ≥ 0")


@dataclass(frozen=True)
class ShieldVerdict:
    """One check: verified or not, the smallest clearance (m) and its path point, the time."""

    verified: bool
    clearance: float
    point: int
    check_time_s: float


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
        self.last_verdict: ShieldVerdict | None = None
        self._first_seen: dict[int, float] = {}  # track id -> first model stamp (new_track_s)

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
        lim = self.limits
        return path_kernel(np.ascontiguousarray(np.array(sent, dtype=float)), np.asarray(q, float),
                           np.asarray(v, float), lim.lower, lim.upper, lim.acceleration,
                           self.period, 1000)  # fmt: skip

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
        if not self.enabled or model is None or model.is_empty:
            verdict = ShieldVerdict(True, math.inf, -1, time.perf_counter() - t_start)
            self.last_verdict = verdict
            return verdict
        p, lim = self.params, self.limits
        k = model.n_spheres
        if p.mode == ShieldMode.WORST_CASE:
            vel = np.zeros((k, 3))
            grow = np.full(k, p.sphere_speed)
            plane_grow = p.plane_speed
        else:
            vel = np.ascontiguousarray(model.velocities, dtype=float)
            grow = p.velocity_error_abs + p.velocity_error_rel * np.linalg.norm(vel, axis=1)
            plane_grow = p.tracked_plane_speed
            if p.new_track_s > 0 and k:
                grow = grow + p.sphere_speed * self._young(model)
        if model.planes:
            normals = np.array([pl.normal for pl in model.planes], dtype=float)
            offsets = np.array([pl.offset - p.margin for pl in model.planes], dtype=float)
        else:
            normals, offsets = np.zeros((0, 3)), np.zeros(0)
        best, j = verify_kernel(
            np.ascontiguousarray(np.array(sent, dtype=float)), np.asarray(q, dtype=float),
            np.asarray(v, dtype=float), lim.lower, lim.upper, lim.acceleration, self.period,
            self.history, now - model.stamp, p.lag, p.latency, p.settle, self.rho, *self._args,
            np.ascontiguousarray(model.centers, dtype=float), vel,
            np.ascontiguousarray(model.radii + p.margin, dtype=float), grow,
            normals, offsets, float(plane_grow), float(stop_below),
        )  # fmt: skip
        verdict = ShieldVerdict(
            bool(best >= 0.0), float(best), int(j), time.perf_counter() - t_start
        )
        self.last_verdict = verdict
        return verdict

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
        lim = self.limits
        dv = lim.acceleration * self.period
        v_last = np.asarray(v_last, dtype=float)
        out: list[FloatArray] = []
        if not model.is_empty:
            centers = model.centers if t_model is None else model.predicted_centers(t_model)
            if model.planes:
                normals = np.array([pl.normal for pl in model.planes], dtype=float)
                offsets = np.array([pl.offset for pl in model.planes], dtype=float)
            else:
                normals, offsets = np.zeros((0, 3)), np.zeros(0)
            g = repel_kernel(np.asarray(q_last, dtype=float), *self._args[:4], self._args[4],
                             self._cap_last, np.ascontiguousarray(centers, dtype=float),
                             np.ascontiguousarray(model.radii, dtype=float), normals, offsets)  # fmt: skip
            top = float(np.max(np.abs(g)))
            if top > 0.0:
                brake = np.sign(v_last) * np.maximum(np.abs(v_last) - dv, 0.0)
                for share in REPEL_SHARES:
                    out.append(np.where(np.abs(g) >= share * top, v_last + dv * np.sign(g), brake))
        d = np.asarray(v_candidate, dtype=float) - v_last
        scale = float(np.max(np.abs(d) / dv))
        if scale > 1e-9:
            out.append(v_last + d / scale)
        return out
