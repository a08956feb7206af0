"""Compiled check of the safety shield (see hrc_avoidance/SHIELD.md): one call per period.

For every point j of the arm's joint path (commands in flight, the candidate, braking to
rest), every capsule c and every obstacle, the signed distance between the capsule at
``path[j]`` and the obstacle's occupancy over the time interval of that point, minus the
capsule's motion bound ``margin[j, c]``. The smallest value is returned: ≥ 0 means verified.

:func:`verify_kernel` checks one candidate; :func:`period_kernel` is the loop's whole shield
period (clamp, check, and when that fails the evasive proposals, each clamped and checked),
sharing the history rows' kinematics (and their clearances, where their interval and motion
bound are unchanged) between the checks.
"""

from __future__ import annotations

import math

import numpy as np
from hrc_kinematics._kernels import fk_workspace, frames_into, segments_into
from hrc_kinematics._numba_cache import flush_stale_caches
from hrc_kinematics.limits import _fmax, clamp_into
from numba import njit

#: Proposal kinds returned by :func:`period_kernel` (−1: none) and filled by
#: :func:`evasive_into`: the repel shares (``shield.REPEL_SHARES``), then the controller's own.
REPEL_SHARES = (0.5, 0.2)
PROPOSAL_CONTROLLER = 2


@njit(cache=True, nogil=True)
def path_kernel(sent, q, v, lower, upper, amax, T, max_steps):  # pragma: no cover - compiled
    """Sent (h, n) + candidate q + braking from (q, v) at a_max to rest: (m, n) joint path.

    The braking rows are exactly :func:`hrc_kinematics.limits.brake_step` repeated.
    """
    h, n = sent.shape
    steps = 0
    for i in range(n):
        steps = max(steps, math.ceil(abs(v[i]) / (amax[i] * T) - 1e-12))
    steps = min(max(steps, 1), max_steps)
    out = np.empty((h + 1 + steps, n))
    out[:h] = sent
    out[h] = q
    qq = q.copy()
    vv = v.copy()
    for s_ in range(steps):
        for i in range(n):
            sp = max(abs(vv[i]) - amax[i] * T, 0.0)
            vi = sp if vv[i] > 0 else -sp
            qn = qq[i] + vi * T
            if lower[i] <= qq[i] <= upper[i]:
                qn = min(max(qn, lower[i]), upper[i])
            vv[i] = (qn - qq[i]) / T
            qq[i] = qn
        out[h + 1 + s_] = qq
    return out


@njit(cache=True, nogil=True)
def margins_kernel(path, rho):  # pragma: no cover - compiled
    """(m, c): half the largest capsule motion bound Σ|Δq_i|·ρ[i, c] to a neighbouring point."""
    m, n = path.shape
    nc = rho.shape[1]
    out = np.zeros((m, nc))
    for j in range(m - 1):
        for c in range(nc):
            d = 0.0
            for i in range(n):
                d += abs(path[j + 1, i] - path[j, i]) * rho[i, c]
            d *= 0.5
            out[j, c] = max(out[j, c], d)
            out[j + 1, c] = max(out[j + 1, c], d)
    return out


@njit(cache=True, nogil=True)
def verify_kernel(
    sent, q, v, lower, upper, amax, T, i_now, now_rel, lag, latency, settle, rho,
    mats, axes, cap_frames, cap_offsets, cap_radii,
    centers, velocities, radii, grow, normals, offsets, plane_grow, stop_below,
):  # pragma: no cover - compiled  # fmt: skip
    """Path, margins, time intervals and the check in one call; returns (clearance, point).

    ``stop_below``: return as soon as the clearance is below it (−inf: the full minimum).
    ``settle``: the last ``i_now + 1`` points (where a trailing arm still is when the path
    rests) stay occupied that much longer (a servo settling onto the rest).
    """
    path = path_kernel(sent, q, v, lower, upper, amax, T, 1000)
    margin = margins_kernel(path, rho)
    t0, t1 = intervals_kernel(path.shape[0], T, i_now, now_rel, lag, latency, settle)
    return shield_kernel(path, t0, t1, margin, mats, axes, cap_frames, cap_offsets, cap_radii,
                         centers, velocities, radii, grow, normals, offsets, plane_grow,
                         stop_below)  # fmt: skip


@njit(cache=True, nogil=True)
def intervals_kernel(m, T, i_now, now_rel, lag, latency, settle):  # pragma: no cover - compiled
    """(t0, t1): the time interval of each of the m path points (s, after the model stamp)."""
    t0 = np.empty(m)
    t1 = np.empty(m)
    for j in range(m):
        tj = now_rel + (j - i_now) * T  # nominal time of point j after the model stamp
        t0[j] = max(tj - T, now_rel)
        end = tj if j == m - 1 else tj + T  # the last point is the rest
        t1[j] = max(max(end, now_rel) + lag + latency, t0[j])
    if settle > 0.0:
        for j in range(max(m - 1 - i_now, 0), m):
            t1[j] = max(t1[j], t1[m - 1] + settle)
    return t0, t1


@njit(cache=True, nogil=True)
def shield_kernel(
    path,  # (m, n) joint positions
    t0,  # (m,) start of each point's time interval (s, after the model stamp)
    t1,  # (m,) end of each point's interval
    margin,  # (m, c) motion bound of capsule c around path point j (m)
    mats,
    axes,
    cap_frames,
    cap_offsets,
    cap_radii,
    centers,  # (k, 3) measured sphere centres at the model stamp
    velocities,  # (k, 3) velocities used for the prediction (zero in worst_case)
    radii,  # (k,) sphere radii + measurement margin
    grow,  # (k,) growth speed of each sphere's radius (m/s)
    normals,  # (p, 3)
    offsets,  # (p,)
    plane_grow,  # plane speed toward the robot (m/s)
    stop_below=-np.inf,  # return as soon as the clearance falls below this
):  # pragma: no cover - compiled
    m = path.shape[0]
    frames, axes_w, origins_w, Tj, Rj, tmp = fk_workspace(path.shape[1])
    segs = np.empty((cap_frames.shape[0], 2, 3))
    segu = np.empty((cap_frames.shape[0], 4))
    speeds = speeds_kernel(velocities)
    best = np.inf
    worst_j = -1
    for j in range(m):
        frames_into(path[j], mats, axes, frames, axes_w, origins_w, Tj, Rj, tmp)
        segments_into(frames, cap_frames, cap_offsets, segs)
        d = point_clearance(segs, t0[j], t1[j], margin, j, cap_radii, centers, velocities,
                            speeds, radii, grow, normals, offsets, plane_grow, segu)  # fmt: skip
        if d < best:
            best = d
            worst_j = j
        if best < stop_below:
            break
    return best, worst_j


@njit(cache=True, nogil=True)
def speeds_kernel(velocities):  # pragma: no cover - compiled
    """(k,) ``|v|`` of each sphere (:func:`point_clearance`'s travel term)."""
    k = velocities.shape[0]
    out = np.empty(k)
    for i in range(k):
        vx, vy, vz = velocities[i, 0], velocities[i, 1], velocities[i, 2]
        out[i] = math.sqrt(vx * vx + vy * vy + vz * vz)
    return out


@njit(cache=True, nogil=True, inline="always")
def point_clearance(
    segs, t0, t1, margin, j, cap_radii, centers, velocities, speeds, radii, grow, normals,
    offsets, plane_grow, segu,
):  # pragma: no cover - compiled  # fmt: skip
    """Smallest clearance of the capsules ``segs`` at path point j over ``[t0, t1]`` (inf: none).

    Arguments as :func:`shield_kernel`'s (``margin`` the whole (m, c) array, row j used);
    ``speeds`` from :func:`speeds_kernel`; ``segu`` (c, 4) scratch.
    """
    nc = cap_radii.shape[0]
    k = centers.shape[0]
    p = offsets.shape[0]
    best = np.inf
    tm = 0.5 * (t0 + t1)
    half = 0.5 * (t1 - t0)
    for c in range(nc):  # each segment's direction and squared length (as _seg_point)
        ux = segs[c, 1, 0] - segs[c, 0, 0]
        uy = segs[c, 1, 1] - segs[c, 0, 1]
        uz = segs[c, 1, 2] - segs[c, 0, 2]
        segu[c, 0], segu[c, 1], segu[c, 2] = ux, uy, uz
        segu[c, 3] = ux * ux + uy * uy + uz * uz
    for i in range(k):
        vx, vy, vz = velocities[i, 0], velocities[i, 1], velocities[i, 2]
        px = centers[i, 0] + vx * tm
        py = centers[i, 1] + vy * tm
        pz = centers[i, 2] + vz * tm
        # ball covering the sphere over [t0, t1]: centre at mid-time, radius grown by
        # the travel to either end plus the bounded error growth up to t1
        rr = radii[i] + half * speeds[i] + grow[i] * t1
        for c in range(nc):
            ax, ay, az = segs[c, 0, 0], segs[c, 0, 1], segs[c, 0, 2]
            ux, uy, uz, uu = segu[c, 0], segu[c, 1], segu[c, 2], segu[c, 3]
            s_ = 0.0
            if uu > 1e-18:
                s_ = ((px - ax) * ux + (py - ay) * uy + (pz - az) * uz) / uu
                s_ = min(max(s_, 0.0), 1.0)
            dx, dy, dz = ax + s_ * ux - px, ay + s_ * uy - py, az + s_ * uz - pz
            d = math.sqrt(dx * dx + dy * dy + dz * dz) - cap_radii[c] - rr - margin[j, c]
            if d < best:
                best = d
    for i in range(p):
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        off = offsets[i] - plane_grow * t1
        for c in range(nc):
            da = nx * segs[c, 0, 0] + ny * segs[c, 0, 1] + nz * segs[c, 0, 2] + off
            db = nx * segs[c, 1, 0] + ny * segs[c, 1, 1] + nz * segs[c, 1, 2] + off
            d = min(da, db) - cap_radii[c] - margin[j, c]
            if d < best:
                best = d
    return best


@njit(cache=True, nogil=True)
def repel_kernel(
    q, mats, axes, cap_frames, cap_offsets, cap_radii, cap_last,
    centers, radii, normals, offsets,
):  # pragma: no cover - compiled  # fmt: skip
    """(n,) gradient ``Jᵀn`` of the smallest capsule–obstacle distance at ``q`` (zeros: none).

    n is the unit direction from the obstacle to the capsule's closest point (a plane: its
    normal); J the point's linear Jacobian (joints ``0..cap_last[c]−1`` move capsule c).
    """
    frames, axes_w, origins_w, Tj, Rj, tmp = fk_workspace(q.shape[0])
    frames_into(q, mats, axes, frames, axes_w, origins_w, Tj, Rj, tmp)
    segs = np.empty((cap_frames.shape[0], 2, 3))
    segments_into(frames, cap_frames, cap_offsets, segs)
    nj = q.shape[0]
    nc = cap_radii.shape[0]
    best = np.inf
    bc = -1
    px = py = pz = 0.0
    dx = dy = dz = 0.0
    for c in range(nc):
        ax, ay, az = segs[c, 0, 0], segs[c, 0, 1], segs[c, 0, 2]
        ux, uy, uz = segs[c, 1, 0] - ax, segs[c, 1, 1] - ay, segs[c, 1, 2] - az
        uu = ux * ux + uy * uy + uz * uz
        for i in range(centers.shape[0]):
            cx, cy, cz = centers[i, 0], centers[i, 1], centers[i, 2]
            s = 0.0
            if uu > 1e-18:
                s = min(max(((cx - ax) * ux + (cy - ay) * uy + (cz - az) * uz) / uu, 0.0), 1.0)
            qx, qy, qz = ax + s * ux, ay + s * uy, az + s * uz
            ex, ey, ez = qx - cx, qy - cy, qz - cz
            dist = math.sqrt(ex * ex + ey * ey + ez * ez)
            d = dist - cap_radii[c] - radii[i]
            if d < best and dist > 1e-9:
                best, bc = d, c
                px, py, pz = qx, qy, qz
                dx, dy, dz = ex / dist, ey / dist, ez / dist
        for i in range(offsets.shape[0]):
            nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
            for e in range(2):
                ex, ey, ez = segs[c, e, 0], segs[c, e, 1], segs[c, e, 2]
                d = nx * ex + ny * ey + nz * ez + offsets[i] - cap_radii[c]
                if d < best:
                    best, bc = d, c
                    px, py, pz = ex, ey, ez
                    dx, dy, dz = nx, ny, nz
    g = np.zeros(nj)
    if bc < 0:
        return g
    for j in range(min(cap_last[bc], nj)):
        # column j of the point Jacobian: axis_j × (p − origin_j); g_j = column · n
        kx, ky, kz = axes_w[j, 0], axes_w[j, 1], axes_w[j, 2]
        rx, ry, rz = px - origins_w[j, 0], py - origins_w[j, 1], pz - origins_w[j, 2]
        g[j] = (ky * rz - kz * ry) * dx + (kz * rx - kx * rz) * dy + (kx * ry - ky * rx) * dz
    return g


@njit(cache=True, nogil=True, inline="always")
def _sign(x):  # pragma: no cover - compiled
    """``np.sign`` of a float (0.0 for ±0, NaN for NaN)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return x if x != x else 0.0


@njit(cache=True, nogil=True)
def evasive_into(
    q_last, v_last, v_candidate, dv, mats, axes, cap_frames, cap_offsets, cap_radii, cap_last,
    centers, radii, normals, offsets, out, kinds,
):  # pragma: no cover - compiled  # fmt: skip
    """The evasive velocities of ``Shield.evasive_velocities`` into ``out`` (3, n); their count.

    ``kinds[i]``: the proposal's index in ``REPEL_SHARES``, or ``PROPOSAL_CONTROLLER``.
    ``centers`` as the repel gradient sees them (predicted or measured); ``dv = a_max·T``.
    """
    n = q_last.shape[0]
    count = 0
    g = repel_kernel(q_last, mats, axes, cap_frames, cap_offsets, cap_radii, cap_last,
                     centers, radii, normals, offsets)  # fmt: skip
    top = -np.inf  # np.max(np.abs(g)), NaN propagating
    for i in range(n):
        top = _fmax(top, abs(g[i]))
    if top > 0.0:
        for s_ in range(len(REPEL_SHARES)):
            lim = REPEL_SHARES[s_] * top
            for i in range(n):
                if abs(g[i]) >= lim:
                    out[count, i] = v_last[i] + dv[i] * _sign(g[i])
                else:  # brake
                    b = abs(v_last[i]) - dv[i]
                    out[count, i] = _sign(v_last[i]) * (b if (b > 0.0 or b != b) else 0.0)
            kinds[count] = s_
            count += 1
    scale = -np.inf  # np.max(np.abs(v_candidate − v_last) / dv)
    for i in range(n):
        scale = _fmax(scale, abs(v_candidate[i] - v_last[i]) / dv[i])
    if scale > 1e-9:
        for i in range(n):
            out[count, i] = v_last[i] + (v_candidate[i] - v_last[i]) / scale
        kinds[count] = PROPOSAL_CONTROLLER
        count += 1
    return count


@njit(cache=True, nogil=True, inline="always")
def _shared_point(
    j, path, t0, t1, margin, sent_segs, memo_d, memo_t1, memo_margin, ws, segs, cand, segu,
    mats, axes, cap_frames, cap_offsets, cap_radii, centers, velocities, speeds, radii, grow,
    normals, offsets, plane_grow,
):  # pragma: no cover - compiled  # fmt: skip
    """:func:`point_clearance` of path point j, a history row's from its memo when valid.

    A history row's clearance depends on the candidate only through its interval end (the
    settle extension) and its motion bound (the row before the candidate): it is reused when
    both are bit-identical to those it was computed with, else computed and stored. The
    candidate's segments (j = h) are kept in ``cand`` (``cand[0, 0, 0]`` NaN: not yet).
    """
    h = sent_segs.shape[0]
    nc = cap_radii.shape[0]
    if j < h:
        same = memo_t1[j] == t1[j]
        for c in range(nc):
            same = same and memo_margin[j, c] == margin[j, c]
        if same:
            return memo_d[j]
        at = sent_segs[j]
    else:
        at = cand if j == h else segs
        if j > h or cand[0, 0, 0] != cand[0, 0, 0]:
            frames, axes_w, origins_w, Tj, Rj, tmp = ws
            frames_into(path[j], mats, axes, frames, axes_w, origins_w, Tj, Rj, tmp)
            segments_into(frames, cap_frames, cap_offsets, at)
    d = point_clearance(at, t0[j], t1[j], margin, j, cap_radii, centers, velocities, speeds,
                        radii, grow, normals, offsets, plane_grow, segu)  # fmt: skip
    if j < h:
        memo_d[j] = d
        memo_t1[j] = t1[j]
        for c in range(nc):
            memo_margin[j, c] = margin[j, c]
    return d


@njit(cache=True, nogil=True)
def _scan(
    path, margin, t0, t1, known, sent_segs, memo_d, memo_t1, memo_margin, ws, segs, cand, segu,
    mats, axes, cap_frames, cap_offsets, cap_radii, centers, velocities, speeds, radii, grow,
    normals, offsets, plane_grow, stop_below, probe, n_probe,
):  # pragma: no cover - compiled  # fmt: skip
    """The check of one candidate's path: (clearance, point), as :func:`shield_kernel`.

    ``known``: each point's clearance computed so far (NaN: not yet; filled in here), so a
    check stopped early can be resumed. ``probe[:n_probe]``: points to look at first; one
    below ``stop_below`` is returned at once — the verdict (verified or not) is the same as
    the in-order scan's, only a failing result's clearance and point are the probe's. A
    verified result is the in-order scan's (the full minimum and its first point).
    """
    m = path.shape[0]
    best = np.inf
    worst_j = -1
    for step in range(n_probe + m):  # the probes, then every point in order
        probing = step < n_probe
        j = probe[step] if probing else step - n_probe
        d = known[j] if 0 <= j < m else 0.0
        if probing and (j < 0 or j >= m or d == d):
            continue  # no such point, or computed already
        if d != d:  # not computed yet (or a NaN clearance: recomputed, the same NaN)
            d = _shared_point(j, path, t0, t1, margin, sent_segs, memo_d, memo_t1, memo_margin,
                              ws, segs, cand, segu, mats, axes, cap_frames, cap_offsets,
                              cap_radii, centers, velocities, speeds, radii, grow, normals,
                              offsets, plane_grow)  # fmt: skip
            known[j] = d
        if probing:
            if d < stop_below:
                return d, j
            continue
        if d < best:
            best = d
            worst_j = j
        if best < stop_below:
            break
    return best, worst_j


@njit(cache=True, nogil=True)
def period_kernel(
    want, q_last, v_last, sent, now_rel, repel_dt,
    lower, upper, vmax, amax, T, i_now, lag, latency, settle, evade,
    rho, mats, axes, cap_frames, cap_offsets, cap_radii, cap_last,
    centers, velocities, radii, grow, normals, offsets, plane_grow, repel_radii, repel_offsets,
    fk_keys, fk_segs,
):  # pragma: no cover - compiled  # fmt: skip
    """The shield's whole period: returns (q, v, clearance, point, proposal, verified).

    1. (q, v) = the controller's ``want`` clamped from the last command (``clamp_into``) and
       checked (:func:`verify_kernel`; verified: the clearance is the full minimum);
    2. if that fails and ``evade``: the proposals of :func:`evasive_into` (repel gradient at
       ``q_last`` against the spheres predicted ``repel_dt`` after the stamp, NaN: as
       measured; ``repel_radii`` / ``repel_offsets``: without the margin), in order, each
       ``q_last + vel·T`` clamped and checked with ``stop_below = 0``: the first verified one
       is returned with its clearance and point and its kind (``proposal``);
    3. none: (q_last, v_last) with the failed check's full minimum and its point, −1.

    The decisions are those of clamp → ``verify_kernel`` → ``evasive_into`` → clamp →
    ``verify_kernel`` composed in Python. Shared: the history rows' kinematics (once, and
    from the previous period: ``fk_keys`` (h + 1, n) / ``fk_segs`` hold the joint rows whose
    capsule segments are known — this period's history and the command it verified, which
    are next period's history) and their clearances (memoised). Work only a verified
    proposal makes unnecessary is left for last: the controller's command is checked up to
    its first failing point and completed to its full minimum only if no proposal verifies;
    a proposal is first checked from that point on (after the point where the proposal
    before it failed): a failing one usually fails there, after one or two points.
    """
    n = q_last.shape[0]
    h = sent.shape[0]
    nc = cap_radii.shape[0]
    q = np.empty(n)
    v = np.empty(n)
    clamp_into(want, q_last, v_last, lower, upper, vmax, amax, T, q, v)
    ws = fk_workspace(n)
    frames, axes_w, origins_w, Tj, Rj, tmp = ws
    sent_segs = np.empty((h, cap_frames.shape[0], 2, 3))
    for j in range(h):
        hit = -1
        for k_ in range(fk_keys.shape[0]):
            kk = (j + 1 + k_) % fk_keys.shape[0]  # last period's row j + 1 first
            same = True
            for i in range(n):
                if fk_keys[kk, i] != sent[j, i]:
                    same = False
                    break
            if same:
                hit = kk
                break
        if hit >= 0:
            sent_segs[j] = fk_segs[hit]
        else:
            frames_into(sent[j], mats, axes, frames, axes_w, origins_w, Tj, Rj, tmp)
            segments_into(frames, cap_frames, cap_offsets, sent_segs[j])
    memo_d = np.empty(h)
    memo_t1 = np.full(h, np.nan)  # nothing memoised yet
    memo_margin = np.empty((h, nc))
    segs = np.empty((cap_frames.shape[0], 2, 3))
    cand = np.full((cap_frames.shape[0], 2, 3), np.nan)
    segu = np.empty((cap_frames.shape[0], 4))
    speeds = speeds_kernel(velocities)
    no_probe = np.empty(0, np.int64)
    # the controller's command: stopped at its first failing point when proposals follow
    # (their verdict decides then), completed to the full minimum if none is verified
    path = path_kernel(sent, q, v, lower, upper, amax, T, 1000)
    margin = margins_kernel(path, rho)
    m = path.shape[0]
    t0, t1 = intervals_kernel(m, T, i_now, now_rel, lag, latency, settle)
    first = np.full(m, np.nan)
    best, point = _scan(
        path, margin, t0, t1, first, sent_segs, memo_d, memo_t1, memo_margin, ws, segs, cand,
        segu, mats, axes, cap_frames, cap_offsets, cap_radii, centers, velocities, speeds,
        radii, grow, normals, offsets, plane_grow, 0.0 if evade else -np.inf, no_probe, 0,
    )  # fmt: skip
    q_out, v_out, proposal, ok = q, v, -1, best >= 0.0
    if not ok and evade:
        q_out, v_out = q_last.copy(), v_last.copy()
        seen = centers
        if repel_dt == repel_dt:  # the spheres where they will be when the command executes
            seen = np.empty_like(centers)
            for i in range(centers.shape[0]):
                for e in range(3):
                    seen[i, e] = centers[i, e] + velocities[i, e] * repel_dt
        props = np.empty((3, n))
        kinds = np.empty(3, np.int64)
        count = evasive_into(q_last, v_last, v, amax * T, mats, axes, cap_frames, cap_offsets,
                             cap_radii, cap_last, seen, repel_radii, normals, repel_offsets,
                             props, kinds)  # fmt: skip
        # a proposal's points from where the controller's command failed on (the people's
        # reach grows with time), after the point where the last failed proposal failed
        probe = np.empty(m - point + 1, np.int64)
        probe[0] = -1  # none yet
        probe[1:] = np.arange(point, m)
        wanted = np.empty(n)
        for p_ in range(count):
            for i in range(n):
                wanted[i] = q_last[i] + props[p_, i] * T
            qe = np.empty(n)
            ve = np.empty(n)
            clamp_into(wanted, q_last, v_last, lower, upper, vmax, amax, T, qe, ve)
            cand[0, 0, 0] = np.nan  # a new candidate
            pe = path_kernel(sent, qe, ve, lower, upper, amax, T, 1000)
            me = margins_kernel(pe, rho)
            t0e, t1e = intervals_kernel(pe.shape[0], T, i_now, now_rel, lag, latency, settle)
            b, j = _scan(
                pe, me, t0e, t1e, np.full(pe.shape[0], np.nan), sent_segs, memo_d, memo_t1,
                memo_margin, ws, segs, cand, segu, mats, axes, cap_frames, cap_offsets,
                cap_radii, centers, velocities, speeds, radii, grow, normals, offsets,
                plane_grow, 0.0, probe, probe.shape[0],
            )  # fmt: skip
            if b >= 0.0:
                q_out, v_out, best, point, proposal, ok = qe, ve, b, j, kinds[p_], True
                break
            probe[0] = j
        if not ok:  # the verdict is the controller's command's: its full minimum
            cand[0, 0, 0] = np.nan
            best, point = _scan(
                path, margin, t0, t1, first, sent_segs, memo_d, memo_t1, memo_margin, ws, segs,
                cand, segu, mats, axes, cap_frames, cap_offsets, cap_radii, centers,
                velocities, speeds, radii, grow, normals, offsets, plane_grow, -np.inf,
                no_probe, 0,
            )  # fmt: skip
    # next period's history: this one's without its oldest row, and the command verified
    if fk_keys.shape[0] == h + 1:
        fk_keys[:h] = sent
        fk_segs[:h] = sent_segs
        fk_keys[h] = np.nan
        if ok and cand[0, 0, 0] == cand[0, 0, 0]:
            fk_keys[h] = q_out
            fk_segs[h] = cand
    return q_out, v_out, best, point, proposal, ok


flush_stale_caches(__name__)  # numba checks only this file (hrc_kinematics._numba_cache)
