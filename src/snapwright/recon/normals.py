"""Normals by local PCA: the direction of least variance among each point's k nearest neighbours."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from snapwright.errors import SnapwrightError
from snapwright.io.voxel import VoxelThinner
from snapwright.io.pointcloud import PointCloud


def estimate_normals(points: np.ndarray, k: int = 16, scale: float = 0.0, chunk: int = 200_000) -> np.ndarray:
    """(N, 3) unit normals of (N, 3) ``points`` from the covariance of ``k`` nearest neighbours.

    With ``scale`` > 0 the neighbourhoods are taken in the cloud thinned to one point
    per voxel of that size, and each point gets the normal of its nearest thinned
    point: on dense, noisy scans a neighbourhood of k raw points is smaller than the
    noise, and this is also much faster.  Normals are oriented away from the cloud's
    vertical axis through its centroid (outward for a building seen from outside);
    near-vertical normals point up, since scans see roofs from above.
    """
    points = np.asarray(points, dtype=np.float64)
    if not 3 <= k <= 1000:
        raise SnapwrightError(f"must be between 3 and 1000, got {k}", "k (neighbours for normals)")
    if len(points) < k:
        raise SnapwrightError(f"needs at least {k} points for normals, the cloud has {len(points)}", "cloud")
    support = points
    if scale > 0:
        thinner = VoxelThinner(points.min(axis=0), scale)
        thinner.add(PointCloud(points))
        support = thinner.result().points
        if len(support) < k:
            support = points
    normals = _pca_normals(support, k, chunk)
    if support is not points:
        normals = normals[_nearest_support(support, points, scale)]
    return _orient(points, normals)


def _nearest_support(support: np.ndarray, points: np.ndarray, scale: float) -> np.ndarray:
    """Index of each point's nearest support point.

    Every voxel keeps one of its points, so the nearest lies within the voxel's diagonal: a
    search bounded by it visits fewer cells (points it misses by rounding are searched again).
    """
    tree = cKDTree(support)
    reach = np.sqrt(3) * scale * (1 + 1e-6)
    distance, nearest = tree.query(points, k=1, distance_upper_bound=reach, workers=-1)
    missed = np.flatnonzero(~np.isfinite(distance))
    if len(missed):
        nearest[missed] = tree.query(points[missed], k=1)[1]
    return nearest


def _pca_normals(points: np.ndarray, k: int, chunk: int) -> np.ndarray:
    tree = cKDTree(points)
    normals = np.empty_like(points)
    for start in range(0, len(points), chunk):
        _, neighbours = tree.query(points[start:start + chunk], k=k, workers=-1)
        local = points[neighbours]                                   # (n, k, 3)
        centred = local - local.mean(axis=1, keepdims=True)
        covariance = np.einsum("nki,nkj->nij", centred, centred)
        _, vectors = np.linalg.eigh(covariance)                      # ascending eigenvalues
        normals[start:start + chunk] = vectors[:, :, 0]
    return normals


def _orient(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    centre = points.mean(axis=0)
    outward = points - centre
    outward[:, 2] = 0.0
    steep = np.abs(normals[:, 2]) > 0.9
    flip = np.where(steep, normals[:, 2] < 0, np.einsum("ij,ij->i", normals, outward) < 0)
    normals[flip] *= -1
    return normals
