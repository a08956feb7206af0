"""Compiled numba kernels (``cache=True``, ``nogil=True``) behind :mod:`hrc_kinematics`.

Callers always pass C-contiguous float64 / int64 arrays, so each kernel compiles one
signature once per machine (then loads from the numba cache).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hrc_kinematics._numba_cache import flush_stale_caches

_EPS = 1e-12


@njit(cache=True, nogil=True)
def _mat4(A, B, out):  # pragma: no cover - compiled
    for i in range(4):
        for j in range(4):
            s = 0.0
            for k in range(4):
                s += A[i, k] * B[k, j]
            out[i, j] = s


@njit(cache=True, nogil=True)
def fk_workspace(n):  # pragma: no cover - compiled
    """Scratch arrays of :func:`frames_into` for an n-joint chain, ready to be reused."""
    frames = np.zeros((n + 2, 4, 4))
    for i in range(4):
        frames[0, i, i] = 1.0
    Rj = np.zeros((4, 4))
    Rj[3, 3] = 1.0
    return frames, np.empty((n, 3)), np.empty((n, 3)), np.empty((4, 4)), Rj, np.empty((4, 4))


@njit(cache=True, nogil=True, inline="always")
def _mat4_affine(A, B, out):  # pragma: no cover - compiled
    """:func:`_mat4` of two affine matrices (last rows exactly (0, 0, 0, 1)), bit-identical.

    The skipped terms add ±0.0 to a sum started at +0.0 (never −0.0), so no bit changes.
    """
    for i in range(3):
        a0, a1, a2, a3 = A[i, 0], A[i, 1], A[i, 2], A[i, 3]
        out[i, 0] = 0.0 + a0 * B[0, 0] + a1 * B[1, 0] + a2 * B[2, 0]
        out[i, 1] = 0.0 + a0 * B[0, 1] + a1 * B[1, 1] + a2 * B[2, 1]
        out[i, 2] = 0.0 + a0 * B[0, 2] + a1 * B[1, 2] + a2 * B[2, 2]
        out[i, 3] = 0.0 + a0 * B[0, 3] + a1 * B[1, 3] + a2 * B[2, 3] + a3
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0


@njit(cache=True, nogil=True)
def _affine(mats):  # pragma: no cover - compiled
    """True when every matrix's last row is exactly (0, 0, 0, 1) (rigid transforms)."""
    for i in range(mats.shape[0]):
        if not (mats[i, 3, 0] == 0.0 and mats[i, 3, 1] == 0.0 and mats[i, 3, 2] == 0.0
                and mats[i, 3, 3] == 1.0):  # fmt: skip
            return False
    return True


@njit(cache=True, nogil=True)
def frames_into(q, mats, axes, frames, axes_w, origins_w, Tj, Rj, tmp):  # pragma: no cover
    """All frames and the joint axes/origins (world) into a :func:`fk_workspace`.

    With finite entries and affine ``mats`` (always, for a chain of rigid transforms) the
    products skip the terms that are known zeros (:func:`_mat4_affine`, the same bits).
    """
    n = q.shape[0]
    affine = _affine(mats)
    for i in range(n):
        if affine:
            _mat4_affine(frames[i], mats[i], Tj)
        else:
            _mat4(frames[i], mats[i], Tj)
        kx, ky, kz = axes[i, 0], axes[i, 1], axes[i, 2]
        for r in range(3):
            axes_w[i, r] = Tj[r, 0] * kx + Tj[r, 1] * ky + Tj[r, 2] * kz
            origins_w[i, r] = Tj[r, 3]
        c = math.cos(q[i])
        s = math.sin(q[i])
        v = 1.0 - c
        Rj[0, 0] = c + kx * kx * v
        Rj[0, 1] = kx * ky * v - kz * s
        Rj[0, 2] = kx * kz * v + ky * s
        Rj[1, 0] = ky * kx * v + kz * s
        Rj[1, 1] = c + ky * ky * v
        Rj[1, 2] = ky * kz * v - kx * s
        Rj[2, 0] = kz * kx * v - ky * s
        Rj[2, 1] = kz * ky * v + kx * s
        Rj[2, 2] = c + kz * kz * v
        if affine:
            _mat4_affine(Tj, Rj, tmp)
            _mat4_affine(tmp, mats[n + i], frames[i + 1])
        else:
            _mat4(Tj, Rj, tmp)
            _mat4(tmp, mats[n + i], frames[i + 1])
    if affine:
        _mat4_affine(frames[n], mats[2 * n], frames[n + 1])
    else:
        _mat4(frames[n], mats[2 * n], frames[n + 1])


@njit(cache=True, nogil=True, inline="always")
def segments_into(frames, cap_frames, cap_offsets, segs):  # pragma: no cover - compiled
    """(c, 2, 3) capsule segment end points (world) from the frames of :func:`frames_into`."""
    for c_ in range(cap_frames.shape[0]):
        for e in range(2):
            f = cap_frames[c_, e]
            ox, oy, oz = cap_offsets[c_, e, 0], cap_offsets[c_, e, 1], cap_offsets[c_, e, 2]
            for r in range(3):
                segs[c_, e, r] = (
                    frames[f, r, 0] * ox
                    + frames[f, r, 1] * oy
                    + frames[f, r, 2] * oz
                    + frames[f, r, 3]
                )


@njit(cache=True, nogil=True)
def state_kernel(q, mats, axes, cap_frames, cap_offsets):  # pragma: no cover - compiled
    """All frames, joint axes/origins (world), tool Jacobian (thesis 4.8) and capsule segments.

    ``mats`` (2n+1, 4, 4) packs pre_1..pre_n, post_1..post_n and the tool (one argument
    instead of three keeps the call overhead down). Allocation-free pieces for repeated use:
    :func:`fk_workspace`, :func:`frames_into`, :func:`segments_into`.
    """
    n = q.shape[0]
    frames, axes_w, origins_w, Tj, Rj, tmp = fk_workspace(n)
    frames_into(q, mats, axes, frames, axes_w, origins_w, Tj, Rj, tmp)
    jac = np.empty((6, n))
    pe = frames[n + 1, :3, 3]
    for i in range(n):
        zx, zy, zz = axes_w[i, 0], axes_w[i, 1], axes_w[i, 2]
        dx = pe[0] - origins_w[i, 0]
        dy = pe[1] - origins_w[i, 1]
        dz = pe[2] - origins_w[i, 2]
        jac[0, i] = zy * dz - zz * dy
        jac[1, i] = zz * dx - zx * dz
        jac[2, i] = zx * dy - zy * dx
        jac[3, i] = zx
        jac[4, i] = zy
        jac[5, i] = zz
    segs = np.empty((cap_frames.shape[0], 2, 3))
    segments_into(frames, cap_frames, cap_offsets, segs)
    return frames, jac, axes_w, origins_w, segs


@njit(cache=True, nogil=True)
def point_jacobians_kernel(axes_w, origins_w, links, points):  # pragma: no cover - compiled
    """(k, 3, n) linear Jacobians of world points rigid on frames ``links`` (thesis 4.8, 4.20)."""
    n = axes_w.shape[0]
    k = points.shape[0]
    out = np.zeros((k, 3, n))
    for j in range(k):
        last = min(links[j], n)
        px, py, pz = points[j, 0], points[j, 1], points[j, 2]
        for i in range(last):
            zx, zy, zz = axes_w[i, 0], axes_w[i, 1], axes_w[i, 2]
            dx = px - origins_w[i, 0]
            dy = py - origins_w[i, 1]
            dz = pz - origins_w[i, 2]
            out[j, 0, i] = zy * dz - zz * dy
            out[j, 1, i] = zz * dx - zx * dz
            out[j, 2, i] = zx * dy - zy * dx
    return out


@njit(cache=True, nogil=True, inline="always")
def _perpendicular(ux, uy, uz):  # pragma: no cover - compiled
    """A unit vector perpendicular to u (u may be zero: then +z)."""
    nu = math.sqrt(ux * ux + uy * uy + uz * uz)
    if nu < _EPS:
        return 0.0, 0.0, 1.0
    ux, uy, uz = ux / nu, uy / nu, uz / nu
    # cross with the world axis least aligned with u
    if abs(ux) <= abs(uy) and abs(ux) <= abs(uz):
        wx, wy, wz = 0.0, uz, -uy
    elif abs(uy) <= abs(uz):
        wx, wy, wz = -uz, 0.0, ux
    else:
        wx, wy, wz = uy, -ux, 0.0
    nw = math.sqrt(wx * wx + wy * wy + wz * wz)
    return wx / nw, wy / nw, wz / nw


@njit(cache=True, nogil=True, inline="always")
def _axis_closest(ax, ay, az, ux, uy, uz, uu, cx, cy, cz):  # pragma: no cover - compiled
    """Axis parameter t, axis point p and ‖p − c‖ for centre c (thesis 4.16–4.18)."""
    t = 0.0
    if uu > _EPS * _EPS:
        t = ((cx - ax) * ux + (cy - ay) * uy + (cz - az) * uz) / uu  # l_par (4.17)
        t = min(max(t, 0.0), 1.0)  # clamp (4.18)
    px = ax + t * ux
    py = ay + t * uy
    pz = az + t * uz
    dx = px - cx
    dy = py - cy
    dz = pz - cz
    return t, px, py, pz, dx, dy, dz, math.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True, nogil=True)
def min_distances_kernel(segs, r_cap, centers, radii, planes):  # pragma: no cover - compiled
    """(smallest capsule–sphere, smallest capsule–plane) surface distance (inf: none).

    ``segs`` (m, 2, 3) capsule axes, ``planes`` (P, 4) unit normal and offset (signed
    distance n·x + d). The sphere distances are :func:`capsule_sphere_kernel`'s, bit for bit;
    a capsule is nearest a plane at one of its axis ends.
    """
    ds = np.inf
    for i in range(segs.shape[0]):
        ax, ay, az = segs[i, 0, 0], segs[i, 0, 1], segs[i, 0, 2]
        ux = segs[i, 1, 0] - ax
        uy = segs[i, 1, 1] - ay
        uz = segs[i, 1, 2] - az
        uu = ux * ux + uy * uy + uz * uz
        for j in range(centers.shape[0]):
            dd = _axis_closest(ax, ay, az, ux, uy, uz, uu,
                               centers[j, 0], centers[j, 1], centers[j, 2])[7]  # fmt: skip
            ds = min(ds, dd - r_cap[i] - radii[j])
    dp = np.inf
    for p in range(planes.shape[0]):
        nx, ny, nz, off = planes[p, 0], planes[p, 1], planes[p, 2], planes[p, 3]
        for i in range(segs.shape[0]):
            s_a = segs[i, 0, 0] * nx + segs[i, 0, 1] * ny + segs[i, 0, 2] * nz + off
            s_b = segs[i, 1, 0] * nx + segs[i, 1, 1] * ny + segs[i, 1, 2] * nz + off
            dp = min(dp, min(s_a, s_b) - r_cap[i])
    return ds, dp


@njit(cache=True, nogil=True)
def capsule_sphere_kernel(a, b, r_cap, centers, radii):  # pragma: no cover - compiled
    """Capsule–sphere signed surface distances and closest points (thesis 4.16–4.19)."""
    m = a.shape[0]
    k = centers.shape[0]
    dist = np.empty((m, k))
    tpar = np.empty((m, k))
    poa = np.empty((m, k, 3))
    poc = np.empty((m, k, 3))
    pos = np.empty((m, k, 3))
    nrm = np.empty((m, k, 3))
    for i in range(m):
        ux = b[i, 0] - a[i, 0]
        uy = b[i, 1] - a[i, 1]
        uz = b[i, 2] - a[i, 2]
        uu = ux * ux + uy * uy + uz * uz
        for j in range(k):
            t, px, py, pz, dx, dy, dz, dd = _axis_closest(
                a[i, 0], a[i, 1], a[i, 2], ux, uy, uz, uu, centers[j, 0], centers[j, 1],
                centers[j, 2],
            )  # fmt: skip
            if dd > _EPS:
                nx, ny, nz = dx / dd, dy / dd, dz / dd
            else:  # centre on the axis: any direction normal to the axis
                nx, ny, nz = _perpendicular(ux, uy, uz)
            dist[i, j] = dd - r_cap[i] - radii[j]
            tpar[i, j] = t
            poa[i, j, 0], poa[i, j, 1], poa[i, j, 2] = px, py, pz
            poc[i, j, 0] = px - r_cap[i] * nx
            poc[i, j, 1] = py - r_cap[i] * ny
            poc[i, j, 2] = pz - r_cap[i] * nz
            pos[i, j, 0] = centers[j, 0] + radii[j] * nx
            pos[i, j, 1] = centers[j, 1] + radii[j] * ny
            pos[i, j, 2] = centers[j, 2] + radii[j] * nz
            nrm[i, j, 0], nrm[i, j, 1], nrm[i, j, 2] = nx, ny, nz
    return dist, tpar, poa, poc, pos, nrm


@njit(cache=True, nogil=True)
def capsule_capsule_kernel(a1, b1, r1, a2, b2, r2):  # pragma: no cover - compiled
    """Pairwise capsule–capsule distances via segment–segment closest points (Ericson 5.1.9)."""
    m1 = a1.shape[0]
    m2 = a2.shape[0]
    dist = np.empty((m1, m2))
    q1 = np.empty((m1, m2, 3))
    q2 = np.empty((m1, m2, 3))
    s_out = np.empty((m1, m2))
    t_out = np.empty((m1, m2))
    d1 = np.empty(3)
    d2 = np.empty(3)
    rr = np.empty(3)
    c1 = np.empty(3)
    c2 = np.empty(3)
    for i in range(m1):
        for j in range(m2):
            for r in range(3):
                d1[r] = b1[i, r] - a1[i, r]
                d2[r] = b2[j, r] - a2[j, r]
                rr[r] = a1[i, r] - a2[j, r]
            A = d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]
            E = d2[0] * d2[0] + d2[1] * d2[1] + d2[2] * d2[2]
            F = d2[0] * rr[0] + d2[1] * rr[1] + d2[2] * rr[2]
            tiny = _EPS * _EPS
            if A <= tiny and E <= tiny:
                s = 0.0
                t = 0.0
            elif A <= tiny:
                s = 0.0
                t = min(max(F / E, 0.0), 1.0)
            else:
                C = d1[0] * rr[0] + d1[1] * rr[1] + d1[2] * rr[2]
                if E <= tiny:
                    t = 0.0
                    s = min(max(-C / A, 0.0), 1.0)
                else:
                    B = d1[0] * d2[0] + d1[1] * d2[1] + d1[2] * d2[2]
                    den = A * E - B * B
                    s = min(max((B * F - C * E) / den, 0.0), 1.0) if den > 1e-14 * A * E else 0.0
                    t = (B * s + F) / E
                    if t < 0.0:
                        t = 0.0
                        s = min(max(-C / A, 0.0), 1.0)
                    elif t > 1.0:
                        t = 1.0
                        s = min(max((B - C) / A, 0.0), 1.0)
            for r in range(3):
                c1[r] = a1[i, r] + s * d1[r]
                c2[r] = a2[j, r] + t * d2[r]
            dx, dy, dz = c1[0] - c2[0], c1[1] - c2[1], c1[2] - c2[2]
            dd = math.sqrt(dx * dx + dy * dy + dz * dz)
            if dd > _EPS:
                nx, ny, nz = dx / dd, dy / dd, dz / dd
            else:
                ux, uy, uz = d1[0], d1[1], d1[2]
                if A <= tiny:
                    ux, uy, uz = d2[0], d2[1], d2[2]
                nx, ny, nz = _perpendicular(ux, uy, uz)
            dist[i, j] = dd - r1[i] - r2[j]
            q1[i, j, 0] = c1[0] - r1[i] * nx
            q1[i, j, 1] = c1[1] - r1[i] * ny
            q1[i, j, 2] = c1[2] - r1[i] * nz
            q2[i, j, 0] = c2[0] + r2[j] * nx
            q2[i, j, 1] = c2[1] + r2[j] * ny
            q2[i, j, 2] = c2[2] + r2[j] * nz
            s_out[i, j] = s
            t_out[i, j] = t
    return dist, q1, q2, s_out, t_out


flush_stale_caches(__name__)  # numba checks only this file (hrc_kinematics._numba_cache)
