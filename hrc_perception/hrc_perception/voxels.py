"""Voxel grid on the workspace box: keys, centroids and 26-connected components (no dense grid).

Voxelization is the thesis's resampling step (Fig. 3.5), done here *before* clustering: every later
stage then works on ~10² – 10³ voxel centroids instead of 10⁴ points. The grid is anchored at the
workspace corner, so voxel ids are stable between frames (needed by the background model).
Components: a lookup table (linear id → voxel index + 1, from ``np.zeros``, whose untouched pages
cost nothing) answers the 13 forward-neighbour queries by gathers, then
``scipy.sparse.csgraph.connected_components``. On five_people (12.3k voxels, 124×148×101 grid):
table 2.6 ms, ``searchsorted`` on the sorted ids 9.8 ms, ``scipy.ndimage.label`` on the dense
grid 11.0 ms.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = ["VoxelGrid", "components", "dilate_ids", "voxelize"]

IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class VoxelGrid:
    """Occupied voxels of a point set.

    Attributes:
        ids: (n,) sorted linear voxel ids in the workspace grid.
        keys: (n, 3) integer cell coordinates.
        centroids: (n, 3) mean of the points in each voxel (m).
        counts: (n,) points per voxel.
        point_voxel: (N,) voxel index of each input point.
        size: voxel edge (m).
        dims: (3,) cells per axis of the grid (with a one-cell border).
    """

    ids: IntArray
    keys: IntArray
    centroids: NDArray[np.float64]
    counts: IntArray
    point_voxel: IntArray
    size: float
    dims: IntArray

    @property
    def n(self) -> int:
        """Number of occupied voxels."""
        return int(self.ids.shape[0])


BORDER = 2  # spare cells on each side: neighbour offsets up to 2 cells never wrap around


def grid_dims(lo: NDArray[np.float64], hi: NDArray[np.float64], size: float) -> IntArray:
    """Cells per axis for a box, with ``BORDER`` spare cells on each side."""
    return (np.ceil((hi - lo) / size).astype(np.int64) + 1 + 2 * BORDER).astype(np.int64)


def voxel_ids(
    points: NDArray[np.floating], lo: NDArray[np.float64], size: float, dims: IntArray
) -> IntArray:
    """Linear voxel id of each point (points must lie in the box)."""
    k = np.floor((points - lo) / size).astype(np.int64) + BORDER
    np.clip(k, BORDER, dims - 1 - BORDER, out=k)
    return (k[:, 0] * dims[1] + k[:, 1]) * dims[2] + k[:, 2]


def voxelize(
    points: NDArray[np.floating], lo: NDArray[np.float64], hi: NDArray[np.float64], size: float
) -> VoxelGrid:
    """Group points (N, 3) inside the box [lo, hi] into voxels of edge ``size`` (thesis Fig. 3.5)."""
    dims = grid_dims(lo, hi, size)
    lin = voxel_ids(points, lo, size, dims)
    ids, inv, counts = np.unique(lin, return_inverse=True, return_counts=True)
    n = ids.shape[0]
    sums = np.zeros((n, 3))
    for a in range(3):
        sums[:, a] = np.bincount(inv, weights=points[:, a], minlength=n)
    centroids = sums / np.maximum(counts, 1)[:, None]
    keys = np.stack(
        [ids // (dims[1] * dims[2]), (ids // dims[2]) % dims[1], ids % dims[2]], axis=1
    )
    return VoxelGrid(
        ids, keys, centroids, counts.astype(np.int64), inv.astype(np.int64), size, dims
    )


def _forward_offsets(gap: int) -> list[tuple[int, int, int]]:
    offs = []
    for o in itertools.product(range(-gap, gap + 1), repeat=3):
        if o > (0, 0, 0):  # lexicographic half: every pair once
            offs.append(o)
    return offs


def components(ids: IntArray, dims: IntArray, gap: int = 1) -> tuple[int, IntArray]:
    """Connected components of occupied voxels; cells ≤ ``gap`` (≤ ``BORDER``) apart touch.

    Returns:
        (number of components, (n,) label of each voxel).
    """
    if not 1 <= gap <= BORDER:
        raise ValueError(f"gap must be 1..{BORDER} cells, got {gap}")
    n = ids.shape[0]
    if n == 0:
        return 0, np.zeros(0, dtype=np.int64)
    table = np.zeros(int(np.prod(dims)), dtype=np.int32)
    table[ids] = np.arange(1, n + 1, dtype=np.int32)
    rows, cols = [], []
    for ox, oy, oz in _forward_offsets(gap):
        j = table[ids + ((ox * dims[1] + oy) * dims[2] + oz)]
        hit = np.nonzero(j)[0]
        rows.append(hit)
        cols.append(j[hit] - 1)
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    graph = coo_matrix((np.ones(r.shape[0], dtype=np.int8), (r, c)), shape=(n, n))
    ncomp, labels = connected_components(graph, directed=False)
    return int(ncomp), labels.astype(np.int64)


def dilate_ids(ids: IntArray, dims: IntArray, radius: int) -> IntArray:
    """Sorted unique ids of all cells within ``radius`` (Chebyshev) of the given cells."""
    if radius <= 0 or ids.size == 0:
        return np.unique(ids)
    keys = np.stack(
        [ids // (dims[1] * dims[2]), (ids // dims[2]) % dims[1], ids % dims[2]], axis=1
    )
    out = [ids]
    for o in itertools.product(range(-radius, radius + 1), repeat=3):
        if o == (0, 0, 0):
            continue
        k = keys + np.array(o)
        ok = np.all((k >= 0) & (k < dims), axis=1)
        k = k[ok]
        out.append((k[:, 0] * dims[1] + k[:, 1]) * dims[2] + k[:, 2])
    return np.unique(np.concatenate(out))
