"""Joint-limit rows, two per joint (thesis 4.29–4.32)."""

from __future__ import annotations

import numpy as np

from hrc_avoidance.clikfr.rows.base import FloatArray, Rows, StepContext

__all__ = ["JointLimitRows"]


class JointLimitRows(Rows):
    r"""Push a joint out of the ``d_q`` band next to its limits.

    For joint ``i`` near its upper limit (``q_max − q_i < d_q``, weight on, else 0 — 4.32):
    ``−q̇_i ≥ K_q (d_stop − (q_max − q_i))`` (row ``−e_i``, 4.31); near the lower limit
    ``q̇_i ≥ K_q (d_stop − (q_i − q_min))`` (row ``+e_i``). With ``d_stop = d_q`` this is the
    thesis's ``e_q = d_q − d_qi`` (4.30) as a rate: the joint is pushed out of the band.
    Our default ``d_stop < d_q`` only brakes the approach inside the band (pushing out
    deadlocks against the pose task when the goal itself lies in the band: seen on
    elfin5_dynamic_headon, joint 4 at 174° of 180°, 8 mm short of the goal for ever).

    Attributes:
        n: joints (rows = 2n: upper then lower).
        margin_rad: d_q (activation band); stop_rad: distance below which the joint is
        pushed back; gain: K_q (1/s); weight: row weight when active.
    """

    one_sided = True

    def __init__(
        self,
        n: int,
        *,
        margin_rad: float,
        gain: float,
        weight: float = 1.0,
        stop_rad: float | None = None,
    ) -> None:
        self.n = int(n)
        self.size = 2 * self.n
        self.names = tuple(f"joint{i + 1}.upper" for i in range(n)) + tuple(
            f"joint{i + 1}.lower" for i in range(n)
        )
        self.margin_rad = margin_rad
        self.stop_rad = margin_rad if stop_rad is None else stop_rad
        self.gain = gain
        self.weight = weight
        self._eye = np.eye(self.n)

    def fill(
        self, ctx: StepContext, A: FloatArray, b: FloatArray, w: FloatArray, act: FloatArray
    ) -> None:
        """Rows from ``ctx.q`` and the joint limits."""
        n = self.n
        d_up = ctx.upper - ctx.q
        d_lo = ctx.q - ctx.lower
        A[:n] = -self._eye
        A[n:] = self._eye
        b[:n] = self.gain * (self.stop_rad - d_up)
        b[n:] = self.gain * (self.stop_rad - d_lo)
        on = np.concatenate([d_up < self.margin_rad, d_lo < self.margin_rad]).astype(float)
        act[:] = on
        w[:] = self.weight * on
