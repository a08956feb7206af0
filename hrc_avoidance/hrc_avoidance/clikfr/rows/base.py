"""Base class of CLIKFR row blocks and the per-step context they read."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Rows", "StepContext", "sigmoid_weight"]

FloatArray = NDArray[np.float64]


def sigmoid_weight(distance: FloatArray, activation: FloatArray, alpha: float) -> FloatArray:
    """Thesis 4.27 / 4.36: ``w = 1 / (1 + exp(α·(δ/δ_act − 1)))`` (0 far, 1 close).

    The thesis centres the sigmoid at δ_act = d_s; here δ_act may be wider (see SphereRows).
    """
    x = np.clip(alpha * (distance / activation - 1.0), -60.0, 60.0)
    return 1.0 / (1.0 + np.exp(x))


@dataclass
class StepContext:
    """Everything a row block reads in one control step (SI units, robot base frame).

    Attributes:
        q: (n,) configuration the kinematics were evaluated at.
        kin: the ``hrc_kinematics`` KinematicState at ``q``.
        seg_a, seg_b: (m, 3) capsule axis endpoints; cap_radii: (m,).
        cap_links: (m,) frame index each capsule is rigid on (for point Jacobians).
        centers, sphere_radii, sphere_vel: (k, 3), (k,), (k, 3) obstacle spheres at the
            evaluation time, with their velocities (m/s).
        planes: obstacle planes.
        dq_prev: (n,) previous joint velocity command (rad/s).
        lower, upper: (n,) joint position limits (rad).
        pose_des, twist_des: reference tool pose (4×4) and twist (6,) at the evaluation time.
        drop_orientation: set by the controller after the switch (4.51–4.53).
        drop_ahead_only: the switch was made only with the looked-ahead rows' activations
            (the present sphere and plane rows alone stay below the threshold).
        obstacles_near: the sphere and plane rows' summed activation exceeds the switch
            threshold (the pose feedback then has ``feedback_speed_near_m_s`` as its cap).
    """

    q: FloatArray
    kin: Any
    seg_a: FloatArray
    seg_b: FloatArray
    cap_radii: FloatArray
    cap_links: NDArray[np.int64]
    centers: FloatArray
    sphere_radii: FloatArray
    sphere_vel: FloatArray
    planes: tuple[Any, ...]
    dq_prev: FloatArray
    lower: FloatArray
    upper: FloatArray
    pose_des: FloatArray
    twist_des: FloatArray
    drop_orientation: bool = False
    drop_ahead_only: bool = False
    obstacles_near: bool = False


class Rows(ABC):
    """A fixed-size block of weighted rows of the CLIKFR least-squares problem.

    Convention, once for all blocks: row ``i`` asks ``A[i]·q̇ = b[i]`` (task rows) or, for
    one-sided blocks, ``A[i]·q̇ ≥ b[i]`` (safety rows), with weight ``w[i] ≥ 0``
    (``0`` = inactive; the row count never changes). q̇ is in rad/s; ``b`` is a rate in the
    row's unit (m/s for distance rows, rad/s for joint rows). The controller minimizes
    ``Σ w_i (A_i q̇ − b_i)² + λ‖q̇‖²`` over the task rows and the violated one-sided rows
    (thesis 4.50 with the rows of 4.49).

    Attributes:
        size: number of rows.
        one_sided: rows are inequalities (only pulled in when violated).
        names: one label per row (for logs).
    """

    size: int
    one_sided: bool
    names: tuple[str, ...]

    @abstractmethod
    def fill(
        self, ctx: StepContext, A: FloatArray, b: FloatArray, w: FloatArray, act: FloatArray
    ) -> None:
        """Write this block's rows into ``A (size, n)``, ``b``, ``w`` and ``act`` (size,).

        ``act`` is the activation in [0, 1] that counts toward the functional-redundancy
        switch (Algorithm 4.1 step 5); ``w`` is the least-squares weight.
        """
