"""Planar segmentation by efficient RANSAC (Schnabel, Wahl and Klein 2007), seeded.

The elements of the paper, for planes: minimal sets drawn locally (a random
point and two of its nearest neighbours), candidates scored on a random subset
of the remaining points, a persistent candidate pool re-scored after every
extraction, the stopping rule "the chance of having missed a better shape is
below ``probability``", inliers by distance ``epsilon`` and normal deviation,
and the largest connected component on a bitmap of cell ``cluster_epsilon`` in
the plane.  Points that no accepted shape claims stay unclaimed (-1).

CGAL's implementation is not used because its Python binding offers no seed:
two runs on the same cloud give different segments.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from snapwright.geometry import plane_frame
from snapwright.recon.planes import fit_plane, lmeds_plane

LOCAL_NEIGHBOURS = 24
SUBSET_SIZE = 20_000
BATCH = 64
POOL_LIMIT = 600
MAX_FAILURES = 200   # extractions that came out too small before giving up


@dataclass(frozen=True)
class RansacSettings:
    epsilon: float              # inlier distance to the plane
    cluster_epsilon: float      # bitmap cell for connectivity
    min_points: int             # smallest segment
    normal_threshold: float = 0.9  # |cos| between point normal and plane normal
    probability: float = 0.01   # accepted chance of missing a larger shape
    seed: int = 0


def segment_planes(points: np.ndarray, normals: np.ndarray, settings: RansacSettings
                   ) -> tuple[np.ndarray, list[tuple[np.ndarray, float]]]:
    """(N,) segment index per point (-1: unclaimed) and each segment's robust plane (normal, offset).

    Every extracted shape is refitted by least median of squares at once; the
    points off that plane (a parallel structure swept in with it) go back to the
    unclaimed points, where a later shape may claim them.
    """
    rng = np.random.default_rng(settings.seed)
    n = len(points)
    labels = np.full(n, -1, dtype=np.int64)
    remaining = np.ones(n, dtype=bool)
    tree = cKDTree(points)
    pool = np.zeros((0, 4))          # candidate planes (nx, ny, nz, d)
    drawn = 0                        # candidates drawn so far (the stopping rule's T)
    segment = 0
    failures = 0
    planes: list[tuple[np.ndarray, float]] = []
    rescore = True
    while remaining.sum() >= settings.min_points and failures < MAX_FAILURES:
        if rescore:
            alive = np.flatnonzero(remaining)
            subset = alive if len(alive) <= SUBSET_SIZE else rng.choice(alive, SUBSET_SIZE, replace=False)
            scale = len(alive) / len(subset)
            scores = _score(pool, points[subset], normals[subset], settings) * scale
            keep = np.argsort(-scores)[:POOL_LIMIT]
            pool, scores = pool[keep], scores[keep]
            # candidates pruned from the pool no longer count as drawn
            drawn = min(drawn, len(pool))
            rescore = False
        # draw until the best candidate is unlikely to be beaten by an undrawn one
        while True:
            best = float(scores.max()) if len(scores) else 0.0
            target = max(best, settings.min_points)
            chance = min(0.5 * target / len(alive), 1.0)   # local sampling: the seed on the shape
            if drawn and (1 - chance) ** drawn < settings.probability:
                break
            fresh = _draw(rng, points, normals, alive, remaining, tree, settings)
            drawn += BATCH
            if len(fresh):
                pool = np.vstack([pool, fresh])
                scores = np.r_[scores, _score(fresh, points[subset], normals[subset], settings) * scale]
        if not len(scores) or scores.max() < settings.min_points:
            break
        index = int(np.argmax(scores))
        members = _extract(pool[index], points, normals, alive, settings)
        pool, scores = np.delete(pool, index, axis=0), np.delete(scores, index)
        if len(members) >= settings.min_points:
            members, normal, offset = _robust_members(members, points, normals, alive, settings, rng)
        if len(members) < settings.min_points:
            failures += 1
            continue
        labels[members] = segment
        remaining[members] = False
        planes.append((normal, offset))
        segment += 1
        rescore = True
    return labels, planes


def _draw(rng, points, normals, alive, remaining, tree, settings) -> np.ndarray:
    """A batch of candidate planes, one per random remaining seed point: through it and two of its
    neighbours, or, where that triple's plane disagrees with their normals, along its own normal."""
    seeds = rng.choice(alive, BATCH)
    _, near = tree.query(points[seeds], k=min(LOCAL_NEIGHBOURS, len(points)))
    usable = remaining[near] & (near != seeds[:, None])
    # two random usable neighbours per seed: the two smallest random keys among usable ones
    keys = np.where(usable, rng.random(near.shape), np.inf)
    order = np.argsort(keys, axis=1)[:, :2]
    chosen = np.take_along_axis(near, order, axis=1)
    trio = np.stack([seeds, chosen[:, 0], chosen[:, 1]], axis=1)
    corners = points[trio]
    normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    length = np.linalg.norm(normal, axis=1)
    normal = normal / np.where(length > 0, length, 1.0)[:, None]
    agree = np.all(np.abs(np.einsum("tkj,tj->tk", normals[trio], normal)) >= settings.normal_threshold, axis=1)
    good = np.isfinite(np.take_along_axis(keys, order, axis=1)).all(axis=1) & (length > 0) & agree
    # where the noise exceeds the spacing a triple of neighbours rarely spans its face's plane; the
    # seed's own normal (fitted to its neighbourhood) still does
    normal = np.where(good[:, None], normal, normals[seeds])
    return np.column_stack([normal, np.einsum("ij,ij->i", normal, points[seeds])])


def _score(planes: np.ndarray, points: np.ndarray, normals: np.ndarray, settings: RansacSettings) -> np.ndarray:
    if len(planes) == 0:
        return np.zeros(0)
    distance = np.abs(points @ planes[:, :3].T - planes[:, 3])
    agree = np.abs(normals @ planes[:, :3].T) >= settings.normal_threshold
    return np.count_nonzero((distance < settings.epsilon) & agree, axis=0).astype(np.float64)


def _inliers(plane: np.ndarray, points, normals, candidates, settings, band: float | None = None) -> np.ndarray:
    p, q = points[candidates], normals[candidates]
    near = np.abs(p @ plane[:3] - plane[3]) < (band or settings.epsilon)
    agree = np.abs(q @ plane[:3]) >= settings.normal_threshold
    return candidates[near & agree]


def _extract(plane, points, normals, alive, settings) -> np.ndarray:
    """The candidate's inliers, refitted once, reduced to their largest connected component."""
    members = _inliers(plane, points, normals, alive, settings)
    if len(members) < 3:
        return members
    band = settings.epsilon
    for _ in range(3):
        if len(members) < 3:
            return members
        # widen the band to the segment's own noise (robust scale of the residuals), so
        # that the tails of a noisy plane do not come back as parallel segments
        normal, offset = fit_plane(points[members])
        residual = points[members] @ normal - offset
        band = min(2 * settings.epsilon,
                   max(settings.epsilon, 3.5 * 1.4826 * np.median(np.abs(residual - np.median(residual)))))
        members = _inliers(np.r_[normal, offset], points, normals, alive, settings, band)
    return _largest_component(points[members], normal, settings.cluster_epsilon, members)


def _robust_members(members, points, normals, alive, settings, rng):
    """Refit the shape by LMedS on every nearby point, so the dominant layer wins.

    RANSAC's best plane can sit between a facade and panes set back by about the
    noise level, holding parts of both; LMedS over all points within three bands of
    it (their largest connected part) finds the dominant layer, whose band then
    decides the members.
    """
    normal, offset = fit_plane(points[members])
    wide = _inliers(np.r_[normal, offset], points, normals, alive, settings, 3 * settings.epsilon)
    wide = _largest_component(points[wide], normal, settings.cluster_epsilon, wide)
    if len(wide) < settings.min_points:
        return members, normal, offset
    normal, offset, _ = lmeds_plane(points[wide], rng)
    # the wide band was chosen with the candidate's normal; a neighbouring face whose points
    # passed that test (the candidate leaned towards it) must not stay with the robust plane
    wide = wide[np.abs(normals[wide] @ normal) >= settings.normal_threshold]
    if len(wide) < settings.min_points:
        return wide, normal, offset
    normal, offset, inliers = lmeds_plane(points[wide], rng)
    members = wide[inliers]
    return _largest_component(points[members], normal, settings.cluster_epsilon, members), normal, offset


def _largest_component(points, normal, cell, members) -> np.ndarray:
    if len(members) == 0:
        return members
    u, v = plane_frame(normal)
    grid = np.floor(np.column_stack([points @ u, points @ v]) / cell).astype(np.int64)
    grid -= grid.min(axis=0)
    shape = grid.max(axis=0) + 1
    if shape[0] * shape[1] > 50_000_000:   # absurdly fine cell: fall back to no connectivity test
        return members
    occupied = np.zeros(shape, dtype=bool)
    occupied[grid[:, 0], grid[:, 1]] = True
    component, count = ndimage.label(occupied, structure=np.ones((3, 3)))
    if count <= 1:
        return members
    of_point = component[grid[:, 0], grid[:, 1]]
    largest = np.argmax(np.bincount(of_point)[1:]) + 1
    return members[of_point == largest]
