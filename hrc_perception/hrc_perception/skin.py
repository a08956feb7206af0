"""Skin colour in YCbCr (thesis 3.3–3.5): a per-point test, not a person detector on its own."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["rgb_to_ycbcr", "skin_mask"]

# Thesis 3.3 (ITU-R BT.601, full range), rows Y, Cb, Cr.
_M = np.array(
    [[0.299, 0.587, 0.114], [-0.169, -0.331, 0.500], [0.500, -0.419, -0.081]], dtype=np.float32
)
_OFFSET = np.array([0.0, 128.0, 128.0], dtype=np.float32)


def rgb_to_ycbcr(rgb: NDArray[np.uint8]) -> NDArray[np.float32]:
    """RGB (…, 3) uint8 → YCbCr (…, 3) float32 in 0..255 (thesis 3.3)."""
    return rgb.astype(np.float32) @ _M.T + _OFFSET


def skin_mask(
    rgb: NDArray[np.uint8],
    cb_range: tuple[float, float] = (77.0, 230.0),
    cr_range: tuple[float, float] = (140.0, 165.0),
) -> NDArray[np.bool_]:
    """Chroma-only skin rule, inclusive bounds (thesis 3.5); returns a mask of shape ``rgb[..., 0]``."""
    c = rgb.astype(np.float32)
    cb = c @ _M[1] + 128.0
    cr = c @ _M[2] + 128.0
    return (cb >= cb_range[0]) & (cb <= cb_range[1]) & (cr >= cr_range[0]) & (cr <= cr_range[1])
