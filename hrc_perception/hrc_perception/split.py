"""Split a cluster of touching people by the peaks of its vertical-support map (top view).

People stand upright: seen from any side, a person's voxels pile up in a few floor cells
(torso, legs, head above each other), while the arms or shoulders that join two people hold
only a few voxels per column. So the top view of a merged cluster — voxels counted per (x, y)
column, box-smoothed over ``smooth_m`` — shows one peak per person with a dip between them.

* peaks: local maxima over a ``2·min_separation_m`` window, at least ``min_peak_ratio`` of the
  highest one;
* two peaks are the same body unless the straight line between them dips below
  ``saddle_ratio`` × the lower peak (a bumpy torso, two legs, a hanging arm stay one person;
  union-find over the pairs);
* every voxel goes to the group of its nearest peak (top-view Voronoi), then a few k-means
  (Lloyd) steps on the voxels' horizontal positions move the cut to midway between the bodies.

Measured on five_people at stride 1 (the white and grey shirts merge through their arms into
one 6,143-voxel cluster): two peaks 0.37 m apart with the line between them dipping to 0.23 of
the lower peak (smooth 0.10 m); single people give one peak. Needs a base frame with z up
(REP 103).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

__all__ = ["split_by_columns"]

IntArray = NDArray[np.int64]


class _UnionFind:
    def __init__(self, n: int) -> None:
        self.parent = list(range(n))

    def find(self, i: int) -> int:
        while self.parent[i] != i:
            self.parent[i] = self.parent[self.parent[i]]
            i = self.parent[i]
        return i

    def union(self, i: int, j: int) -> None:
        self.parent[self.find(i)] = self.find(j)


def split_by_columns(
    keys: IntArray,
    voxel_size_m: float,
    *,
    smooth_m: float = 0.10,
    min_separation_m: float = 0.20,
    min_peak_ratio: float = 0.25,
    saddle_ratio: float = 0.5,
    max_peaks: int = 16,
    lloyd_steps: int = 5,
) -> list[IntArray]:
    """Split one cluster's voxels (integer cell keys (n, 3), z = axis 2) into upright bodies.

    Args:
        keys: (n, 3) integer voxel cells of the cluster (base frame, z up).
        voxel_size_m: voxel edge (m).
        smooth_m: box filter width of the top-view count map (m).
        min_separation_m: peaks closer than this are one peak (m).
        min_peak_ratio: peaks lower than this fraction of the highest are ignored.
        saddle_ratio: peaks stay apart when the map along the line between them falls below
            this fraction of the lower peak.
        max_peaks: the highest peaks considered (bounds the pair tests).
        lloyd_steps: k-means iterations on the (x, y) of the voxels after the peak seeding.

    Returns:
        Index arrays into ``keys``, one per body, largest first; one array (all voxels) when
        the cluster does not split.
    """
    n = keys.shape[0]
    everything = [np.arange(n, dtype=np.int64)]
    if n == 0:
        return everything
    xy = keys[:, :2] - keys[:, :2].min(axis=0)
    shape = tuple(int(v) + 1 for v in xy.max(axis=0))
    counts = np.bincount(xy[:, 0] * shape[1] + xy[:, 1], minlength=shape[0] * shape[1])
    H = counts.reshape(shape).astype(float)
    w = max(1, round(smooth_m / voxel_size_m))
    S = ndimage.uniform_filter(H, size=w, mode="constant")
    win = 2 * max(1, round(min_separation_m / voxel_size_m)) + 1
    M = ndimage.maximum_filter(S, size=win, mode="constant")
    top = float(S.max())
    mask = (S >= M) & (top * min_peak_ratio <= S) & (S > 0)
    lab, n_pk = ndimage.label(mask, structure=np.ones((3, 3)))  # one peak per plateau
    if n_pk < 2:
        return everything
    pk = np.array(ndimage.center_of_mass(S, lab, range(1, n_pk + 1)))
    val = np.array(ndimage.maximum(S, lab, range(1, n_pk + 1)))
    order = np.argsort(-val, kind="stable")[:max_peaks]
    pk, val = pk[order], val[order]
    uf = _UnionFind(pk.shape[0])
    for i in range(pk.shape[0]):
        for j in range(i + 1, pk.shape[0]):
            steps = int(np.ceil(np.linalg.norm(pk[i] - pk[j]))) + 1
            t = np.linspace(0.0, 1.0, steps)
            line = pk[i][None] + t[:, None] * (pk[j] - pk[i])[None]
            prof = ndimage.map_coordinates(S, line.T, order=1, mode="constant")
            if float(prof.min()) >= saddle_ratio * min(val[i], val[j]):
                uf.union(i, j)
    roots = np.array([uf.find(i) for i in range(pk.shape[0])])
    groups = np.unique(roots, return_inverse=True)[1]
    if groups.max() == 0:
        return everything
    d2 = ((xy[:, None, :] - pk[None, :, :]) ** 2).sum(axis=2)
    owner = groups[np.argmin(d2, axis=1)]
    k = int(groups.max()) + 1
    for _ in range(lloyd_steps):  # k-means on the top-view position, seeded by the peaks
        cnt = np.bincount(owner, minlength=k)
        if np.any(cnt == 0):
            break
        cen = np.stack([np.bincount(owner, weights=xy[:, a], minlength=k) for a in (0, 1)], 1)
        cen /= cnt[:, None]
        new = np.argmin(((xy[:, None, :] - cen[None, :, :]) ** 2).sum(axis=2), axis=1)
        if np.array_equal(new, owner):
            break
        owner = new
    parts = [np.nonzero(owner == g)[0].astype(np.int64) for g in range(k)]
    parts = [p for p in parts if p.size]
    parts.sort(key=lambda p: -p.size)
    return parts
