"""Weighted damped least squares with one-sided rows and a joint-velocity box (thesis 4.50/4.51)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["SolveResult", "solve_box_dls", "solve_weighted_dls"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
_EMPTY = np.zeros(0)


@dataclass(frozen=True)
class SolveResult:
    """q̇ (rad/s), which one-sided rows ended up active, the passes, joints at a bound."""

    dq: FloatArray
    active: BoolArray
    passes: int
    at_bound: BoolArray


def _solve(H: FloatArray, g: FloatArray) -> FloatArray:
    try:
        return np.linalg.solve(H, g)
    except np.linalg.LinAlgError:  # λ = 0 at an exact singularity
        return np.linalg.lstsq(H, g, rcond=None)[0]


def solve_box_dls(
    H: FloatArray, g: FloatArray, lo: FloatArray | None, hi: FloatArray | None
) -> tuple[FloatArray, BoolArray]:
    """Minimize ``½xᵀHx − gᵀx`` with ``lo ≤ x ≤ hi`` by fixing violated variables at bounds.

    Each pass clamps the variables outside the box and re-solves for the free ones
    (``H_ff x_f = g_f − H_fb x_b``); at most n passes. Variables are never released, so
    the result is feasible and usually, not always, the exact box optimum.
    """
    x = _solve(H, g)
    fixed = np.zeros(x.size, dtype=bool)
    if lo is None or hi is None:
        return x, fixed
    for _ in range(x.size):
        out = ~fixed & ((x < lo) | (x > hi))
        if not out.any():
            break
        x = np.where(out, np.clip(x, lo, hi), x)
        fixed |= out
        free = ~fixed
        if not free.any():
            break
        rhs = g[free] - H[np.ix_(free, fixed)] @ x[fixed]
        x[free] = _solve(H[np.ix_(free, free)], rhs)
    return x, fixed


def solve_weighted_dls(
    A: FloatArray,
    b: FloatArray,
    w: FloatArray,
    one_sided: BoolArray,
    damping: float,
    *,
    lo: FloatArray | None = None,
    hi: FloatArray | None = None,
    max_passes: int = 8,
    tol: float = 1e-9,
    compiled: bool = True,
) -> SolveResult:
    r"""Minimize ``Σ_{i∈E∪S} w_i (A_i q̇ − b_i)² + λ‖q̇‖²`` subject to ``lo ≤ q̇ ≤ hi``.

    ``E`` are the equality rows (``one_sided`` false); ``S`` starts empty and collects the
    one-sided rows ``A_i q̇ ≥ b_i`` (w > 0) that the current solution violates, until none
    is violated or ``max_passes`` is used (rows never leave ``S``, so this terminates).
    Each pass is thesis 4.50, ``q̇ = (AᵀWA + λI)⁻¹ AᵀW b`` over the chosen rows, solved
    inside the box (the velocity and acceleration limits of this period, 4.58–4.59) so that
    the other joints make up for a saturated one instead of the whole motion being scaled.
    With ``damping > 0`` and ``compiled`` the numba kernel runs (same algorithm, Cholesky);
    otherwise this numpy reference.
    """
    n = A.shape[1]
    if compiled and damping > 0.0:
        from hrc_avoidance.clikfr._kernels import solve_kernel

        active = np.zeros(A.shape[0], dtype=np.bool_)
        fixed = np.zeros(n, dtype=np.bool_)
        use_box = lo is not None and hi is not None
        lo_a = lo if use_box else _EMPTY
        hi_a = hi if use_box else _EMPTY
        dq, passes = solve_kernel(
            A,
            b,
            w,
            one_sided,
            float(damping),
            lo_a,
            hi_a,
            use_box,
            int(max_passes),
            float(tol),
            active,
            fixed,
        )
        return SolveResult(dq=dq, active=active, passes=int(passes), at_bound=fixed)
    eq = (~one_sided) & (w > 0)
    We = w * eq
    H = (A.T * We) @ A + damping * np.eye(n)
    g = A.T @ (We * b)
    dq, fixed = solve_box_dls(H, g, lo, hi)
    active = np.zeros(A.shape[0], dtype=bool)
    cand = one_sided & (w > 0)
    passes = 1
    while passes <= max_passes:
        viol = cand & ~active & (A @ dq < b - tol)
        if not viol.any():
            break
        active |= viol
        Wa = w * viol
        H = H + (A.T * Wa) @ A
        g = g + A.T @ (Wa * b)
        dq, fixed = solve_box_dls(H, g, lo, hi)
        passes += 1
    return SolveResult(dq=dq, active=active, passes=passes, at_bound=fixed)
