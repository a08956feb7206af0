"""Compiled (numba) hot path of :func:`hrc_avoidance.clikfr.solve.solve_weighted_dls`.

Same algorithm as the numpy reference in ``solve.py`` (which is kept for λ = 0, where the
normal matrix may be singular and Cholesky does not apply); a test checks they agree.
Measured on elfin5 with 45 rows: numpy ≈ 200 µs per step for the solve, this ≈ 10 µs.
"""

from __future__ import annotations

import numpy as np
from hrc_kinematics._numba_cache import flush_stale_caches
from numba import njit

__all__ = ["solve_kernel"]


@njit(cache=True)
def _chol_solve(H, g, idx):  # pragma: no cover - compiled
    """Solve H[idx, idx] x = g[idx] by Cholesky (H symmetric positive definite)."""
    m = idx.size
    L = np.zeros((m, m))
    for i in range(m):
        for j in range(i + 1):
            s = H[idx[i], idx[j]]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                L[i, i] = np.sqrt(max(s, 1e-300))
            else:
                L[i, j] = s / L[j, j]
    y = np.empty(m)
    for i in range(m):
        s = g[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
    x = np.empty(m)
    for i in range(m - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, m):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
    return x


@njit(cache=True)
def _box(H, g, lo, hi, use_box, fixed):  # pragma: no cover - compiled
    n = g.size
    fixed[:] = False
    x = _chol_solve(H, g, np.arange(n))
    if not use_box:
        return x
    for _ in range(n):
        changed = False
        for i in range(n):
            if not fixed[i] and (x[i] < lo[i] or x[i] > hi[i]):
                x[i] = min(max(x[i], lo[i]), hi[i])
                fixed[i] = True
                changed = True
        if not changed:
            break
        free = np.where(~fixed)[0]
        if free.size == 0:
            break
        rhs = np.empty(free.size)
        for a in range(free.size):
            s = g[free[a]]
            for j in range(n):
                if fixed[j]:
                    s -= H[free[a], j] * x[j]
            rhs[a] = s
        xf = _chol_solve(H, rhs, free)
        for a in range(free.size):
            x[free[a]] = xf[a]
    return x


@njit(cache=True)
def solve_kernel(
    A, b, w, one_sided, damping, lo, hi, use_box, max_passes, tol, active, fixed
):  # pragma: no cover
    """Weighted DLS + one-sided active set + velocity box; returns (q̇, passes)."""
    R, n = A.shape
    H = np.zeros((n, n))
    g = np.zeros(n)
    for i in range(n):
        H[i, i] = damping
    for r in range(R):
        if not one_sided[r] and w[r] > 0.0:
            for i in range(n):
                wa = w[r] * A[r, i]
                g[i] += wa * b[r]
                for j in range(n):
                    H[i, j] += wa * A[r, j]
    dq = _box(H, g, lo, hi, use_box, fixed)
    active[:] = False
    passes = 1
    while passes <= max_passes:
        added = False
        for r in range(R):
            if one_sided[r] and w[r] > 0.0 and not active[r]:
                s = 0.0
                for i in range(n):
                    s += A[r, i] * dq[i]
                if s < b[r] - tol:
                    active[r] = True
                    added = True
                    for i in range(n):
                        wa = w[r] * A[r, i]
                        g[i] += wa * b[r]
                        for j in range(n):
                            H[i, j] += wa * A[r, j]
        if not added:
            break
        dq = _box(H, g, lo, hi, use_box, fixed)
        passes += 1
    return dq, passes


flush_stale_caches(__name__)  # numba checks only this file (hrc_kinematics._numba_cache)
