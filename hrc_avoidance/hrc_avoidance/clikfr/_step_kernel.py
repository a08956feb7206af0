"""One compiled call per CLIKFR step: kinematics, every row, the switch, the solve, the limits.

Same algorithm, row order and numbers as the numpy reference (the row classes in
``clikfr/rows`` + :func:`~hrc_avoidance.clikfr.solve.solve_weighted_dls` +
:mod:`~hrc_avoidance.clikfr.limits`); ``test_fused_kernel_equals_the_numpy_reference`` checks
it at random states. Why one kernel: on elfin5 with 8 spheres + a plane + 12 joint rows the
numpy path spends ~250 µs per step in Python/numpy overhead (the numbers themselves take a
few µs), of which the LSPB reference sample alone is ~38 µs.

Uses ``hrc_kinematics._kernels.state_kernel`` (the compiled body of ``robot.state``) and the
robot's packed arrays (``robot._mats`` …) so the kinematics run inside this kernel too; the
controller falls back to the numpy path for a robot object without them.

Layout of the packed inputs (indices below are the only place they are defined):

* ``fp`` float parameters, ``ip`` integer parameters (``F_*``, ``I_*``);
* ``lim`` (4, n): lower, upper, v_max, a_max;
* ``planes`` (P, 4): unit normal (toward the robot) and offset;
* ``refp``: with ``I_REF_MODE = 0`` the pose (16, row-major) and twist (6) to track; with 1
  a straight-line LSPB reference: start pose (16), Δp (3), body rotation vector w (3),
  duration, blend fraction, start time (as ``hrc_kinematics.trajectory.LinePoseReference``).
"""

from __future__ import annotations

import math

import numpy as np
from hrc_kinematics._kernels import _perpendicular, state_kernel
from hrc_kinematics._numba_cache import flush_stale_caches
from hrc_kinematics.limits import braking_speed_nb
from numba import njit

from hrc_avoidance.clikfr._kernels import solve_kernel

__all__ = [
    "F_SIZE",
    "INFO_SIZE",
    "I_SIZE",
    "nearest_spheres_kernel",
    "reference_sample_kernel",
    "step_kernel",
]

# fp indices
F_DAMPING = 0
F_GAIN_POS = 1
F_GAIN_ORI = 2
F_FEEDFORWARD = 3
F_SPH_CENTER = 4
F_SPH_CLEAR = 5
F_SPH_GAIN = 6
F_SPH_ALPHA = 7
F_MARGIN = 8
F_HORIZON = 9
F_WEIGHT = 10
F_PL_CENTER = 11
F_PL_CLEAR = 12
F_PL_GAIN = 13
F_PL_ALPHA = 14
F_J_MARGIN = 15
F_J_GAIN = 16
F_J_STOP = 17
F_SWITCH = 18
F_DROPPED_W = 19
F_FR = 20
F_PERIOD = 21
F_TOL = 22
F_T_REF = 23  # reference sample time (s)
F_DT_PRED = 24  # obstacle prediction offset t_eval − stamp (s)
F_FB_SPEED = 25  # cap on ‖K_p e_p‖ (0 = none)
F_FB_RATE = 26  # cap on ‖K_o e_o‖ (0 = none)
F_PAD_TIME = 27  # t_u of the separation pad in the activation distance (s)
F_PAD_EPS = 28  # ε of the pad (relative obstacle-velocity error)
F_PAD_TPRED = 29  # prediction time t_p of the pad (s)
F_SHIFT_ON = 30  # 1: shift the reference by (Δp, ΔR) below (measured offset, smith.py)
F_SHIFT_P = 31  # Δp (3)
F_SHIFT_R = 34  # ΔR (9, row-major)
F_LOOKAHEAD = 43  # > 0: a second sphere block against each path's closest point, ≤ this ahead (s)
F_DROPPED_W_AHEAD = 44  # orientation weight when only far looked-ahead rows make the switch
F_FB_SPEED_NEAR = 45  # cap on ‖K_p e_p‖ while obstacle rows are active (0 = none)
F_RANK_H = 46  # more spheres than k_max: rank by surface distance − speed × this (s)
F_REF_RATE = 47  # mode 1: the sampled twist × this (a time-warped reference; 1 = on time)
F_SIZE = 48
#: A looked-ahead sphere closer than this to the critical point (aimed at it): the row's normal
#: is ċ × capsule axis (out of the path, across the link), not the ill-defined p − c.
AHEAD_EPS = 1e-6
# ip indices
I_VEL_TERM = 0  # 0 correct, 1 thesis, 2 ignore
I_LIMIT_MODE = 1  # 0 box, 1 scale, 2 clip
I_MAX_PASSES = 2
I_REF_MODE = 3  # 0 pose+twist given, 1 line LSPB
I_N_PLANES = 4  # planes in use (rows of ``planes``)
I_SIZE = 5
# info outputs
INFO_WEIGHT_SUM = 0
INFO_PASSES = 1
INFO_DROP = 2
INFO_ACTIVE = 3
INFO_MIN_DIST = 4
INFO_MIN_CAPSULE = 5  # capsule index of the closest pair (−1: none)
INFO_SIZE = 6


@njit(cache=True, nogil=True)
def _so3_exp(wx, wy, wz, R):  # pragma: no cover - compiled
    """Rotation matrix of a rotation vector (as hrc_kinematics.transforms.so3_exp)."""
    th = math.sqrt(wx * wx + wy * wy + wz * wz)
    K = np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])
    if th < 1e-8:
        c1, c2 = 1.0, 0.5
    else:
        c1 = math.sin(th) / th
        c2 = (1.0 - math.cos(th)) / (th * th)
    for i in range(3):
        for j in range(3):
            kk = K[i, 0] * K[0, j] + K[i, 1] * K[1, j] + K[i, 2] * K[2, j]
            R[i, j] = (1.0 if i == j else 0.0) + c1 * K[i, j] + c2 * kk


@njit(cache=True, nogil=True)
def _so3_log(R, out):  # pragma: no cover - compiled
    """Rotation vector of R, angle in [0, π] (as hrc_kinematics.transforms.so3_log)."""
    vx = 0.5 * (R[2, 1] - R[1, 2])
    vy = 0.5 * (R[0, 2] - R[2, 0])
    vz = 0.5 * (R[1, 0] - R[0, 1])
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    th = math.atan2(s, c)
    if s < 1e-10 and c > 0.0:
        out[0], out[1], out[2] = vx, vy, vz
        return
    if c < -0.7:
        i = 0
        best = -1e300
        for d in range(3):
            sd = 0.5 * (R[d, d] + R[d, d]) - c
            if sd > best:
                best = sd
                i = d
        k = np.empty(3)
        for r in range(3):
            k[r] = 0.5 * (R[r, i] + R[i, r]) - (c if r == i else 0.0)
        sii = max(k[i], 1e-300)
        nk = 0.0
        for r in range(3):
            k[r] /= math.sqrt(sii)
            nk += k[r] * k[r]
        nk = math.sqrt(nk)
        for r in range(3):
            k[r] /= nk
        if k[0] * vx + k[1] * vy + k[2] * vz < 0.0:
            for r in range(3):
                k[r] = -k[r]
        for r in range(3):
            out[r] = k[r] * th
        return
    f = th / s
    out[0], out[1], out[2] = vx * f, vy * f, vz * f


@njit(cache=True, nogil=True)
def reference_sample_kernel(refp, t, pose, twist):  # pragma: no cover - compiled
    """LinePoseReference.sample(t) from the packed ``refp`` (mode 1) into pose (4,4), twist (6,)."""
    t = t - refp[24]  # t_start
    duration = refp[22]
    blend = refp[23]
    tt = min(max(t, 0.0), duration)
    inside = 0.0 < t < duration
    tb = blend * duration
    V = 1.0 / (duration - tb)
    Acc = V / tb
    if tt < tb:
        s = 0.5 * Acc * tt * tt
        ds = Acc * tt
    elif tt > duration - tb:
        s = 1.0 - 0.5 * Acc * (duration - tt) ** 2
        ds = Acc * (duration - tt)
    else:
        s = V * (tt - 0.5 * tb)
        ds = V
    if not inside:
        ds = 0.0
    R = np.empty((3, 3))
    _so3_exp(s * refp[19], s * refp[20], s * refp[21], R)
    for i in range(4):
        for j in range(4):
            pose[i, j] = 1.0 if i == j else 0.0
    for i in range(3):
        pose[i, 3] = refp[4 * i + 3] + s * refp[16 + i]
        wi = 0.0
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += refp[4 * i + k] * R[k, j]
            pose[i, j] = acc
            wi += refp[4 * i + j] * refp[19 + j]
        twist[i] = ds * refp[16 + i]
        twist[3 + i] = ds * wi


@njit(cache=True, nogil=True, inline="always")
def _sigmoid(delta, activation, alpha):  # pragma: no cover - compiled
    x = min(max(alpha * (delta / activation - 1.0), -60.0), 60.0)
    return 1.0 / (1.0 + math.exp(x))


@njit(cache=True, nogil=True)
def _point_row(axes_w, origins_w, link, px, py, pz, nx, ny, nz, A, r):  # pragma: no cover
    """A[r] = nᵀ J_p for the point p rigid on frame ``link`` (thesis 4.8, 4.20)."""
    n = axes_w.shape[0]
    last = min(link, n)
    for i in range(n):
        A[r, i] = 0.0
    for i in range(last):
        zx, zy, zz = axes_w[i, 0], axes_w[i, 1], axes_w[i, 2]
        dx = px - origins_w[i, 0]
        dy = py - origins_w[i, 1]
        dz = pz - origins_w[i, 2]
        A[r, i] = nx * (zy * dz - zz * dy) + ny * (zz * dx - zx * dz) + nz * (zx * dy - zy * dx)


@njit(cache=True, nogil=True)
def _point_speed(axes_w, origins_w, link, px, py, pz, dq):  # pragma: no cover - compiled
    """‖J_p q̇‖ for the point p rigid on frame ``link`` (thesis 4.8)."""
    n = axes_w.shape[0]
    vx, vy, vz = 0.0, 0.0, 0.0
    for i in range(min(link, n)):
        zx, zy, zz = axes_w[i, 0], axes_w[i, 1], axes_w[i, 2]
        dx = px - origins_w[i, 0]
        dy = py - origins_w[i, 1]
        dz = pz - origins_w[i, 2]
        vx += dq[i] * (zy * dz - zz * dy)
        vy += dq[i] * (zz * dx - zx * dz)
        vz += dq[i] * (zx * dy - zy * dx)
    return math.sqrt(vx * vx + vy * vy + vz * vz)


@njit(cache=True, nogil=True, inline="always")
def _axis_point(segs, j, cx, cy, cz):  # pragma: no cover - compiled
    """The point of capsule j's axis closest to c (4.16–4.18)."""
    ax, ay, az = segs[j, 0, 0], segs[j, 0, 1], segs[j, 0, 2]
    ux = segs[j, 1, 0] - ax
    uy = segs[j, 1, 1] - ay
    uz = segs[j, 1, 2] - az
    uu = ux * ux + uy * uy + uz * uz
    t = 0.0
    if uu > 1e-24:
        t = ((cx - ax) * ux + (cy - ay) * uy + (cz - az) * uz) / uu
        t = min(max(t, 0.0), 1.0)
    return ax + t * ux, ay + t * uy, az + t * uz


@njit(cache=True, nogil=True)
def nearest_spheres_kernel(segs, cap_radii, centers, vel, radii, dtp, h, k):  # pragma: no cover
    """Indices (ascending) of the ``k`` spheres that get rows when there are more than ``k``.

    Ranked by the smallest capsule surface distance of the centre predicted ``dtp`` ahead,
    less the sphere's speed × ``h`` (a fast sphere farther away ranks with a slow near one);
    ties by index. With ``k`` ≥ the sphere count: all of them, in order.
    """
    n_s = centers.shape[0]
    if n_s <= k:
        return np.arange(n_s)
    key = np.empty(n_s)
    for i in range(n_s):
        cx = centers[i, 0] + vel[i, 0] * dtp
        cy = centers[i, 1] + vel[i, 1] * dtp
        cz = centers[i, 2] + vel[i, 2] * dtp
        best = np.inf
        for j in range(cap_radii.shape[0]):
            px, py, pz = _axis_point(segs, j, cx, cy, cz)
            d = math.sqrt((px - cx) ** 2 + (py - cy) ** 2 + (pz - cz) ** 2) - cap_radii[j]
            best = min(best, d)
        speed = math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)
        key[i] = best - radii[i] - speed * h
    idx = np.argsort(key, kind="mergesort")[:k]
    return np.sort(idx)


@njit(cache=True, nogil=True)
def _sphere_row(
    axes_w,
    origins_w,
    segs,
    cap_radii,
    cap_links,
    j,
    cx,
    cy,
    cz,
    px,
    py,
    pz,
    vx,
    vy,
    vz,
    r_sph,
    dq_prev,
    fp,
    vterm,
    widen,
    ahead,
    A,
    b,
    w,
    act,
    r,
):  # pragma: no cover - compiled
    """Row ``r`` for capsule j against a sphere at c with velocity v (SphereRows.fill).

    p is capsule j's axis point closest to c (:func:`_axis_point`, found by the caller).
    Returns the centre-line distance δ and the activation.
    """
    n = dq_prev.shape[0]
    ux = segs[j, 1, 0] - segs[j, 0, 0]
    uy = segs[j, 1, 1] - segs[j, 0, 1]
    uz = segs[j, 1, 2] - segs[j, 0, 2]
    dx, dy, dz = px - cx, py - cy, pz - cz
    delta = math.sqrt(dx * dx + dy * dy + dz * dz)
    wx, wy, wz = vy * uz - vz * uy, vz * ux - vx * uz, vx * uy - vy * ux  # ċ × axis
    ww = math.sqrt(wx * wx + wy * wy + wz * wz)
    if ahead and delta < AHEAD_EPS and ww > 1e-12:  # aimed at the point: across path and axis
        nx, ny, nz = wx / ww, wy / ww, wz / ww
    elif delta > 1e-12:
        nx, ny, nz = dx / delta, dy / delta, dz / delta
    else:  # centre on the axis
        nx, ny, nz = _perpendicular(ux, uy, uz)
    _point_row(axes_w, origins_w, cap_links[j], px, py, pz, nx, ny, nz, A, r)
    n_cdot = nx * vx + ny * vy + nz * vz
    d_s = max(fp[F_SPH_CENTER], cap_radii[j] + r_sph + fp[F_SPH_CLEAR])
    pad = 0.0
    if (ahead or (widen and fp[F_LOOKAHEAD] <= 0.0)) and (
        fp[F_PAD_TIME] > 0.0 or fp[F_PAD_EPS] > 0.0
    ):  # separation pad (SphereRows)
        va = _point_speed(axes_w, origins_w, cap_links[j], px, py, pz, dq_prev)
        vo = math.sqrt(vx * vx + vy * vy + vz * vz)
        t_u = fp[F_PAD_TIME]
        pad = t_u * va + (t_u + fp[F_PAD_EPS] * fp[F_PAD_TPRED]) * vo
    if ahead:  # the miss distance kept grows with the speeds (protective distance)
        d_s += pad
    rate = fp[F_SPH_GAIN] * (d_s - delta)
    if vterm == 0:
        rate += n_cdot
    elif vterm == 1:
        rate -= n_cdot
    b[r] = rate
    adq = 0.0
    for c in range(n):
        adq += A[r, c] * dq_prev[c]
    closing = max(0.0, -(adq - n_cdot))
    activation = d_s + fp[F_MARGIN]
    if widen:
        activation += fp[F_HORIZON] * closing
        if not ahead and fp[F_LOOKAHEAD] <= 0.0:  # with looked-ahead rows: the pad is theirs
            activation += pad
    sig = _sigmoid(delta, activation, fp[F_SPH_ALPHA])
    act[r] = sig
    w[r] = fp[F_WEIGHT] * sig
    return delta, sig


@njit(cache=True, nogil=True)
def step_kernel(
    q,
    dq_prev,
    lim,
    mats,
    axes,
    cap_frames,
    cap_offsets,
    cap_radii,
    cap_links,
    centers,
    radii,
    vel,
    planes,
    refp,
    fp,
    ip,
    k_max,
    p_max,
    A,
    b,
    w,
    act,
    one_sided,
    dist,
    active,
    fixed,
    out,
    info,
):  # pragma: no cover - compiled
    """One CLIKFR step (Algorithm 4.1 steps 4–7) into preallocated buffers.

    Row blocks in ``A, b, w, act`` (fixed count, w = 0 inactive): pose (6), spheres
    (k_max·m, sphere-major), planes (p_max·m), joints (2n: upper then lower). ``dist`` gets
    the surface distance of every sphere and plane row (inf inactive), ``out[0]`` the
    command q, ``out[1]`` its velocity, ``info`` the diagnostics (``INFO_*``).
    """
    n = q.shape[0]
    m = cap_radii.shape[0]
    T = fp[F_PERIOD]
    frames, jac, axes_w, origins_w, segs = state_kernel(q, mats, axes, cap_frames, cap_offsets)
    R_all = A.shape[0]
    for r in range(R_all):
        for i in range(n):
            A[r, i] = 0.0
        b[r] = 0.0
        w[r] = 0.0
        act[r] = 0.0
    n_dist = dist.shape[0]
    for r in range(n_dist):
        dist[r] = np.inf
    weight = fp[F_WEIGHT]
    # Spheres × capsules (SphereRows): row 6 + i·m + j; with the lookahead, the looked-ahead
    # rows (a second SphereRows) at 6 + k_max·m + i·m + j.
    k = min(k_max, centers.shape[0])
    dtp = fp[F_DT_PRED]
    look = fp[F_LOOKAHEAD]
    sel = nearest_spheres_kernel(segs, cap_radii, centers, vel, radii, dtp, fp[F_RANK_H], k_max)
    sw = 0.0  # present sphere and plane activations
    sw_ahead = 0.0  # looked-ahead sphere activations
    for s_ in range(k):  # row slot s_ holds sphere i
        i = sel[s_]
        cx = centers[i, 0] + vel[i, 0] * dtp
        cy = centers[i, 1] + vel[i, 1] * dtp
        cz = centers[i, 2] + vel[i, 2] * dtp
        vx, vy, vz = vel[i, 0], vel[i, 1], vel[i, 2]
        vv = vx * vx + vy * vy + vz * vz
        for j in range(m):
            px, py, pz = _axis_point(segs, j, cx, cy, cz)
            tau = 0.0  # when the path comes closest to the critical point (looked-ahead row)
            if look > 0.0 and vv > 1e-12:
                tau = ((px - cx) * vx + (py - cy) * vy + (pz - cz) * vz) / vv
                tau = min(max(tau, 0.0), look)
            # the present row; beside a looked-ahead row it only guards the distance now
            r = 6 + s_ * m + j
            delta, sig = _sphere_row(
                axes_w, origins_w, segs, cap_radii, cap_links, j, cx, cy, cz, px, py, pz,
                vx, vy, vz, radii[i], dq_prev, fp, ip[I_VEL_TERM], tau <= 0.0, False,
                A, b, w, act, r,
            )  # fmt: skip
            if tau > 0.0:
                r2 = 6 + k_max * m + s_ * m + j
                hx, hy, hz = cx + vx * tau, cy + vy * tau, cz + vz * tau  # centre looked ahead
                qx, qy, qz = _axis_point(segs, j, hx, hy, hz)
                _, sig2 = _sphere_row(
                    axes_w, origins_w, segs, cap_radii, cap_links, j, hx, hy, hz, qx, qy, qz,
                    vx, vy, vz, radii[i], dq_prev, fp, ip[I_VEL_TERM], True, True,
                    A, b, w, act, r2,
                )  # fmt: skip
                # far ahead (the centre looked ahead moves by more than the row's d_s): its
                # own count, for the wrist weight; else it duplicates the present row
                d_base = max(fp[F_SPH_CENTER], cap_radii[j] + radii[i] + fp[F_SPH_CLEAR])
                if math.sqrt(vv) * tau >= d_base:
                    sw_ahead += sig2
                else:
                    sw += sig2
            sw += sig
            dist[s_ * m + j] = delta - cap_radii[j] - radii[i]
    # Planes × capsules (PlaneRows): row 6 + k_max·m + p·m + j.
    base = 6 + k_max * m * (2 if look > 0.0 else 1)
    n_pl = min(p_max, planes.shape[0], ip[I_N_PLANES])
    for p in range(n_pl):
        nx, ny, nz, off = planes[p, 0], planes[p, 1], planes[p, 2], planes[p, 3]
        for j in range(m):
            s_a = segs[j, 0, 0] * nx + segs[j, 0, 1] * ny + segs[j, 0, 2] * nz + off
            s_b = segs[j, 1, 0] * nx + segs[j, 1, 1] * ny + segs[j, 1, 2] * nz + off
            e = 1 if s_b < s_a else 0
            s = s_b if e == 1 else s_a
            r = base + p * m + j
            _point_row(
                axes_w,
                origins_w,
                cap_links[j],
                segs[j, e, 0],
                segs[j, e, 1],
                segs[j, e, 2],
                nx,
                ny,
                nz,
                A,
                r,
            )
            d_p = max(fp[F_PL_CENTER], cap_radii[j] + fp[F_PL_CLEAR])
            b[r] = fp[F_PL_GAIN] * (d_p - s)
            sig = _sigmoid(s, d_p + fp[F_MARGIN], fp[F_PL_ALPHA])
            act[r] = sig
            w[r] = weight * sig
            sw += sig
            dist[k_max * m + p * m + j] = s - cap_radii[j]
    # Joint limits (JointLimitRows): upper rows then lower rows.
    jb = base + p_max * m
    for i in range(n):
        d_up = lim[1, i] - q[i]
        d_lo = q[i] - lim[0, i]
        A[jb + i, i] = -1.0
        A[jb + n + i, i] = 1.0
        b[jb + i] = fp[F_J_GAIN] * (fp[F_J_STOP] - d_up)
        b[jb + n + i] = fp[F_J_GAIN] * (fp[F_J_STOP] - d_lo)
        on_u = 1.0 if d_up < fp[F_J_MARGIN] else 0.0
        on_l = 1.0 if d_lo < fp[F_J_MARGIN] else 0.0
        act[jb + i] = on_u
        act[jb + n + i] = on_l
        w[jb + i] = weight * on_u
        w[jb + n + i] = weight * on_l
    # Functional-redundancy switch (4.51–4.53) and the pose rows (PoseTaskRows).
    near = sw + sw_ahead > fp[F_SWITCH]  # obstacle rows active: the lower feedback cap
    drop = fp[F_FR] > 0.5 and near
    w_rot = fp[F_DROPPED_W] if sw > fp[F_SWITCH] else fp[F_DROPPED_W_AHEAD]
    pose = np.empty((4, 4))
    twist = np.empty(6)
    if ip[I_REF_MODE] == 1:
        reference_sample_kernel(refp, fp[F_T_REF], pose, twist)
        for i in range(6):
            twist[i] *= fp[F_REF_RATE]
    else:
        for i in range(4):
            for j in range(4):
                pose[i, j] = refp[4 * i + j]
        for i in range(6):
            twist[i] = refp[16 + i]
    if fp[F_SHIFT_ON] > 0.5:  # p_d + Δp, ΔR·R_d (smith.reference_shift)
        Rd = pose[:3, :3].copy()
        for i in range(3):
            pose[i, 3] += fp[F_SHIFT_P + i]
            for j in range(3):
                pose[i, j] = (
                    fp[F_SHIFT_R + 3 * i] * Rd[0, j]
                    + fp[F_SHIFT_R + 3 * i + 1] * Rd[1, j]
                    + fp[F_SHIFT_R + 3 * i + 2] * Rd[2, j]
                )
    tool = frames[n + 1]
    Rerr = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            Rerr[i, j] = (
                pose[i, 0] * tool[j, 0] + pose[i, 1] * tool[j, 1] + pose[i, 2] * tool[j, 2]
            )
    eo = np.empty(3)
    _so3_log(Rerr, eo)
    ff = fp[F_FEEDFORWARD] > 0.5
    for i in range(3):
        for c in range(n):
            A[i, c] = jac[i, c]
            A[3 + i, c] = jac[3 + i, c]
        b[i] = fp[F_GAIN_POS] * (pose[i, 3] - tool[i, 3])
        b[3 + i] = fp[F_GAIN_ORI] * eo[i]
        w[i] = 1.0
        w[3 + i] = w_rot if drop else 1.0
    for blk in range(2):
        cap = (fp[F_FB_SPEED_NEAR] if near else fp[F_FB_SPEED]) if blk == 0 else fp[F_FB_RATE]
        size = math.sqrt(b[3 * blk] ** 2 + b[3 * blk + 1] ** 2 + b[3 * blk + 2] ** 2)
        if cap > 0.0 and size > cap:
            for i in range(3 * blk, 3 * blk + 3):
                b[i] *= cap / size
    if ff:
        for i in range(6):
            b[i] += twist[i]
    # Solve (4.50) inside this period's velocity/acceleration box (limit_mode box).
    mode = ip[I_LIMIT_MODE]
    lo = np.empty(n)
    hi = np.empty(n)
    for i in range(n):
        st = lim[3, i] * T
        lo[i] = max(dq_prev[i] - st, -lim[2, i])
        hi[i] = min(dq_prev[i] + st, lim[2, i])
    dq, passes = solve_kernel(
        A,
        b,
        w,
        one_sided,
        fp[F_DAMPING],
        lo,
        hi,
        mode == 0,
        ip[I_MAX_PASSES],
        fp[F_TOL],
        active,
        fixed,
    )
    if mode == 1:  # scale_velocity_change
        s = 1.0
        for i in range(n):
            d = dq[i] - dq_prev[i]
            st = lim[3, i] * T
            if abs(d) > st:
                s = min(s, st / abs(d))
            if d > 0.0:
                s = min(s, (lim[2, i] - dq_prev[i]) / d)
            elif d < 0.0:
                s = min(s, (-lim[2, i] - dq_prev[i]) / d)
        s = max(s, 0.0)
        for i in range(n):
            dq[i] = dq_prev[i] + s * (dq[i] - dq_prev[i])
    # limit_command: position clip, velocity clip with braking bound, acceleration clip.
    for i in range(n):
        lower, upper, vmax, amax = lim[0, i], lim[1, i], lim[2, i], lim[3, i]
        qc = min(max(q[i] + dq[i] * T, lower), upper)
        v = (qc - q[i]) / T
        v_up = min(vmax, braking_speed_nb(upper - q[i], amax, T))
        v_dn = min(vmax, braking_speed_nb(q[i] - lower, amax, T))
        v = min(max(v, -v_dn), v_up)
        a = min(max((v - dq_prev[i]) / T, -amax), amax)
        v = dq_prev[i] + a * T
        out[0, i] = q[i] + v * T
        out[1, i] = v
    n_act = 0
    for r in range(R_all):
        if active[r]:
            n_act += 1
    # Closest pair: spheres first, then planes (ties go to the sphere, as the numpy path).
    ds_best, is_best = np.inf, -1
    for r in range(k_max * m):
        if dist[r] < ds_best:
            ds_best, is_best = dist[r], r
    dp_best, ip_best = np.inf, -1
    for r in range(k_max * m, n_dist):
        if dist[r] < dp_best:
            dp_best, ip_best = dist[r], r - k_max * m
    info[INFO_WEIGHT_SUM] = sw + sw_ahead
    info[INFO_PASSES] = passes
    info[INFO_DROP] = 1.0 if drop else 0.0
    info[INFO_ACTIVE] = n_act
    if ds_best <= dp_best:
        info[INFO_MIN_DIST] = ds_best
        info[INFO_MIN_CAPSULE] = (is_best % m) if is_best >= 0 else -1
    else:
        info[INFO_MIN_DIST] = dp_best
        info[INFO_MIN_CAPSULE] = ip_best % m


flush_stale_caches(__name__)  # numba checks only this file (hrc_kinematics._numba_cache)
