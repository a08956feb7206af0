"""Weighted damped least squares with one-sided rows (thesis 4.50 / 4.51 + active set)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["SolveResult", "solve_weighted_dls"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class SolveResult:
    """q̇ (rad/s), which one-sided rows ended up active, and the number of passes."""

    dq: FloatArray
    active: BoolArray
    passes: int


def _solve(H: FloatArray, g: FloatArray) -> FloatArray:
    try:
        return np.linalg.solve(H, g)
    except np.linalg.LinAlgError:  # λ = 0 at an exact singularity
        return np.linalg.lstsq(H, g, rcond=None)[0]


def solve_weighted_dls(
    A: FloatArray, b: FloatArray, w: FloatArray, one_sided: BoolArray, damping: float,
    *, max_passes: int = 4, tol: float = 1e-9,
) -> SolveResult:
    r"""Minimize ``Σ_{i∈E∪S} w_i (A_i q̇ − b_i)² + λ‖q̇‖²``.

    ``E`` are the equality rows (``one_sided`` false); ``S`` starts empty and collects the
    one-sided rows ``A_i q̇ ≥ b_i`` (w > 0) that the current solution violates, until none
    is violated or ``max_passes`` is used (rows never leave ``S``, so this terminates).
    Each pass is thesis 4.50: ``q̇ = (AᵀWA + λI)⁻¹ AᵀW b`` over the chosen rows.
    """
    n = A.shape[1]
    eq = (~one_sided) & (w > 0)
    We = w * eq
    H = (A.T * We) @ A + damping * np.eye(n)
    g = A.T @ (We * b)
    dq = _solve(H, g)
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
        dq = _solve(H, g)
        passes += 1
    return SolveResult(dq=dq, active=active, passes=passes)
