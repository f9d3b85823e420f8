"""Robust plane per segment: least median of squares (Rousseeuw 1984), then least squares on its inliers.

LMedS finds the dominant structure even when up to half the segment is a parallel
structure RANSAC swept in with it (window panes behind a facade); refitting the
inliers by least squares then gives the statistical efficiency LMedS lacks.
Where the parallel structure lies within the noise of the main one, a cell-wise
test of the mean residual removes it (see ``_coherent``).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from snapwright.geometry import plane_frame

TRIALS = 200
SAMPLE_LIMIT = 2_000
BAND = 3.0      # inliers within BAND robust standard deviations
REFITS = 5
CELL_POINTS = 16   # points per cell of the parallel-structure test
CELL_Z = 2.5      # standard errors that make a cell parallel structure
COHERENT_ROUNDS = 4
CHANCE = 0.0124   # share of cells over CELL_Z by noise alone (two-sided normal tail)
RELATIVE_FLOOR = 1e-9   # of the points' extent: the smallest noise level believed


def fit_plane(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares plane (unit normal, offset) through (N, 3) points: n . x = d."""
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    normal = vt[2]
    return normal, float(normal @ centre)


def median_last(values: np.ndarray):
    """``np.median(values, axis=-1)``, exactly, by one partition: numpy's median partitions at the
    two middle ranks at once, which is several times slower (the lower middle value is the largest
    of the lower half)."""
    half = values.shape[-1] // 2
    part = np.partition(values, half, axis=-1)
    if values.shape[-1] % 2:
        return part[..., half]
    return (part[..., :half].max(axis=-1) + part[..., half]) / 2


def median_deviation(residual: np.ndarray) -> float:
    """Median absolute deviation of (n,) residuals (x 1.4826: the standard deviation of a normal core)."""
    return median_last(np.abs(residual - median_last(residual)))


def claimed_noise(points: np.ndarray, labels: np.ndarray, normals: np.ndarray, offsets: np.ndarray) -> float:
    """Robust scale (1.4826 x median absolute distance) of the claimed points (``labels`` >= 0) off
    their segments' planes ``normals[k] . x = offsets[k]``; 0 when none is claimed."""
    claimed = np.flatnonzero(labels >= 0)
    if not len(claimed):
        return 0.0
    residual = np.einsum("ij,ij->i", points[claimed], normals[labels[claimed]]) - offsets[labels[claimed]]
    return float(1.4826 * np.median(np.abs(residual)))


def lmeds_plane(points: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, float, np.ndarray]:
    """(normal, offset, member mask) of the plane n . x = d best supported by ``points`` (N, 3).

    Candidate planes through random triples are judged by the median squared
    residual on (up to ``SAMPLE_LIMIT``) points; inliers lie within ``BAND`` robust
    standard deviations of the best; the returned plane is their least-squares fit,
    refined with the band recomputed around it ``REFITS`` times, then without the
    cells of a parallel structure.  Members are the points within the final band.
    """
    probe = points if len(points) <= SAMPLE_LIMIT else points[rng.choice(len(points), SAMPLE_LIMIT, replace=False)]
    triples = probe[rng.integers(0, len(probe), (TRIALS, 3))]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    length = np.linalg.norm(normals, axis=1)
    valid = length > 0
    if not valid.any():       # every triple degenerate (collinear points): plain least squares
        normal, offset = fit_plane(points)
        return normal, offset, np.ones(len(points), dtype=bool)
    normals, triples = normals[valid] / length[valid, None], triples[valid]
    offsets = np.einsum("ij,ij->i", normals, triples[:, 0])
    squared = probe @ normals.T
    squared -= offsets
    np.square(squared, out=squared)
    medians = median_last(np.ascontiguousarray(squared.T))   # per candidate, over the probe
    best = int(np.argmin(medians))
    normal, offset = normals[best], offsets[best]
    # robust scale with the small-sample correction of Rousseeuw and Leroy (1987)
    sigma = 1.4826 * (1 + 5 / max(len(probe) - 3, 1)) * np.sqrt(medians[best])
    # noise-free points still scatter by rounding: a floor relative to the extent keeps the band
    # (and the cell test) from judging rounding errors
    floor = RELATIVE_FLOOR * float(max(np.ptp(points[:, k]) for k in range(3)))   # per column: fast
    inliers = None
    for _ in range(REFITS):
        previous, inliers = inliers, np.abs(points @ normal - offset) <= BAND * max(sigma, floor)
        if inliers.sum() < 3 or (previous is not None and np.array_equal(inliers, previous)):
            break   # the inliers of the last fit again: every further refit would repeat it
        normal, offset = fit_plane(points[inliers])
        sigma = 1.4826 * median_deviation(points[inliers] @ normal - offset)
    # cells are judged afresh against each refitted plane: judged against a plane that a parallel
    # structure pulled aside, the wall's own cells on the far side look off-plane more often than
    # those on the near side, and dropping them for good would bias the offset
    fitted, cell_sigma = inliers, sigma
    for _ in range(COHERENT_ROUNDS):
        coherent = _coherent(points, normal, offset, max(cell_sigma, floor), inliers)
        if coherent.sum() < 3 or np.array_equal(coherent, fitted):
            break
        fitted = coherent
        normal, offset = fit_plane(points[fitted])
        cell_sigma = 1.4826 * median_deviation(points[fitted] @ normal - offset)
    # the band, not the coherent cells, decides membership: a pane within the noise
    # belongs to its wall's polygon, it only must not tilt or shift the wall's plane
    return normal, offset, np.abs(points @ normal - offset) <= BAND * max(sigma, floor)


def _coherent(points: np.ndarray, normal: np.ndarray, offset: float, sigma: float,
              inliers: np.ndarray) -> np.ndarray:
    """Inliers without the cells whose mean residual says they lie on a parallel plane.

    A window pane set back by about the noise level cannot be told apart point by
    point, but a cell of k points has a mean residual with standard error
    sigma / sqrt(k): cells more than ``CELL_Z`` standard errors off the plane are a
    parallel structure and leave the fit.
    """
    index = np.flatnonzero(inliers)
    if len(index) < 4 * CELL_POINTS:
        return inliers
    u, v = plane_frame(normal)
    local = points[index]
    # each in-plane coordinate on its own: numpy reduces an (n, 2) array along axis 0 far slower
    along_u, along_v = local @ u, local @ v
    cell = np.sqrt(max(np.ptp(along_u) * np.ptp(along_v), 1e-12) * CELL_POINTS / len(index))
    key_u = np.floor((along_u - along_u.min()) / cell).astype(np.int64)
    key_v = np.floor((along_v - along_v.min()) / cell).astype(np.int64)
    shape = (int(key_u.max()) + 1, int(key_v.max()) + 1)
    if shape[0] * shape[1] > 4_000_000:
        return inliers
    residual = local @ normal - offset
    of_point = key_u * shape[1] + key_v
    total = np.bincount(of_point, weights=residual, minlength=shape[0] * shape[1]).reshape(shape)
    count = np.bincount(of_point, minlength=shape[0] * shape[1]).reshape(shape).astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        z = np.abs(total / count) * np.sqrt(count) / max(sigma, 1e-12)
    flagged = (z > CELL_Z) & (count >= CELL_POINTS // 2)
    # noise alone flags about CHANCE of the cells; leaving those out (and their neighbours) would
    # only cost efficiency and tilt a small face, so a parallel structure must flag clearly more
    cells = np.count_nonzero(count >= CELL_POINTS // 2)
    expected = CHANCE * cells
    if flagged.sum() <= expected + 3 * np.sqrt(expected) + 1:
        return inliers
    # a pane's border cells hold only part of it and stay under the threshold: take them too
    flagged = ndimage.binary_dilation(flagged, structure=np.ones((3, 3), dtype=bool))
    off_plane = flagged[key_u, key_v]
    result = inliers.copy()
    result[index[off_plane]] = False
    return result
