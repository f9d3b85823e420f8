"""Planar segmentation by efficient RANSAC (Schnabel, Wahl and Klein 2007), seeded.

The elements of the paper, for planes: minimal sets drawn locally (a random
point and two of its nearest neighbours), candidates scored on a random subset
of the remaining points, a persistent candidate pool re-scored after every
extraction, the stopping rule "the chance of having missed a better shape is
below ``probability``", inliers by distance ``epsilon`` and normal deviation,
and the largest connected component on a bitmap of cell ``cluster_epsilon`` in
the plane.  Points that no accepted shape claims stay unclaimed (-1), but for faces under the
minimum support that recon.small_faces finds among them afterwards.

CGAL's implementation is not used because its Python binding offers no seed:
two runs on the same cloud give different segments.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from snapwright.geometry import plane_frame
from snapwright.recon.planes import fit_plane, lmeds_plane, median_deviation
from snapwright.recon.small_faces import claim_small_faces, facing, parallel_layers

LOCAL_NEIGHBOURS = 24
SUBSET_SIZE = 20_000
BATCH = 64
POOL_LIMIT = 600
MAX_FAILURES = 200   # extractions that came out too small before giving up
SCORE_BLOCK = 1024   # points per block of candidate scoring


@dataclass(frozen=True)
class RansacSettings:
    epsilon: float              # inlier distance to the plane
    cluster_epsilon: float      # bitmap cell for connectivity
    min_points: int             # smallest segment
    normal_threshold: float = 0.9  # |cos| between point normal and plane normal
    probability: float = 0.01   # accepted chance of missing a larger shape
    seed: int = 0


def segment_planes(points: np.ndarray, normals: np.ndarray, settings: RansacSettings,
                   tree: cKDTree | None = None) -> tuple[np.ndarray, list[tuple[np.ndarray, float]]]:
    """(N,) segment index per point (-1: unclaimed) and each segment's robust plane (normal, offset).

    Every extracted shape is refitted by least median of squares at once; the
    points off that plane (a parallel structure swept in with it) go back to the
    unclaimed points, where a later shape may claim them. ``tree`` is a KD-tree of ``points``
    when the caller has one.
    """
    rng = np.random.default_rng(settings.seed)
    n = len(points)
    labels = np.full(n, -1, dtype=np.int64)
    remaining = np.ones(n, dtype=bool)
    tree = tree if tree is not None else cKDTree(points)
    pool = np.zeros((0, 4))          # candidate planes (nx, ny, nz, d)
    drawn = 0                        # candidates drawn so far (the stopping rule's T)
    segment = 0
    failures = 0
    planes: list[tuple[np.ndarray, float]] = []
    rescore = True
    while remaining.sum() >= settings.min_points and failures < MAX_FAILURES:
        if rescore:
            alive = Alive(np.flatnonzero(remaining), points, normals)
            subset = alive.index
            if len(subset) > SUBSET_SIZE:
                subset = rng.choice(alive.index, SUBSET_SIZE, replace=False)
            subset_points, subset_normals = points[subset], normals[subset]
            scale = len(alive.index) / len(subset)
            scores = _score(pool, subset_points, subset_normals, settings) * scale
            keep = np.argsort(-scores)[:POOL_LIMIT]
            pool, scores = pool[keep], scores[keep]
            # candidates pruned from the pool no longer count as drawn
            drawn = min(drawn, len(pool))
            rescore = False
        # draw until the best candidate is unlikely to be beaten by an undrawn one
        while True:
            best = float(scores.max()) if len(scores) else 0.0
            target = max(best, settings.min_points)
            chance = min(0.5 * target / len(alive.index), 1.0)   # local sampling: the seed on the shape
            if drawn and (1 - chance) ** drawn < settings.probability:
                break
            fresh = _draw(rng, points, normals, alive.index, remaining, tree, settings)
            drawn += BATCH
            if len(fresh):
                pool = np.vstack([pool, fresh])
                scores = np.r_[scores, _score(fresh, subset_points, subset_normals, settings) * scale]
        if not len(scores) or scores.max() < settings.min_points:
            break
        index = int(np.argmax(scores))
        members = _extract(pool[index], points, alive, settings)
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
    claim_small_faces(points, normals, labels, planes, settings, tree, rng)
    return labels, planes


class Alive:
    """The points no shape has claimed yet, gathered once per extraction: every inlier test of a
    candidate runs over all of them."""

    def __init__(self, index: np.ndarray, points: np.ndarray, normals: np.ndarray):
        self.index, self.points, self.normals = index, points[index], normals[index]

    def inliers(self, plane: np.ndarray, settings: RansacSettings, band: float | None = None) -> np.ndarray:
        """Indices of the points within ``band`` (default epsilon) of the plane whose normals agree."""
        near = np.flatnonzero(np.abs(self.points @ plane[:3] - plane[3]) < (band or settings.epsilon))
        agree = np.abs(self.normals[near] @ plane[:3]) >= settings.normal_threshold   # only where near
        return self.index[near[agree]]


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
    """Per candidate plane, how many of the points lie within epsilon with agreeing normals.

    The points go in blocks, so the (block, candidates) tables stay in the cache.
    """
    counts = np.zeros(len(planes), dtype=np.int64)
    if len(planes) == 0:
        return counts.astype(np.float64)
    directions = planes[:, :3].T
    for start in range(0, len(points), SCORE_BLOCK):
        distance = points[start:start + SCORE_BLOCK] @ directions
        distance -= planes[:, 3]
        near = np.abs(distance, out=distance) < settings.epsilon
        cosine = normals[start:start + SCORE_BLOCK] @ directions
        near &= np.abs(cosine, out=cosine) >= settings.normal_threshold
        counts += near.sum(axis=0)
    return counts.astype(np.float64)


def _extract(plane, points, alive: Alive, settings) -> np.ndarray:
    """The candidate's inliers, refitted once, reduced to their largest connected component."""
    members = alive.inliers(plane, settings)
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
        band = min(2 * settings.epsilon, max(settings.epsilon, 3.5 * 1.4826 * median_deviation(residual)))
        previous, members = members, alive.inliers(np.r_[normal, offset], settings, band)
        if np.array_equal(members, previous):
            break   # the refit would give this plane and these members again
    return _largest_component(points[members], normal, settings.cluster_epsilon, members)


def _robust_members(members, points, normals, alive, settings, rng):
    """Refit the shape by LMedS on every nearby point, so the dominant layer wins.

    RANSAC's best plane can sit between a facade and panes set back by about the
    noise level, holding parts of both; LMedS over all points within three bands of
    it (their largest connected part) finds the dominant layer, whose band then
    decides the members.
    """
    found_normal, found_offset = fit_plane(points[members])
    wide = alive.inliers(np.r_[found_normal, found_offset], settings, 3 * settings.epsilon)
    wide = _largest_component(points[wide], found_normal, settings.cluster_epsilon, wide)
    if len(wide) < settings.min_points:
        # too few points near the refitted plane agree with it: where it is a plane across a solid
        # (the candidate leaned across a chimney's flanks, each within its normal cone, and their
        # normals disown the refit) it is no shape, else it stays as found
        if _parallel_faces(points[members], normals[members], found_normal, settings):
            return members[:0], found_normal, found_offset
        return members, found_normal, found_offset
    normal, offset, _ = lmeds_plane(points[wide], rng)
    # the wide band was chosen with the candidate's normal; a neighbouring face whose points
    # passed that test (the candidate leaned towards it) must not stay with the robust plane
    wide = wide[np.abs(normals[wide] @ normal) >= settings.normal_threshold]
    if len(wide) < settings.min_points:
        return wide, normal, offset
    normal, offset, inliers = lmeds_plane(points[wide], rng)
    if abs(normal @ found_normal) < settings.normal_threshold:
        # two parallel faces within the wide band (a chimney's opposite sides) can give LMedS a
        # plane across both that the shape's own points' normals disown: the shape stays as found
        return members, found_normal, found_offset
    members = wide[inliers]
    return _largest_component(points[members], normal, settings.cluster_epsilon, members), normal, offset


def _parallel_faces(points: np.ndarray, normals: np.ndarray, fitted: np.ndarray, settings: RansacSettings) -> bool:
    """Whether the points lie on opposite sides of a solid: their ``normals`` disown the ``fitted``
    plane (median |cos| under the normal threshold) and, split in two layers along the normals'
    common axis (:func:`snapwright.recon.small_faces.parallel_layers`), the layers stand further
    apart than the inlier band and their oriented normals face opposite ways. Unoriented normals
    (city3d's) never say so, nor do a few points of one face whose least-squares plane is merely
    poor, nor two roofs at different heights (both facing up)."""
    if np.median(np.abs(normals @ fitted)) >= settings.normal_threshold:
        return False
    layers = parallel_layers(points, normals, np.arange(len(points)))
    if not layers:
        return False
    _, vectors = np.linalg.eigh(normals.T @ normals)
    axis = vectors[:, -1]
    heights = [float(np.mean(points[layer] @ axis)) for layer in layers]
    sides = [facing(normals[layer] @ axis) for layer in layers]
    return abs(heights[1] - heights[0]) > settings.epsilon and sides[0] * sides[1] < 0


def _largest_component(points, normal, cell, members) -> np.ndarray:
    if len(members) == 0:
        return members
    u, v = plane_frame(normal)
    # the two cell indices apart: numpy reduces an (n, 2) array along axis 0 far slower
    cell_u = np.floor((points @ u) / cell).astype(np.int64)
    cell_v = np.floor((points @ v) / cell).astype(np.int64)
    cell_u -= cell_u.min()
    cell_v -= cell_v.min()
    shape = (int(cell_u.max()) + 1, int(cell_v.max()) + 1)
    if shape[0] * shape[1] > 50_000_000:   # absurdly fine cell: fall back to no connectivity test
        return members
    occupied = np.zeros(shape, dtype=bool)
    occupied[cell_u, cell_v] = True
    component, count = ndimage.label(occupied, structure=np.ones((3, 3)))
    if count <= 1:
        return members
    of_point = component[cell_u, cell_v]
    largest = np.argmax(np.bincount(of_point)[1:]) + 1
    return members[of_point == largest]
