"""Compiled check of the safety shield (see hrc_avoidance/SHIELD.md): one call per period.

For every point j of the arm's joint path (commands in flight, the candidate, braking to
rest), every capsule c and every obstacle, the signed distance between the capsule at
``path[j]`` and the obstacle's occupancy over the time interval of that point, minus the
capsule's motion bound ``margin[j, c]``. The smallest value is returned: ≥ 0 means verified.
"""

from __future__ import annotations

import math

import numpy as np
from hrc_kinematics._kernels import state_kernel
from numba import njit


@njit(cache=True, nogil=True)
def _seg_point(ax, ay, az, bx, by, bz, px, py, pz):  # pragma: no cover - compiled
    ux, uy, uz = bx - ax, by - ay, bz - az
    uu = ux * ux + uy * uy + uz * uz
    s = 0.0
    if uu > 1e-18:
        s = ((px - ax) * ux + (py - ay) * uy + (pz - az) * uz) / uu
        s = min(max(s, 0.0), 1.0)
    dx, dy, dz = ax + s * ux - px, ay + s * uy - py, az + s * uz - pz
    return math.sqrt(dx * dx + dy * dy + dz * dz)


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
    m = path.shape[0]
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
    return shield_kernel(path, t0, t1, margin, mats, axes, cap_frames, cap_offsets, cap_radii,
                         centers, velocities, radii, grow, normals, offsets, plane_grow,
                         stop_below)  # fmt: skip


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
    nc = cap_radii.shape[0]
    k = centers.shape[0]
    p = offsets.shape[0]
    best = np.inf
    worst_j = -1
    for j in range(m):
        segs = state_kernel(path[j], mats, axes, cap_frames, cap_offsets)[4]
        tm = 0.5 * (t0[j] + t1[j])
        half = 0.5 * (t1[j] - t0[j])
        for i in range(k):
            vx, vy, vz = velocities[i, 0], velocities[i, 1], velocities[i, 2]
            px = centers[i, 0] + vx * tm
            py = centers[i, 1] + vy * tm
            pz = centers[i, 2] + vz * tm
            # ball covering the sphere over [t0, t1]: centre at mid-time, radius grown by
            # the travel to either end plus the bounded error growth up to t1
            rr = radii[i] + half * math.sqrt(vx * vx + vy * vy + vz * vz) + grow[i] * t1[j]
            for c in range(nc):
                d = (
                    _seg_point(
                        segs[c, 0, 0], segs[c, 0, 1], segs[c, 0, 2],
                        segs[c, 1, 0], segs[c, 1, 1], segs[c, 1, 2], px, py, pz,
                    )
                    - cap_radii[c]
                    - rr
                    - margin[j, c]
                )  # fmt: skip
                if d < best:
                    best = d
                    worst_j = j
        for i in range(p):
            nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
            off = offsets[i] - plane_grow * t1[j]
            for c in range(nc):
                da = nx * segs[c, 0, 0] + ny * segs[c, 0, 1] + nz * segs[c, 0, 2] + off
                db = nx * segs[c, 1, 0] + ny * segs[c, 1, 1] + nz * segs[c, 1, 2] + off
                d = min(da, db) - cap_radii[c] - margin[j, c]
                if d < best:
                    best = d
                    worst_j = j
        if best < stop_below:
            break
    return best, worst_j


@njit(cache=True, nogil=True)
def repel_kernel(
    q, mats, axes, cap_frames, cap_offsets, cap_radii, cap_last,
    centers, radii, normals, offsets,
):  # pragma: no cover - compiled  # fmt: skip
    """(n,) gradient ``Jᵀn`` of the smallest capsule–obstacle distance at ``q`` (zeros: none).

    n is the unit direction from the obstacle to the capsule's closest point (a plane: its
    normal); J the point's linear Jacobian (joints ``0..cap_last[c]−1`` move capsule c).
    """
    _, _, axes_w, origins_w, segs = state_kernel(q, mats, axes, cap_frames, cap_offsets)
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
