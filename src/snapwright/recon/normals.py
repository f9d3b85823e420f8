"""Normals by local PCA: the direction of least variance among each point's k nearest neighbours."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from snapwright.errors import SnapwrightError


def estimate_normals(points: np.ndarray, k: int = 16, chunk: int = 200_000) -> np.ndarray:
    """(N, 3) unit normals of (N, 3) ``points`` from the covariance of their ``k`` nearest neighbours.

    Normals are oriented away from the cloud's vertical axis through its centroid
    (outward for a building seen from outside); horizontal surfaces whose normal
    is nearly vertical point up, since scans see roofs from above.
    """
    points = np.asarray(points, dtype=np.float64)
    if not 3 <= k <= 1000:
        raise SnapwrightError(f"must be between 3 and 1000, got {k}", "k (neighbours for normals)")
    if len(points) < k:
        raise SnapwrightError(f"needs at least {k} points for normals, the cloud has {len(points)}", "cloud")
    tree = cKDTree(points)
    normals = np.empty_like(points)
    for start in range(0, len(points), chunk):
        _, neighbours = tree.query(points[start:start + chunk], k=k)
        local = points[neighbours]                                   # (n, k, 3)
        centred = local - local.mean(axis=1, keepdims=True)
        covariance = np.einsum("nki,nkj->nij", centred, centred)
        _, vectors = np.linalg.eigh(covariance)                      # ascending eigenvalues
        normals[start:start + chunk] = vectors[:, :, 0]
    return _orient(points, normals)


def _orient(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    centre = points.mean(axis=0)
    outward = points - centre
    outward[:, 2] = 0.0
    steep = np.abs(normals[:, 2]) > 0.9
    flip = np.where(steep, normals[:, 2] < 0, np.einsum("ij,ij->i", normals, outward) < 0)
    normals[flip] *= -1
    return normals
