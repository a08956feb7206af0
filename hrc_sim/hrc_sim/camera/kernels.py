"""Compiled (numba) ray-casting kernel: one pass over the pixels of each shape's rectangle.

The numpy closed forms in :mod:`hrc_sim.camera.shapes` are the reference; this kernel does
the same arithmetic per pixel without temporaries. Measured on this machine (640×480,
default scene): numpy 105–165 ms a frame (most of it allocating full-image temporaries),
this kernel: see ``hrc bench camera``.

Shapes are packed as ``kinds`` (n,) int64 and ``params`` (n, 16) float64 in the optical frame:
plane (n, d), capsule (a, b, r), box (centre, R row-major, half sizes), cylinder (a, b, r).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from hrc_kinematics._numba_cache import flush_stale_caches
from numpy.typing import NDArray

PLANE, CAPSULE, BOX, CYLINDER = 0, 1, 2, 3


@numba.njit(cache=True, fastmath=False, nogil=True)
def _t_capsule(dx: float, dy: float, dz: float, p: NDArray[np.float64]) -> float:
    ax, ay, az, bx, by, bz, r = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
    bax, bay, baz = bx - ax, by - ay, bz - az
    oax, oay, oaz = -ax, -ay, -az
    baba = bax * bax + bay * bay + baz * baz
    bard = bax * dx + bay * dy + baz * dz
    baoa = bax * oax + bay * oay + baz * oaz
    rdoa = dx * oax + dy * oay + dz * oaz
    oaoa = oax * oax + oay * oay + oaz * oaz
    qa = baba - bard * bard
    qb = baba * rdoa - baoa * bard
    qc = baba * oaoa - baoa * baoa - r * r * baba
    h = qb * qb - qa * qc
    if h < 0.0:
        return math.inf
    if qa <= 1e-12 * baba:  # ray parallel to the axis: the nearer end sphere
        return min(_t_sphere(dx, dy, dz, ax, ay, az, r), _t_sphere(dx, dy, dz, bx, by, bz, r))
    t = (-qb - math.sqrt(h)) / qa
    y = baoa + t * bard
    if 0.0 < y < baba and t > 0.0:
        return t
    if y <= 0.0:
        return _t_sphere(dx, dy, dz, ax, ay, az, r)
    return _t_sphere(dx, dy, dz, bx, by, bz, r)


@numba.njit(cache=True, nogil=True)
def _t_sphere(dx: float, dy: float, dz: float, cx: float, cy: float, cz: float, r: float) -> float:
    cb = -(dx * cx + dy * cy + dz * cz)
    cc = cx * cx + cy * cy + cz * cz - r * r
    hs = cb * cb - cc
    if hs <= 0.0:
        return math.inf
    ts = -cb - math.sqrt(hs)
    return ts if ts > 0.0 else math.inf


@numba.njit(cache=True, nogil=True)
def _t_box(dx: float, dy: float, dz: float, p: NDArray[np.float64]) -> float:
    # Ray origin and direction in box coordinates (R columns are the box axes).
    tmin = -math.inf
    tmax = math.inf
    for k in range(3):
        rk0, rk1, rk2 = p[3 + k], p[6 + k], p[9 + k]  # column k of R
        o = -(p[0] * rk0 + p[1] * rk1 + p[2] * rk2)
        d = dx * rk0 + dy * rk1 + dz * rk2
        h = p[12 + k]
        if d == 0.0:
            if o < -h or o > h:
                return math.inf
            continue
        t1 = (-h - o) / d
        t2 = (h - o) / d
        if t1 > t2:
            t1, t2 = t2, t1
        tmin = max(tmin, t1)
        tmax = min(tmax, t2)
    if tmax >= tmin and tmin > 0.0:
        return tmin
    return math.inf


@numba.njit(cache=True, nogil=True)
def _t_cylinder(dx: float, dy: float, dz: float, p: NDArray[np.float64]) -> float:
    ax, ay, az, bx, by, bz, r = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
    bax, bay, baz = bx - ax, by - ay, bz - az
    ocx, ocy, ocz = -ax, -ay, -az
    baba = bax * bax + bay * bay + baz * baz
    bard = bax * dx + bay * dy + baz * dz
    baoc = bax * ocx + bay * ocy + baz * ocz
    k2 = baba - bard * bard
    k1 = baba * (dx * ocx + dy * ocy + dz * ocz) - baoc * bard
    k0 = baba * (ocx * ocx + ocy * ocy + ocz * ocz) - baoc * baoc - r * r * baba
    h = k1 * k1 - k2 * k0
    if h < 0.0:
        return math.inf
    h = math.sqrt(h)
    if k2 > 0.0:
        t = (-k1 - h) / k2
        y = baoc + t * bard
        if 0.0 < y < baba and t > 0.0:
            return t
    else:
        y = -1.0 if bard > 0 else baba + 1.0
    if bard == 0.0:
        return math.inf
    tc = ((0.0 if y < 0.0 else baba) - baoc) / bard
    if abs(k1 + k2 * tc) < h and tc > 0.0:
        return tc
    return math.inf


@numba.njit(cache=True, nogil=True)
def _t_plane(dx: float, dy: float, dz: float, p: NDArray[np.float64]) -> float:
    dn = dx * p[0] + dy * p[1] + dz * p[2]
    if dn >= 0.0:
        return math.inf
    t = -p[3] / dn
    return t if t > 0.0 else math.inf


@numba.njit(cache=True, nogil=True)
def _cos(kind: int, dx: float, dy: float, dz: float, t: float, p: NDArray[np.float64]) -> float:
    """Cos of the angle between the outward normal at the hit and the ray back to the camera."""
    px, py, pz = dx * t, dy * t, dz * t
    if kind == PLANE:
        nx, ny, nz = p[0], p[1], p[2]
    elif kind == CAPSULE:
        bax, bay, baz = p[3] - p[0], p[4] - p[1], p[5] - p[2]
        baba = bax * bax + bay * bay + baz * baz
        s = ((px - p[0]) * bax + (py - p[1]) * bay + (pz - p[2]) * baz) / baba
        s = min(max(s, 0.0), 1.0)
        nx, ny, nz = px - p[0] - s * bax, py - p[1] - s * bay, pz - p[2] - s * baz
    elif kind == BOX:
        best = -1.0
        nx = ny = nz = 0.0
        for k in range(3):
            rk0, rk1, rk2 = p[3 + k], p[6 + k], p[9 + k]
            q = ((px - p[0]) * rk0 + (py - p[1]) * rk1 + (pz - p[2]) * rk2) / p[12 + k]
            if abs(q) > best:
                best = abs(q)
                sg = 1.0 if q > 0 else -1.0
                nx, ny, nz = sg * rk0, sg * rk1, sg * rk2
    else:
        bax, bay, baz = p[3] - p[0], p[4] - p[1], p[5] - p[2]
        L = math.sqrt(bax * bax + bay * bay + baz * baz)
        ux, uy, uz = bax / L, bay / L, baz / L
        s = (px - p[0]) * ux + (py - p[1]) * uy + (pz - p[2]) * uz
        rx, ry, rz = px - p[0] - s * ux, py - p[1] - s * uy, pz - p[2] - s * uz
        rn = math.sqrt(rx * rx + ry * ry + rz * rz)
        if min(abs(s), abs(L - s)) < abs(p[6] - rn):
            sg = -1.0 if s < L / 2 else 1.0
            nx, ny, nz = sg * ux, sg * uy, sg * uz
        else:
            nx, ny, nz = rx, ry, rz
    nn = math.sqrt(nx * nx + ny * ny + nz * nz)
    if nn == 0.0:
        return 0.0
    return -(nx * dx + ny * dy + nz * dz) / nn


@numba.njit(cache=True, nogil=True)
def cast(
    rd: NDArray[np.float64],
    kinds: NDArray[np.int64],
    params: NDArray[np.float64],
    rects: NDArray[np.int64],
    tbuf: NDArray[np.float64],
    labels: NDArray[np.int16],
    cos_inc: NDArray[np.float64],
) -> None:
    """Fill ``tbuf`` (ray parameter), ``labels`` (shape index, −1 none) and ``cos_inc`` in place.

    Args:
        rd: (H, W, 3) unit ray directions in the optical frame.
        kinds: (n,) shape kinds (PLANE, CAPSULE, BOX, CYLINDER).
        params: (n, 16) packed shape parameters.
        rects: (n, 4) pixel rectangles (v0, v1, u0, u1); empty rectangles are skipped.
        tbuf: (H, W) output, ray parameter of the nearest hit (inf: none).
        labels: (H, W) output, index of the nearest shape.
        cos_inc: (H, W) output, cos of the incidence angle at the hit (0 without a hit).
    """
    H, W = tbuf.shape
    for v in range(H):
        for u in range(W):
            tbuf[v, u] = math.inf
            labels[v, u] = -1
            cos_inc[v, u] = 0.0
    for i in range(kinds.shape[0]):
        k = kinds[i]
        p = params[i]
        for v in range(rects[i, 0], rects[i, 1]):
            for u in range(rects[i, 2], rects[i, 3]):
                dx, dy, dz = rd[v, u, 0], rd[v, u, 1], rd[v, u, 2]
                if k == CAPSULE:
                    t = _t_capsule(dx, dy, dz, p)
                elif k == BOX:
                    t = _t_box(dx, dy, dz, p)
                elif k == PLANE:
                    t = _t_plane(dx, dy, dz, p)
                else:
                    t = _t_cylinder(dx, dy, dz, p)
                if t < tbuf[v, u]:
                    tbuf[v, u] = t
                    labels[v, u] = i
    for v in range(H):
        for u in range(W):
            i = labels[v, u]
            if i >= 0:
                cos_inc[v, u] = _cos(
                    kinds[i], rd[v, u, 0], rd[v, u, 1], rd[v, u, 2], tbuf[v, u], params[i]
                )


@numba.njit(cache=True, nogil=True)
def finish(
    tbuf: NDArray[np.float64],
    labels: NDArray[np.int16],
    cos_inc: NDArray[np.float64],
    rd: NDArray[np.float64],
    rays_z1: NDArray[np.float32],
    z_noise: NDArray[np.float32],
    dropout: NDArray[np.bool_],
    colour_bytes: NDArray[np.uint8],
    gauss_lut: NDArray[np.float32],
    base_rgb: NDArray[np.float32],
    settings: NDArray[np.float64],
    holes: bool,
    xyz: NDArray[np.float32],
    depth: NDArray[np.float32],
    rgb: NDArray[np.uint8],
) -> None:
    """Depth noise, the hole model and shading, written into ``xyz``, ``depth`` and ``rgb``.

    Args:
        tbuf: (H, W) ray parameters from :func:`cast`.
        labels: (H, W) shape index per pixel (−1: none).
        cos_inc: (H, W) cos of the incidence angle.
        rd: (H, W, 3) unit rays.
        rays_z1: (H, W, 3) rays with unit z (``p = ray·Z``).
        z_noise: (H, W) standard normal draws, already scaled by σ_Z/Z² (zero: no noise).
        dropout: (H, W) random dropouts (only used with ``holes``).
        colour_bytes: (H, W, 3) random bytes indexing ``gauss_lut`` (colour noise).
        gauss_lut: (256,) colour-noise values for each byte.
        base_rgb: (n + 1, 3) material colours per shape, last row for "nothing".
        settings: min range, max range, f·B (px·m), cos of the grazing limit, relative
            edge jump, ambient, right-image margin (px).
        holes: apply grazing, stereo-occlusion, edge and dropout holes.
        xyz: (H, W, 3) output points, NaN where invalid.
        depth: (H, W) output depth, NaN where invalid.
        rgb: (H, W, 3) output colour.
    """
    H, W = tbuf.shape
    zmin, zmax, fb, cos_graze, edge_rel, ambient, margin = (
        settings[0],
        settings[1],
        settings[2],
        settings[3],
        settings[4],
        settings[5],
        settings[6],
    )
    n_base = base_rgb.shape[0]
    for v in range(H):
        # Noise-free depth of the row (inf where nothing was hit).
        zrow = np.empty(W)
        for u in range(W):
            zrow[u] = tbuf[v, u] * rd[v, u, 2] if labels[v, u] >= 0 else math.inf
        run_min = math.inf  # min over u' > u of the right-image column u' − f·B/Z(u')
        for u in range(W - 1, -1, -1):
            z = zrow[u]
            ok = labels[v, u] >= 0 and zmin <= z <= zmax
            m = u - fb / z
            if holes and ok:
                if cos_inc[v, u] < cos_graze or dropout[v, u] or run_min < m - margin:
                    ok = False
                else:
                    jump = edge_rel * z
                    if u > 0 and not abs(zrow[u - 1] - z) <= min(jump, edge_rel * zrow[u - 1]):
                        ok = False
                    elif u < W - 1 and not abs(zrow[u + 1] - z) <= min(
                        jump, edge_rel * zrow[u + 1]
                    ):
                        ok = False
                    else:
                        for vv in (v - 1, v + 1):
                            if 0 <= vv < H:
                                zn = tbuf[vv, u] * rd[vv, u, 2] if labels[vv, u] >= 0 else math.inf
                                if not abs(zn - z) <= min(jump, edge_rel * zn):
                                    ok = False
            run_min = min(run_min, m)
            if ok:
                zz = z + z * z * z_noise[v, u]
                depth[v, u] = zz
                for k in range(3):
                    xyz[v, u, k] = rays_z1[v, u, k] * zz
            else:
                depth[v, u] = math.nan
                for k in range(3):
                    xyz[v, u, k] = math.nan
            i = labels[v, u]
            if i < 0:
                i = n_base - 1
            shade = ambient + (1.0 - ambient) * min(max(cos_inc[v, u], 0.0), 1.0)
            for k in range(3):
                c = base_rgb[i, k] * shade + gauss_lut[colour_bytes[v, u, k]]
                c = math.floor(c + 0.5)
                rgb[v, u, k] = 0 if c < 0 else (255 if c > 255 else np.uint8(c))


flush_stale_caches(__name__)  # numba checks only this file (hrc_kinematics._numba_cache)
