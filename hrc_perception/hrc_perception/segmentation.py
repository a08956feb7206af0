"""Who is the person: skin blobs confirmed by geometry, and thesis Algorithm 3.1 region growing.

The thesis seeds region growing at "the first skin point". On real captures that is not enough:
its chroma rule marks floors, posters, cork boards and wooden desks (6.4 % of five_people,
24.6 % of the TUM desk scene with nobody in it). A skin *blob* (26-connected skin voxels) seeds a
person only if it is
  - big enough (``min_skin_voxels``): single speckles are noise;
  - small enough (``max_skin_extent_m``): hands, forearms, faces are < 0.8 m; floors and desks not;
  - not flat (``min_skin_thickness_m``, RMS distance to its own best plane): posters, boards and
    desk tops are planar, a forearm, hand or face is curved;
and its foreground cluster is big enough to be a person (``min_person_voxels``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from hrc_perception.voxels import components

__all__ = ["SkinBlob", "pca_normals", "region_grow", "skin_blobs"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SkinBlob:
    """One connected group of skin voxels and the verdict on it.

    Attributes:
        voxels: (m,) voxel indices.
        extent_m: bounding-box diagonal (m).
        thickness_m: RMS distance to the blob's least-squares plane (m).
        accepted: True when it may seed a person.
        reason: why it was rejected ("" when accepted).
    """

    voxels: NDArray[np.int64]
    extent_m: float
    thickness_m: float
    accepted: bool
    reason: str


def skin_blobs(
    ids: NDArray[np.int64],
    dims: NDArray[np.int64],
    centroids: FloatArray,
    is_skin: NDArray[np.bool_],
    *,
    gap: int,
    min_voxels: int,
    max_extent_m: float,
    min_thickness_m: float,
) -> list[SkinBlob]:
    """Split the skin voxels into connected blobs and judge each one (see module docstring)."""
    sk = np.nonzero(is_skin)[0]
    if sk.size == 0:
        return []
    ncomp, lab = components(ids[sk], dims, gap)
    order = np.argsort(lab, kind="stable")
    bounds = np.searchsorted(lab[order], np.arange(ncomp + 1))
    blobs = []
    for b in range(ncomp):
        vox = sk[order[bounds[b] : bounds[b + 1]]]
        q = centroids[vox]
        extent = float(np.linalg.norm(q.max(axis=0) - q.min(axis=0)))
        if vox.size >= 3:
            ev = np.linalg.eigvalsh(np.cov((q - q.mean(axis=0)).T, bias=True))
            thick = float(np.sqrt(max(ev[0], 0.0)))
        else:
            thick = 0.0
        if vox.size < min_voxels:
            reason = f"{vox.size} voxels < {min_voxels}"
        elif extent > max_extent_m:
            reason = f"extent {extent:.2f} m > {max_extent_m} m"
        elif thick < min_thickness_m:
            reason = f"flat: thickness {thick * 1e3:.1f} mm < {min_thickness_m * 1e3:.1f} mm"
        else:
            reason = ""
        blobs.append(SkinBlob(vox, extent, thick, reason == "", reason))
    return blobs


def pca_normals(
    points: FloatArray, neighbours: NDArray[np.int64]
) -> tuple[FloatArray, FloatArray]:
    """k-NN PCA normals and curvature ``λ1 / (λ1 + λ2 + λ3)`` (thesis 3.6–3.7), vectorized."""
    nb = points[neighbours]  # (n, k, 3)
    d = nb - points[:, None, :]  # thesis 3.6 centres on p_i, not on the neighbourhood mean
    C = np.einsum("nki,nkj->nij", d, d) / neighbours.shape[1]
    w, v = np.linalg.eigh(C)  # ascending: w[:, 0] = λ1
    curv = w[:, 0] / np.maximum(w.sum(axis=1), 1e-18)
    return v[:, :, 0], curv


def region_grow(
    points: FloatArray,
    seeds: NDArray[np.int64],
    *,
    k: int,
    angle_deg: float,
    curvature: float,
    max_link_m: float,
) -> NDArray[np.bool_]:
    """Thesis Algorithm 3.1 (Rabbani et al. 2006) from the given seed indices; returns the region.

    Repaired as printed: the current seed is popped from S_c (the printed loop never empties it),
    and neighbours farther than ``max_link_m`` are not linked (a k-NN list reaches across gaps).
    """
    n = points.shape[0]
    region = np.zeros(n, dtype=bool)
    if n == 0 or seeds.size == 0:
        return region
    kk = min(k, n)
    dist, nn = cKDTree(points).query(points, kk)
    nn = nn.reshape(n, kk)
    dist = dist.reshape(n, kk)
    normals, curv = pca_normals(points, nn)
    cos_t = np.cos(np.radians(angle_deg))
    for s in seeds:
        if region[s]:
            continue
        region[s] = True
        stack = [int(s)]
        while stack:
            i = stack.pop()
            ni = normals[i]
            for j, dj in zip(nn[i], dist[i], strict=True):
                if region[j] or dj > max_link_m:
                    continue
                if abs(float(normals[j] @ ni)) >= cos_t:
                    region[j] = True
                    if abs(curv[j] - curv[i]) <= curvature:
                        stack.append(int(j))
    return region
