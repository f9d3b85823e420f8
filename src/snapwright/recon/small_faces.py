"""Faces under the default minimum support (a chimney's top, a dormer's cheeks): phase 1's second look.

Efficient RANSAC (Schnabel et al. 2007; thesis 5.4) accepts a shape by one fixed minimum support,
0.3 % of the cloud by default, so a compact face of a hundred or two points never becomes a
segment. Lowering that support for the whole search makes every candidate cheaper to beat and the
search dearer (the stopping rule draws in inverse proportion to the support, each draw scored over
all unclaimed points). Here only the unclaimed points are looked at again, split into clusters of
neighbours whose normals agree; each cluster's robust plane becomes a segment when its members
pass :meth:`Leftover.is_face`, a support derived from the noise, the members' extent and the
chance of a plane made by clutter, instead of a constant. Those that are a recessed window's
reveals, seen through its wall, are told apart (:func:`faces_in_openings`) for the openings stage.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage, sparse, stats
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from snapwright.export.semantics import ROOF_SINE
from snapwright.geometry import plane_frame
from snapwright.model import Plane
from snapwright.recon.planes import claimed_noise, lmeds_plane, median_deviation
from snapwright.recon.plates import thin_plates

Z = 3.0            # standard errors that make a small face's plane certain
NEIGHBOURS = 8     # links per point when the unclaimed points are clustered
ROUNDS = 3         # faces taken from one cluster at most (what a face's plane leaves is tried again)
# the fitted height at a face's border (sqrt(3) standard deviations out along an axis) has standard
# error 2 sigma / sqrt(n): under (2 Z)^2 points it is not known within sigma / Z anywhere
MIN_CLUSTER = int(np.ceil((2 * Z) ** 2))
MAD_ERROR = 1.16   # standard error of a MAD scale estimate, x sigma / sqrt(n) (its efficiency is 37 %)


def claim_small_faces(points: np.ndarray, normals: np.ndarray, labels: np.ndarray,
                      planes: list[tuple[np.ndarray, float]], settings, tree: cKDTree,
                      rng: np.random.Generator) -> None:
    """Add the small faces among the unclaimed points (``labels`` -1) to ``labels`` and ``planes``.

    ``settings`` are the RANSAC settings of the main extraction, ``tree`` the KD-tree of ``points``.
    """
    leftover = Leftover(points, normals, labels, planes, settings, tree)
    clusters = leftover.clusters()
    while clusters:
        cluster = clusters.pop(0)
        if not leftover.may_hold_face(cluster):
            continue
        rest = cluster
        for _ in range(ROUNDS):
            if len(rest) < MIN_CLUSTER:
                break
            normal, offset, inliers = lmeds_plane(points[rest], rng)
            if np.median(np.abs(normals[rest] @ normal)) < settings.normal_threshold:
                # two parallel faces in one cluster (a chimney's opposite flanks, linked round its
                # corners) give LMedS, half and half, a plane across both: the faces apart
                clusters[:0] = [layer for layer in parallel_layers(points[rest], normals[rest], rest)
                                if len(layer) >= MIN_CLUSTER]
                break
            members = rest[inliers & (np.abs(normals[rest] @ normal) >= settings.normal_threshold)]
            if len(members) < MIN_CLUSTER or not leftover.is_face(members, normal, offset):
                break
            if thin_plates([Plane(normal, offset)], [members], points, normals):
                normal, offset = plate_plane(points[members], normals[members], normal)
            labels[members] = len(planes)
            planes.append((normal, offset))
            leftover.claim(members)
            rest = rest[labels[rest] < 0]


def plate_plane(points: np.ndarray, normals: np.ndarray, normal: np.ndarray) -> tuple[np.ndarray, float]:
    """(normal, offset) of a thin plate's members (both its faces, told apart by the way their
    oriented ``normals`` face along ``normal``): the normals' common axis, and the offset midway
    between the two faces' mean offsets.

    A plane through the points of both faces tilts where their extents differ (a side parapet whose
    outer face runs on down the slab's end while an occlusion took part of its inner face), and so
    does a refit of each face, its points chosen by a band round that tilted plane: 12 degrees on
    a balcony's side parapet, whose box (``recon.protrusions``) then finds no wall axis near it.
    The normals of a plane's points do not depend on where along it they were seen."""
    axis = np.linalg.eigh(normals.T @ normals)[1][:, -1]
    axis *= np.sign(axis @ normal) or 1.0
    ahead = normals @ axis > 0
    return axis, float(np.mean([np.mean(points[ahead] @ axis), np.mean(points[~ahead] @ axis)]))


def parallel_layers(points: np.ndarray, normals: np.ndarray, index: np.ndarray) -> list[np.ndarray]:
    """``index`` split in two along the points' common normal axis where the sum of squared
    deviations from the two layers' mean heights is least (the exact 1D two-means); nothing when
    all points stand level, or unless the two layers' normals face opposite ways (the two sides
    of a solid: unoriented normals, as airborne scans' PCA normals, tell nothing apart)."""
    _, vectors = np.linalg.eigh(normals.T @ normals)
    axis = vectors[:, -1]
    height = points @ axis
    order = np.argsort(height)
    if len(order) < 2 or np.ptp(height) == 0:
        return []
    ordered = height[order]
    count = np.arange(1, len(ordered))
    below = np.cumsum(ordered)[:-1]
    total = ordered.sum()
    # SSE = sum x^2 - (sum below)^2 / k - (sum above)^2 / (n - k); the first term is constant
    gain = below ** 2 / count + (total - below) ** 2 / (len(ordered) - count)
    cut = int(np.argmax(gain)) + 1
    lower, upper = order[:cut], order[cut:]
    if facing(normals[lower] @ axis) * facing(normals[upper] @ axis) != -1:
        return []
    return [index[lower], index[upper]]


class Leftover:
    """The unclaimed points after the main extraction, and the tests a small face must pass."""

    def __init__(self, points, normals, labels, planes, settings, tree: cKDTree):
        self.points, self.normals, self.labels, self.planes = points, normals, labels, planes
        self.settings, self.tree = settings, tree
        self.index = np.flatnonzero(labels < 0)
        self.free = np.ones(len(self.index), dtype=bool)   # still unclaimed, by position in index
        self.local = cKDTree(points[self.index]) if len(self.index) else None
        self.noise = claimed_noise(points, labels, np.array([p[0] for p in planes]).reshape(-1, 3),
                                   np.array([p[1] for p in planes]))
        # clutter spread evenly through the bounding box (a cell thick at least): the least density
        # a chance plane can meet
        volume = float(np.prod(np.maximum(np.ptp(points, axis=0), settings.cluster_epsilon)))
        self.density = len(self.index) / volume
        self.tests = 1

    def clusters(self) -> list[np.ndarray]:
        """Groups of at least MIN_CLUSTER unclaimed points, linked to neighbours within a bitmap
        cell whose normals agree (different faces meet at an angle and stay apart)."""
        if len(self.index) < MIN_CLUSTER:
            return []
        local = self.points[self.index]
        k = min(NEIGHBOURS + 1, len(local))
        distance, near = self.local.query(local, k=k, distance_upper_bound=self.settings.cluster_epsilon)
        linked = np.isfinite(distance[:, 1:])
        rows = np.repeat(np.arange(len(local)), k - 1).reshape(-1, k - 1)[linked]
        cols = near[:, 1:][linked]
        own = self.normals[self.index]
        agree = np.abs(np.einsum("ij,ij->i", own[rows], own[cols])) >= self.settings.normal_threshold
        graph = sparse.coo_matrix((np.ones(int(agree.sum()), dtype=np.int8), (rows[agree], cols[agree])),
                                  shape=(len(local), len(local)))
        _, component = connected_components(graph, directed=False)
        order = np.argsort(component, kind="stable")
        groups = np.split(order, np.flatnonzero(np.diff(component[order])) + 1)
        clusters = [self.index[g] for g in groups if len(g) >= MIN_CLUSTER]
        self.tests = max(len(clusters), 1)   # the chance test's Bonferroni count
        return clusters

    def may_hold_face(self, cluster: np.ndarray) -> bool:
        """Whether the cluster is wide and large enough for a face that :meth:`is_face` could accept:
        its middle principal spread bounds any face's narrow one, its points any face's count."""
        spread = np.linalg.eigvalsh(np.cov(self.points[cluster].T))[1]
        return self._wide_enough(len(cluster), self.noise, self._face_spread(spread))

    def _face_spread(self, variance: float) -> float:
        """The face's own standard deviation along an in-plane axis from the points' ``variance``
        along it, the isotropic noise's share taken off (unbiased for the variance). No sampling
        margin: the tilt test puts its Z standard errors on the tilt, and at the scan's noise a
        0.35 m gable tip's spread (sd 0.08 m under noise 0.1 m, 50 points) lies 1.5 standard errors
        above zero, so a lower bound would refuse every face that narrow whatever its support."""
        return float(np.sqrt(max(variance - self.noise ** 2, 0.0)))

    def _wide_enough(self, n: int, sigma: float, r_minor: float) -> bool:
        """The plane's tilt across the narrow axis, sigma / (sqrt(n) r_minor), Z times within the
        normal cone, and the face possibly a bitmap cell wide: sqrt(18) r_minor is the widest a face
        of that spread is when its narrow profile is linear (a triangle's variance is w^2 / 18, a
        trapezoid's between that and a strip's w^2 / 12), so a gable's tip a cell high passes."""
        cone = np.tan(np.arccos(self.settings.normal_threshold))
        return Z * sigma <= cone * np.sqrt(n) * r_minor and np.sqrt(18) * r_minor >= self.settings.cluster_epsilon

    def claim(self, members: np.ndarray) -> None:
        self.free[np.searchsorted(self.index, members)] = False

    def is_face(self, members: np.ndarray, normal: np.ndarray, offset: float) -> bool:
        """Whether ``members`` (their robust plane ``normal . x = offset``) are a face of their own.

        * Defined: the plane's tilt across the members' narrow axis, sigma / (sqrt(n) r_minor) for
          n points of noise sigma and in-plane standard deviation r_minor (the noise's share taken
          off), stays Z times within the cone of point normals the members were chosen by, and the
          face (up to sqrt(18) r_minor wide, a triangle's width) may be as wide as a cell of the
          connectivity bitmap, the resolution the segmentation works at (a strip along an edge, a
          window's reveal), and somewhere covers a cell-wide square of that bitmap's half cells
          (a U of parapet tops spreads wide but is narrow everywhere).
        * As noisy as the segments found: sigma within Z standard errors of their noise (a slice
          through two faces meeting at an edge scatters more).
        * No chance plane: clutter as dense as the unclaimed points on either side of the slab
          (or spread evenly through the bounding box, whichever is more) would put fewer than n
          points into it but with probability under ``probability`` / clusters tested.
        * No parallel structure of a segment it touches (a pane behind its wall, a parapet's far
          side within the noise): that one's plane stands for it, as in the main extraction.
        """
        points, n = self.points[members], len(members)
        residual = points @ normal - offset
        sigma = 1.4826 * median_deviation(residual)
        u, v = plane_frame(normal)
        flat = np.column_stack([points @ u, points @ v])
        r_minor = self._face_spread(np.linalg.eigvalsh(np.cov(flat.T))[0])
        if not self._wide_enough(n, sigma, r_minor) or not self._fills_a_cell(flat):
            return False
        if sigma > self.noise * (1 + Z * MAD_ERROR / np.sqrt(n)):
            return False
        band = float(np.abs(residual).max())
        low, high = flat.min(axis=0), flat.max(axis=0)
        area = float(np.prod(np.maximum(high - low, self.settings.cluster_epsilon)))
        expected = max(self._beside(members, normal, offset, band, flat), self.density * area * 2 * band)
        if stats.poisson.sf(n - 1, expected) > self.settings.probability / self.tests:
            return False
        return not self._parallel_neighbour(members, normal, offset)

    def _fills_a_cell(self, flat: np.ndarray) -> bool:
        """Whether the members' bitmap of half cells (cluster_epsilon / 2 in the plane) has a half
        cell whose eight neighbours are occupied too: somewhere points all round a square a cell
        wide, not only spread wide (a U of rails under half a cell wide never is). A block of
        whole cells would ask for points across more than two cells both ways, which a gable's
        tip a cell high (under two cells' area) never has."""
        cell = np.floor((flat - flat.min(axis=0)) / (self.settings.cluster_epsilon / 2)).astype(np.int64)
        occupied = np.zeros(tuple(cell.max(axis=0) + 1), dtype=bool)
        occupied[cell[:, 0], cell[:, 1]] = True
        return bool(ndimage.binary_erosion(occupied, structure=np.ones((3, 3), dtype=bool)).any())

    def _beside(self, members, normal, offset, band, flat) -> float:
        """Expected clutter in the slab: half the free unclaimed points with agreeing normals in the
        two slabs as thick beside it (over the members' in-plane box)."""
        centre = self.points[members].mean(axis=0)
        low, high = flat.min(axis=0), flat.max(axis=0)
        radius = float(np.hypot(*(high - low))) / 2 + 3 * band
        near = np.asarray(self.local.query_ball_point(centre, radius), dtype=np.int64)
        near = near[self.free[near]]
        index = self.index[near]
        index = index[~np.isin(index, members)]
        points = self.points[index]
        u, v = plane_frame(normal)
        along_u, along_v, across = points @ u, points @ v, np.abs(points @ normal - offset)
        inside = ((along_u >= low[0]) & (along_u <= high[0]) & (along_v >= low[1]) & (along_v <= high[1])
                  & (across > band) & (across <= 3 * band)
                  & (np.abs(self.normals[index] @ normal) >= self.settings.normal_threshold))
        return float(inside.sum()) / 2

    def _parallel_neighbour(self, members, normal, offset) -> bool:
        """Whether a segment the members touch (within a bitmap cell) is parallel to them (normal
        threshold) and holds them within the main extraction's wide LMedS band (3 epsilon), unless
        oriented normals tell the two apart as opposite sides of a solid (a chimney's front and back,
        0.6 m apart within a 0.75 m band)."""
        distance, near = self.tree.query(self.points[members], k=NEIGHBOURS,
                                         distance_upper_bound=self.settings.cluster_epsilon)
        touching = np.unique(self.labels[near[np.isfinite(distance)]])
        own = self.points[members]
        own_side = facing(self.normals[members] @ normal)
        for segment in touching[touching >= 0]:
            other, other_offset = self.planes[segment]
            if (abs(float(other @ normal)) >= self.settings.normal_threshold
                    and np.median(np.abs(own @ other - other_offset)) < 3 * self.settings.epsilon
                    and own_side * facing(self.normals[self.labels == segment] @ normal) >= 0):
                return True
        return False


def facing(cosines: np.ndarray) -> int:
    """+1 or -1 where nine in ten of the normals face one way along a plane's normal (their
    ``cosines`` with it), 0 where they do not agree (unoriented normals)."""
    ahead = float(np.mean(cosines > 0))
    return 1 if ahead >= 0.9 else -1 if ahead <= 0.1 else 0


def faces_in_openings(small: set[int], planes: list[Plane], members: list[np.ndarray], points: np.ndarray,
                      normals: np.ndarray, noise: float, band: float, cell: float,
                      probability: float = 0.01, normal_threshold: float = 0.9) -> set[int]:
    """The ``small`` segments that are an opening's side faces (a window's reveals), which
    ``recon.recesses`` models from the points after the snap: left in phase 1's soup they are
    open fragments and folds of the snapped wall.

    ``planes`` face outwards; a face is a reveal of the segment ``w`` (a wall, not small, not
    parallel to the face within ``normal_threshold``) when
    * its points lie behind ``w``, their mean distance more than Z standard errors inside, and on
      average within ``band`` of it (the openings stage's reach: the reveals of a deeper pane, a
      segment of its own, are phase 1's);
    * it stands inside an opening, not at an edge of ``w``: the points with normals along ``w``'s
      within ``band`` of it (the wall, and the pane its segment holds) lie on both sides of the
      face's line in ``w``, in strips a ``cell`` wide beyond Z ``noise`` of it, along the face. At
      a convex corner (a dormer's cheek behind its front) ``w`` lies on one side only and the
      other strip gets only the noise's tail: the sparser strip must hold more points than that
      tail puts there but with ``probability``.
    The openings' hierarchy is the thesis's (5.6.5); telling reveals apart in phase 1 is not from it.
    """
    # recon.recesses opens walls only (roof windows sit flush with or above their roof)
    walls = [w for w in range(len(planes)) if w not in small and abs(planes[w].normal[2]) <= ROOF_SINE]
    facing_way: dict[int, np.ndarray] = {}

    def near_wall(w: int) -> np.ndarray:
        # the cloud's points along the wall, gathered only for walls some small face stands behind
        if w not in facing_way:
            plane = planes[w]
            facing_way[w] = points[(np.abs(points @ plane.normal - plane.offset) <= band)
                                   & (np.abs(normals @ plane.normal) >= normal_threshold)]
        return facing_way[w]

    found = set()
    for k in small:
        face, normal = points[members[k]], planes[k].normal
        for w in walls:
            if abs(float(normal @ planes[w].normal)) >= normal_threshold:
                continue
            if _behind_within(face @ planes[w].normal - planes[w].offset, band) and \
                    _both_sides(face, normal, planes[w], near_wall(w), noise, cell, probability):
                found.add(k)
                break
    return found


def _behind_within(distance: np.ndarray, band: float) -> bool:
    """Whether points at these signed ``distance``\\ s off an outward plane lie behind it (the mean
    Z standard errors below zero) and on average within ``band`` of it."""
    mean = float(distance.mean())
    return -band <= mean < -Z * float(distance.std(ddof=1)) / np.sqrt(len(distance))


def _both_sides(face: np.ndarray, normal: np.ndarray, wall: Plane, near: np.ndarray, noise: float, cell: float,
                probability: float) -> bool:
    """Whether the points ``near`` ``wall`` lie on both sides of the ``face``'s line in the wall's
    plane (see :func:`faces_in_openings`), along the face less a noise's width at each end.

    Where the face is not in an opening, the sparser strip gets only the noise's tails: of the
    points across the face's line (a fraction sf(Z) of the denser strip's) and of what runs across
    the face's ends (the wall beside a sill, ``noise`` (phi(1) - sf(1)) deep past each end into the
    strip, at the denser strip's density)."""
    line = normal - (normal @ wall.normal) * wall.normal
    line /= np.linalg.norm(line)
    along = np.cross(wall.normal, line)
    # the face's length from its points' variance along it (a strip's L^2 / 12 plus the noise's)
    extent = face @ along
    length = np.sqrt(12 * max(float(np.var(extent, ddof=1)) - noise ** 2, 0.0)) - 2 * noise
    if length <= 0:
        return False
    position = np.abs(near @ along - float(extent.mean()))
    beside = near[position <= length / 2] @ line - float(np.mean(face @ line))
    reach = Z * noise
    front = int(np.count_nonzero((beside > reach) & (beside <= reach + cell)))
    back = int(np.count_nonzero((beside < -reach) & (beside >= -reach - cell)))
    end_tail = 2 * noise * (stats.norm.pdf(1.0) - stats.norm.sf(1.0)) / length
    tail = max(front, back) * (stats.norm.sf(Z) + end_tail)
    return min(front, back) > stats.poisson.isf(probability, tail)
