"""The static scene as a background model: voxels occupied in empty frames (table, walls, fixtures).

Learned from frames without anyone in the workspace (at start-up, or offline from an empty-scene
recording with ``hrc perceive --learn-background``), saved as ``.npz`` and removed from every
later frame before clustering, so everything left is a foreground obstacle. Robust to D415 noise
and holes: a voxel is background when it is occupied in at least ``background_min_fraction`` of
the frames (a flying pixel or a noise outlier seen once is not; a hole in a few frames does not
remove a voxel), and the set is dilated by ``background_dilate_voxels`` cells (20 mm covers the
2–9 mm depth noise at 1–2 m). The model belongs to one voxel grid and one camera pose: a
model learned with another workspace, voxel size or extrinsic is refused.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hrc_perception.config import PerceptionConfig
from hrc_perception.errors import InvalidBackground
from hrc_perception.voxels import dilate_ids, grid_dims

__all__ = ["Background", "BackgroundCounts", "load_background"]

_FORMAT = "hrc_perception.background/1"


@dataclass(frozen=True)
class Background:
    """Workspace voxels of the static scene, dilated; removed from every frame.

    Attributes:
        ids: sorted linear voxel ids in the workspace grid of the config it was learned with.
        voxel_size_m / workspace_min / workspace_max: the grid it belongs to.
        extrinsic: (4, 4) camera → base transform it was learned with (None: not checked).
        frames: number of empty frames it was learned from.
    """

    ids: NDArray[np.int64]
    voxel_size_m: float
    workspace_min: tuple[float, float, float]
    workspace_max: tuple[float, float, float]
    extrinsic: NDArray[np.float64] | None = None
    frames: int = 0

    def matches(self, cfg: PerceptionConfig) -> bool:
        """True when ``cfg`` uses the same voxel grid (and camera pose, when recorded)."""
        return (
            self.voxel_size_m == cfg.voxel_size_m
            and np.allclose(self.workspace_min, cfg.workspace_min)
            and np.allclose(self.workspace_max, cfg.workspace_max)
            and (self.extrinsic is None or np.allclose(self.extrinsic, cfg.extrinsic, atol=1e-6))
        )

    def mismatch(self, cfg: PerceptionConfig) -> str | None:
        """Why ``cfg`` cannot use this model (None: it can)."""
        if self.voxel_size_m != cfg.voxel_size_m:
            return f"learned with voxel_size_m {self.voxel_size_m}, config has {cfg.voxel_size_m}"
        if not (
            np.allclose(self.workspace_min, cfg.workspace_min)
            and np.allclose(self.workspace_max, cfg.workspace_max)
        ):
            return (
                f"learned for workspace {list(self.workspace_min)}..{list(self.workspace_max)}, "
                f"config has {cfg.workspace_min.tolist()}..{cfg.workspace_max.tolist()}"
            )
        if self.extrinsic is not None and not np.allclose(
            self.extrinsic, cfg.extrinsic, atol=1e-6
        ):
            return "learned with another camera extrinsic (the camera moved: learn it again)"
        return None

    def save(self, path: str | Path) -> None:
        """Write the model as ``.npz`` (ids, grid, extrinsic, frame count)."""
        ext = np.full((4, 4), np.nan) if self.extrinsic is None else self.extrinsic
        with Path(path).open("wb") as fh:
            np.savez_compressed(
                fh, format=np.array(_FORMAT), ids=self.ids, voxel_size_m=self.voxel_size_m,
                workspace_min=np.array(self.workspace_min), workspace_max=np.array(self.workspace_max),
                extrinsic=ext, frames=self.frames,
            )  # fmt: skip


def load_background(path: str | Path, cfg: PerceptionConfig | None = None) -> Background:
    """Read a model written by :meth:`Background.save`; with ``cfg``, check it fits that config.

    Raises:
        InvalidBackground: unreadable, not a background model, or learned for another grid/camera.
    """
    try:
        with np.load(Path(path), allow_pickle=False) as z:
            if str(z["format"]) != _FORMAT:
                raise InvalidBackground(path, f"not a background model ({z['format']})")
            ext = np.asarray(z["extrinsic"], dtype=float)
            ids = np.asarray(z["ids"], dtype=np.int64)
            bg = Background(
                ids, float(z["voxel_size_m"]),
                tuple(float(v) for v in z["workspace_min"]),  # type: ignore[arg-type]
                tuple(float(v) for v in z["workspace_max"]),  # type: ignore[arg-type]
                None if np.isnan(ext).any() else ext, int(z["frames"]),
            )  # fmt: skip
    except OSError as exc:
        raise InvalidBackground(path, f"cannot read: {exc}") from None
    except (KeyError, ValueError, TypeError) as exc:
        raise InvalidBackground(path, f"not a background model file: {exc}") from None
    if ids.ndim != 1 or (ids.size and (ids.min() < 0 or np.any(np.diff(ids) <= 0))):
        raise InvalidBackground(path, "voxel ids must be sorted, unique and >= 0")
    if cfg is not None:
        why = bg.mismatch(cfg)
        if why is not None:
            raise InvalidBackground(path, why)
    return bg


class BackgroundCounts:
    """Occupancy counts per voxel over empty frames; :meth:`model` makes the background."""

    def __init__(self, cfg: PerceptionConfig) -> None:
        self.cfg = cfg
        self.dims = grid_dims(cfg.workspace_min, cfg.workspace_max, cfg.voxel_size_m)
        self.frames = 0
        self._ids: list[NDArray[np.int64]] = []

    def add(self, voxel_ids: NDArray[np.int64]) -> None:
        """Count one frame's occupied voxel ids (duplicates within the frame count once)."""
        self._ids.append(np.unique(voxel_ids))
        self.frames += 1

    def model(self) -> Background:
        """Voxels occupied in ≥ ``background_min_fraction`` of the frames, dilated."""
        cfg = self.cfg
        if self._ids:
            ids, counts = np.unique(np.concatenate(self._ids), return_counts=True)
            need = max(1, int(np.ceil(cfg.background_min_fraction * self.frames - 1e-9)))
            ids = ids[counts >= need]
        else:
            ids = np.zeros(0, dtype=np.int64)
        ids = dilate_ids(ids, self.dims, cfg.background_dilate_voxels)
        return Background(
            ids.astype(np.int64), cfg.voxel_size_m,
            tuple(float(v) for v in cfg.workspace_min),  # type: ignore[arg-type]
            tuple(float(v) for v in cfg.workspace_max),  # type: ignore[arg-type]
            np.array(cfg.extrinsic, dtype=float), self.frames,
        )  # fmt: skip
