"""Compiled rollouts of :class:`~hrc_avoidance.guard.PredictiveGuard` (one call per rollout).

A rollout is ``horizon_s/T`` closed-loop steps of one behaviour, each scored where its
command lands. In Python every step paid the controller's wrappers, a reference sample and
a separation call (~30 µs with one sphere, ~50 µs with perception's ~35: 225 steps, 11–13 ms,
when every behaviour is rolled out); here the loop, the warped line reference, the FK of the
arm's capsules and the distances run inside one compiled call around CLIKFR's own
:func:`~hrc_avoidance.clikfr._step_kernel.step_kernel`. Same steps and numbers as the Python
loop (``guard._rollout_python``; a test checks them against each other).

:func:`clikfr_rollout_kernel` takes :meth:`CLIKFR.compiled_step`'s tuple (``lim`` … ``info``
of ``step_kernel``) in the middle of its arguments. ``warp`` (4,): t_anchor, delay, rate, on
(> 0.5): the reference runs at ``τ(t) = t − delay + (rate − 1)(t − t_anchor)`` with its twist
× rate (``WarpedReference``). The scored capsules (``s_frames``, ``s_offsets``, ``s_radii``)
are the arm's whole set (``robot._cap_frames`` …), not CLIKFR's rows.
"""

from __future__ import annotations

import math

import numpy as np
from hrc_kinematics._kernels import (
    fk_workspace,
    frames_into,
    min_distances_kernel,
    segments_into,
)
from hrc_kinematics._numba_cache import flush_stale_caches
from hrc_kinematics.limits import braking_speed_nb
from numba import njit

from hrc_avoidance.clikfr._step_kernel import (
    F_DT_PRED,
    F_PERIOD,
    F_REF_RATE,
    F_SHIFT_ON,
    F_T_REF,
    step_kernel,
)

__all__ = ["brake_into", "brake_rollout_kernel", "clikfr_rollout_kernel"]


@njit(cache=True, nogil=True, inline="always")
def _record(q, dq, traj, k, t_land, mats, axes, ws, s_frames, s_offsets, s_radii, segs,
            centers, vel, radii, stamp, cpred, planes, safe_m, plane_safe_m):  # fmt: skip  # pragma: no cover
    """Store step ``k``'s command (q, q̇) in ``traj`` and return its margin where it lands."""
    traj[k, 0] = q
    traj[k, 1] = dq
    frames, axes_w, origins_w, Tj, Rj, tmp = ws
    frames_into(q, mats, axes, frames, axes_w, origins_w, Tj, Rj, tmp)
    segments_into(frames, s_frames, s_offsets, segs)
    dt = t_land - stamp
    for i in range(centers.shape[0]):
        for c in range(3):
            cpred[i, c] = centers[i, c] + vel[i, c] * dt
    ds, dp = min_distances_kernel(segs, s_radii, cpred, radii, planes)
    return min(ds - safe_m, dp - plane_safe_m)


@njit(cache=True, nogil=True)
def brake_into(q, dq, lo, hi, amax, T, u, v_out):  # pragma: no cover - compiled
    """One braking step from command ``q`` at ``dq``: every joint slows by ≤ a_max·T.

    Never faster than what still stops before a position limit; ``u`` the command,
    ``v_out`` its velocity.
    """
    for i in range(q.shape[0]):
        s = abs(dq[i]) - amax[i] * T
        v = math.copysign(s, dq[i]) if s > 0.0 else 0.0
        room = hi[i] - q[i] if v > 0.0 else q[i] - lo[i]
        cap = braking_speed_nb(max(room, 0.0), amax[i], T)
        v = math.copysign(min(abs(v), cap), v) if v != 0.0 else 0.0
        u[i] = min(max(q[i] + v * T, lo[i]), hi[i])
        v_out[i] = (u[i] - q[i]) / T


@njit(cache=True, nogil=True)
def brake_rollout_kernel(q0, dq0, t0, j0, steps, delay, T, lo, hi, amax, mats, axes, s_frames,
                         s_offsets, s_radii, centers, radii, vel, stamp, planes, safe_m,
                         plane_safe_m, bound, traj):  # fmt: skip  # pragma: no cover
    """Braking from (q0, dq0) for steps ``j0`` … ``steps − 1``: (worst margin, steps done)."""
    n = q0.shape[0]
    q, dq = q0.copy(), dq0.copy()
    u, v = np.empty(n), np.empty(n)
    ws = fk_workspace(n)
    segs = np.empty((s_frames.shape[0], 2, 3))
    cpred = np.empty_like(centers)
    worst = np.inf
    done = 0
    for j in range(j0, steps):
        brake_into(q, dq, lo, hi, amax, T, u, v)
        q[:] = u
        dq[:] = v
        t_land = t0 + (j + delay + 1) * T
        m = _record(q, dq, traj, done, t_land, mats, axes, ws, s_frames, s_offsets, s_radii,
                    segs, centers, vel, radii, stamp, cpred, planes, safe_m, plane_safe_m)  # fmt: skip
        done += 1
        worst = min(worst, m)
        if worst < bound:
            break
    return worst, done


@njit(cache=True, nogil=True)
def clikfr_rollout_kernel(
    q0, dq0, t0, j0, steps, delay, warp, stamp,
    lim, mats, axes, cap_frames, cap_offsets, cap_radii, cap_links, centers, radii, vel,
    planes, refp, fp_in, ip, k_max, p_max, A, b, w, act, one_sided, dist, active, fixed,
    out, info,
    s_frames, s_offsets, s_radii, s_planes, safe_m, plane_safe_m, bound, traj, info0,
):  # fmt: skip  # pragma: no cover - compiled
    """CLIKFR from command memory (q0, dq0), steps ``j0`` … ``steps − 1``.

    Step j evaluates at ``t = t0 + j·T`` (+ τ_d·T, as ``CLIKFR.step`` with delay
    compensation) and is scored at ``t0 + (j + τ_d + 1)·T``, where its command lands.
    Stops once the worst margin is below ``bound``. Returns (worst margin, steps done);
    ``traj[k]`` = (q, q̇) of step ``j0 + k``, ``info0`` the first step's ``info``.
    """
    n = q0.shape[0]
    fp = fp_in.copy()
    fp[F_SHIFT_ON] = 0.0
    T = fp[F_PERIOD]
    q, dq = q0.copy(), dq0.copy()
    ws = fk_workspace(n)
    segs = np.empty((s_frames.shape[0], 2, 3))
    cpred = np.empty_like(centers)
    worst = np.inf
    done = 0
    for j in range(j0, steps):
        t = t0 + j * T
        t_eval = t + delay * T
        if warp[3] > 0.5:
            fp[F_T_REF] = t_eval - warp[1] + (warp[2] - 1.0) * (t_eval - warp[0])
            fp[F_REF_RATE] = warp[2]
        else:
            fp[F_T_REF] = t_eval
            fp[F_REF_RATE] = 1.0
        fp[F_DT_PRED] = t_eval - stamp
        step_kernel(
            q, dq, lim, mats, axes, cap_frames, cap_offsets, cap_radii, cap_links, centers,
            radii, vel, planes, refp, fp, ip, k_max, p_max, A, b, w, act, one_sided, dist,
            active, fixed, out, info,
        )  # fmt: skip
        if done == 0:
            info0[:] = info
        q[:] = out[0]
        dq[:] = out[1]
        t_land = t0 + (j + delay + 1) * T
        m = _record(q, dq, traj, done, t_land, mats, axes, ws, s_frames, s_offsets, s_radii,
                    segs, centers, vel, radii, stamp, cpred, s_planes, safe_m, plane_safe_m)  # fmt: skip
        done += 1
        worst = min(worst, m)
        if worst < bound:
            break
    return worst, done


flush_stale_caches(__name__)  # numba checks only this file (hrc_kinematics._numba_cache)
