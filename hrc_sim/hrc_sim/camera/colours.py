"""Surface materials and the thesis' YCbCr skin rule (eqs 3.3 and 3.5).

Base colours are chosen so that, after the renderer's shading (factor 0.65–1.0) and colour
noise, skin stays inside 77 ≤ Cb ≤ 230, 140 ≤ Cr ≤ 165 and clothes, table and objects stay
outside; ``CARDBOARD`` is a deliberate skin-coloured distractor (like the wooden desk and
cork board of the real captures).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hrc_sim.camera.errors import InvalidScene

__all__ = [
    "CARDBOARD",
    "FLOOR",
    "GREEN",
    "HAIR",
    "RED",
    "ROBOT",
    "SHIRT",
    "SKIN",
    "TABLE",
    "TROUSERS",
    "WALL",
    "WHITE",
    "Material",
    "is_skin_ycbcr",
    "rgb_to_ycbcr",
]

# Thesis eq 3.3: [Y, Cb, Cr] = [0, 128, 128] + M [R, G, B].
_YCBCR = np.array([[0.299, 0.587, 0.114], [-0.169, -0.331, 0.500], [0.500, -0.419, -0.081]])
_YCBCR_OFFSET = np.array([0.0, 128.0, 128.0])


@dataclass(frozen=True)
class Material:
    """A matte surface colour.

    Attributes:
        name: short name ("skin", "shirt", ...).
        rgb: base colour (0–255) under full illumination.
        skin: True when the material is meant to pass the skin rule (ground truth).
    """

    name: str
    rgb: tuple[int, int, int]
    skin: bool = False

    def __post_init__(self) -> None:
        c = tuple(int(v) for v in self.rgb)
        if len(c) != 3 or any(v < 0 or v > 255 for v in c):
            raise InvalidScene(self.name, f"rgb must be three values in 0..255, got {self.rgb}")
        object.__setattr__(self, "rgb", c)


def rgb_to_ycbcr(rgb: ArrayLike) -> NDArray[np.float64]:
    """YCbCr (…, 3) of RGB (…, 3) in 0–255 (thesis eq 3.3)."""
    return np.asarray(rgb, dtype=float) @ _YCBCR.T + _YCBCR_OFFSET


def is_skin_ycbcr(rgb: ArrayLike) -> NDArray[np.bool_]:
    """The thesis skin rule 77 ≤ Cb ≤ 230 and 140 ≤ Cr ≤ 165 (eq 3.5) on RGB (…, 3)."""
    ycc = rgb_to_ycbcr(rgb)
    cb, cr = ycc[..., 1], ycc[..., 2]
    return (cb >= 77) & (cb <= 230) & (cr >= 140) & (cr <= 165)


SKIN = Material("skin", (224, 172, 140), skin=True)  # Cb 103, Cr 157 at full light
SHIRT = Material("shirt", (40, 70, 140))  # blue: Cr 107
TROUSERS = Material("trousers", (55, 55, 65))  # dark grey: Cr 127
HAIR = Material("hair", (45, 35, 30))  # dark brown: Cr 133
TABLE = Material("table", (170, 172, 176))  # light grey laminate: Cr 127
FLOOR = Material("floor", (95, 100, 105))
WALL = Material("wall", (200, 205, 210))
RED = Material("red", (200, 40, 40))  # Cr 208: too red for the rule
GREEN = Material("green", (40, 160, 60))
WHITE = Material("white", (235, 235, 235))
ROBOT = Material("robot", (215, 218, 222))  # the Elfin's white-grey covers
CARDBOARD = Material("cardboard", (200, 150, 100))  # Cr 157: a skin-coloured distractor
