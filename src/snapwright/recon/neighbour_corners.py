"""Outlines from the neighbouring planes: a ring whose every stretch borders another segment.

Straightening (thesis 5.4.2-5.4.3) finds an outline's corners from its own boundary points, at
the scale d_max: an edge not much longer than d_max (a dormer's 1 m valley in the roof's hole, a
0.6 m chimney's side) is taken for a rounded corner and cut off. Where every stretch of an alpha
ring runs along the points of another segment, the edges are known better: each is the line where
this segment's plane meets that neighbour's (the line 5.5.1 judges matches against), and the
corners are consecutive lines' crossings, as in 5.4.3's corner detection. The ring from the lines
replaces the straightened one where the segment's own points agree with its edges (a mass balance
across each, recon.edges) and straightening strayed from it, or put a corner, further than its own
tolerance from it.
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy.spatial import cKDTree

from snapwright.geometry import signed_area
from snapwright.model import PlanarPolygon, Plane
from snapwright.recon.edges import refine_edges

MIN_SINE = 0.3     # planes meeting at under about 17 degrees give no stable line
EDGE_TOLERANCE = 1 / 3   # of d_max: how far an edge may stand off a line and still be on it
                         # (straightening's own tolerance for an outline's departure from an edge)


class NeighbourLines:
    """The segments of a cloud and their planes, to find the lines bounding one segment's rings."""

    def __init__(self, labels: np.ndarray, planes: list[Plane], tree: cKDTree, reach: float, d_max: float):
        """``labels``: the segment of each point of ``tree`` (-1: none); ``reach``: how far from an
        alpha ring's vertex a neighbour's points are looked for (the connectivity cell: closer
        segments are connected); ``d_max``: the straightening's feature size, the band of the mass
        balance."""
        self.labels, self.planes, self.tree, self.reach = labels, planes, tree, reach
        self.d_max = d_max
        self.normals = np.array([p.normal for p in planes]).reshape(-1, 3)
        self.offsets = np.array([p.offset for p in planes])

    def refit(self, polygon: PlanarPolygon, shapes: list[shapely.Polygon], own: np.ndarray,
              d_max: float | None = None) -> PlanarPolygon:
        """``polygon`` with each ring replaced by the neighbours' lines where those bound the
        matching ring of its alpha shape (the one of ``shapes``, in its plane's frame, it overlaps
        most) and the segment's own points (``own``, (N, 2) in that frame) agree with them and
        straightening strayed from them by more than its tolerance at ``d_max``, the feature size
        the exterior was straightened at (default the cloud's; holes are judged at the cloud's)."""
        d_max = self.d_max if d_max is None else d_max
        outline = polygon.shape
        shape = max(shapes, key=lambda s: s.intersection(outline).area, default=None)
        if shape is None:
            return polygon
        exterior = self._ring(polygon, polygon.exterior, np.asarray(shape.exterior.coords)[:-1], own, False, d_max)
        holes = []
        for hole in polygon.holes:
            ring = shapely.Polygon(hole)
            raw = max(shape.interiors, key=lambda i: shapely.Polygon(i).intersection(ring).area, default=None)
            holes.append(hole if raw is None else self._ring(polygon, hole, np.asarray(raw.coords)[:-1], own, True,
                                                             self.d_max))
        refitted = PlanarPolygon(polygon.plane, exterior, holes, polygon.segment, polygon.label)
        return refitted if refitted.shape.is_valid else polygon

    def _ring(self, polygon: PlanarPolygon, ring: np.ndarray, raw: np.ndarray, own: np.ndarray,
              hole: bool, straightened_at: float) -> np.ndarray:
        lines = self._lines(polygon.plane, polygon.segment, raw)
        if lines is None:
            return ring
        corners = _crossings(lines)
        # an edge under the reach is below what the neighbours' runs resolve (where three or more
        # planes meet in a point, as at a hip roof's eave corner): its line goes
        while corners is not None and len(lines) > 3:
            length = np.linalg.norm(np.roll(corners, -1, axis=0) - corners, axis=1)
            if length.min() >= self.reach:
                break
            del lines[int(np.argmin(length))]
            corners = _crossings(lines)
        if corners is None or not shapely.Polygon(corners).is_valid:
            return ring
        # every corner near the alpha ring: a crossing far off means the lines do not bound it
        if np.max(shapely.distance(shapely.LinearRing(raw), shapely.points(corners))) > 2 * self.reach:
            return ring
        # the points' own edges where the lines are (edges.refine_edges: the mass balance across
        # each edge, free of the outline's noise bias); the region on the left of the ring
        inside_left = corners if (signed_area(corners) > 0) != hole else corners[::-1]
        balanced = refine_edges(inside_left, own, self.d_max)
        if len(balanced) != len(corners) or \
                np.max(_edge_shifts(inside_left, balanced)) > self.d_max * EDGE_TOLERANCE:
            return ring
        # where straightening agrees with the lines within its tolerance its ring stays (the snap
        # moves it onto them): only a lost corner or edge is put back, or a corner slid along its
        # edges or cut in two (the two rings then lie close while their corners do not: a dormer's
        # front wall whose apex straightening put 0.2 m down one roof edge). A corner the lines add
        # within tolerance of the ring is left to the snap, which gives it back from the snapped
        # planes (snap.corners): put back here, a dormer roof's corner at its back triangle left
        # a sliver on the main roof (dormer house, seed 4)
        tolerance = straightened_at * EDGE_TOLERANCE
        if shapely.hausdorff_distance(shapely.LinearRing(corners), shapely.LinearRing(ring)) <= tolerance and \
                (len(corners) > len(ring) or
                 shapely.hausdorff_distance(shapely.MultiPoint(corners), shapely.MultiPoint(ring)) <= tolerance):
            return ring
        return corners if np.sign(signed_area(corners)) == np.sign(signed_area(ring)) else corners[::-1]

    def _lines(self, plane: Plane, segment: int, raw: np.ndarray) -> list[tuple[np.ndarray, float]] | None:
        """Per run of the alpha ring ``raw`` (V, 2) along one neighbour, that neighbour's line
        m . p = c in the plane's frame; None unless every vertex has a neighbour's line within reach."""
        if len(raw) < 6:
            return None
        m, c = self._crossing_lines(plane)
        # most outlines have a free stretch (a wall's foot): every fourth vertex finds it first
        coarse = np.zeros(len(raw), dtype=bool)
        coarse[::4] = True
        owner = np.full(len(raw), -1)
        owner[coarse] = self._owners(plane, segment, raw[coarse], m, c)
        if np.any(owner[coarse] < 0):
            return None
        owner[~coarse] = self._owners(plane, segment, raw[~coarse], m, c)
        if np.any(owner < 0):
            return None
        runs = _runs(owner, raw, self.reach)
        if runs is None or len(runs) < 3:
            return None
        return [(m[k], float(c[k])) for k in runs]

    def _owners(self, plane: Plane, segment: int, flat: np.ndarray, m: np.ndarray, c: np.ndarray) -> np.ndarray:
        """Per vertex of ``flat`` (V, 2), the other segment with points within reach of it whose
        line (``m``, ``c``) passes nearest, within reach; -1 where none does."""
        near = self.tree.query_ball_point(plane.to_3d(flat), self.reach, return_sorted=False)
        counts = np.fromiter(map(len, near), dtype=np.int64, count=len(near))
        vertex = np.repeat(np.arange(len(flat)), counts)
        other = self.labels[np.concatenate(near).astype(np.int64)] if counts.sum() else vertex
        keep = (other >= 0) & (other != segment)
        # each (vertex, neighbour) pair once
        pairs = np.unique(vertex[keep] * len(self.planes) + other[keep])
        vertex, other = pairs // len(self.planes), pairs % len(self.planes)
        distance = np.abs(np.einsum("ij,ij->i", m[other], flat[vertex]) - c[other])   # nan: parallel
        close = distance < self.reach
        vertex, other, distance = vertex[close], other[close], distance[close]
        order = np.lexsort((distance, vertex))   # per vertex, the nearest line first
        vertex, other = vertex[order], other[order]
        found, first = np.unique(vertex, return_index=True)
        owner = np.full(len(flat), -1)
        owner[found] = other[first]
        return owner

    def _crossing_lines(self, plane: Plane) -> tuple[np.ndarray, np.ndarray]:
        """Where every segment's plane meets ``plane``, as m . p = c (unit m, (S, 2) and (S,)) in
        ``plane``'s frame; nan for the planes too near parallel to it."""
        m = self.normals @ np.column_stack([plane.u, plane.v])
        sine = np.linalg.norm(m, axis=1)
        sine = np.where(sine >= MIN_SINE, sine, np.nan)
        return m / sine[:, None], (self.offsets - self.normals @ plane.origin) / sine


def _runs(owner: np.ndarray, raw: np.ndarray, shortest: float) -> list[int] | None:
    """The neighbours in ring order, one per run of vertices; a run shorter than ``shortest`` (a
    corner where two neighbours' reaches overlap) goes to the runs beside it, and so does a run
    under twice that between two runs of one neighbour (a segment just beyond a short edge whose
    line passes nearer than the edge's own: the main roof's far side behind a dormer's back
    triangle, 0.2 m beyond the ridge)."""
    step = np.linalg.norm(np.roll(raw, -1, axis=0) - raw, axis=1)
    labels, lengths = [], []
    for k in range(len(owner)):
        if labels and labels[-1] == owner[k]:
            lengths[-1] += step[k]
        else:
            labels.append(int(owner[k]))
            lengths.append(float(step[k]))
    if len(labels) > 1 and labels[0] == labels[-1]:
        lengths[0] += lengths.pop()
        labels.pop()
    while len(labels) > 1:
        k = int(np.argmin(lengths))
        if lengths[k] >= shortest:
            break
        _drop_run(labels, lengths, k)
    while len(set(labels)) != len(labels):
        between = [k for k in range(len(labels)) if len(labels) > 2 and lengths[k] < 2 * shortest
                   and labels[k - 1] == labels[(k + 1) % len(labels)]]
        if not between:
            return None   # a neighbour bounding two stretches apart: the lines would not close a ring
        _drop_run(labels, lengths, min(between, key=lengths.__getitem__))
    return labels


def _drop_run(labels: list[int], lengths: list[float], k: int) -> None:
    """Run ``k`` removed from the ring's runs (in place), the runs then meeting joined if one."""
    del labels[k], lengths[k]
    before, after = (k - 1) % len(labels), k % len(labels)
    if before != after and labels[before] == labels[after]:
        lengths[before] += lengths[after]
        del labels[after], lengths[after]


def _crossings(lines: list[tuple[np.ndarray, float]]) -> np.ndarray | None:
    """Each line's crossing with the next (the corner after it, in ring order); None where two
    consecutive lines are near parallel."""
    corners = []
    for k in range(len(lines)):
        (m1, c1), (m2, c2) = lines[k - 1], lines[k]
        matrix = np.array([m1, m2])
        if abs(np.linalg.det(matrix)) < MIN_SINE:
            return None
        corners.append(np.linalg.solve(matrix, [c1, c2]))
    return np.array(corners)


def _edge_shifts(corners: np.ndarray, moved: np.ndarray) -> np.ndarray:
    """How far each edge of ``corners`` (k, 2) moved in ``moved`` (the same corners shifted):
    the moved edge's midpoint off the original edge's line."""
    along = np.roll(corners, -1, axis=0) - corners
    along /= np.linalg.norm(along, axis=1)[:, None]
    middle = (moved + np.roll(moved, -1, axis=0)) / 2 - corners
    return np.abs(middle[:, 0] * along[:, 1] - middle[:, 1] * along[:, 0])
