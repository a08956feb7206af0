"""Tool-pose references and pose errors (thesis Algorithm 4.1 step 2, LSPB)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PoseSample:
    """Reference tool pose (4×4, base frame) and twist ``[v; ω]`` (m/s, rad/s) at one instant."""

    pose: FloatArray
    twist: FloatArray
