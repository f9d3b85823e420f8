"""The polygon soup as the snapping optimizer sees it: flat vertex arrays over per-polygon frames.

Each polygon i has a frame (origin o_i, unit axes f1_i, f2_i; normal f1 x f2) and each of its
vertices 2D coordinates in that frame, so every polygon stays planar whatever the optimizer does
(thesis section 5.5.2). Vertices of all rings of all polygons are numbered 0..V-1; ring k of
a polygon is a cycle through ``succ``/``pred``. An edge is named by its start vertex: edge v runs
from v to succ[v].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely

from snapwright.model import PlanarPolygon, Plane


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis; numpy's own cross costs more in overhead than in arithmetic
    for the small arrays the optimizer builds thousands of times."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


@dataclass
class Soup:
    origins: np.ndarray       # (P, 3)
    axes1: np.ndarray         # (P, 3)
    axes2: np.ndarray         # (P, 3)
    reference: np.ndarray     # (P, 4) the initial plane (n, d) each polygon is held near; NaN: none
    segments: np.ndarray      # (P,) source segment, -1 for none
    labels: list[str]
    xy: np.ndarray            # (V, 2) frame coordinates
    polygon: np.ndarray       # (V,) polygon of each vertex
    ring: np.ndarray          # (V,) ring number (global); ring_is_hole[ring] tells holes
    succ: np.ndarray          # (V,) next vertex on its ring
    pred: np.ndarray          # (V,) previous vertex on its ring
    ring_is_hole: np.ndarray  # (R,) bool
    ring_polygon: np.ndarray  # (R,)
    # (P, 3, 3) inverse covariances (1 / length^2) of polygons placed from photos, zero for the
    # others; None: no polygon is (snap.bounds limits how far the snap moves them)
    information: np.ndarray | None = None
    _rings: dict = field(default_factory=dict, init=False, repr=False)   # topology never changes

    @classmethod
    def from_polygons(cls, polygons: list[PlanarPolygon],
                      references: list[np.ndarray | None] | None = None,
                      information: list[np.ndarray | None] | None = None) -> "Soup":
        """The soup of ``polygons``; each is held near ``references[i]`` ((4,) n, d; None: free)
        or, without references, near its own plane when it came from a segment; ``information[i]``
        (3, 3) the accuracy of a polygon placed from photos (None: not placed from photos)."""
        origins, axes1, axes2, reference = [], [], [], []
        xy, owner, ring_of, succ, hole, ring_polygon = [], [], [], [], [], []
        count = 0
        for index, polygon in enumerate(polygons):
            plane = polygon.plane
            centre = np.asarray(polygon.exterior, dtype=np.float64).mean(axis=0)
            # the frame's origin at the polygon keeps the motion's lever arms short
            origins.append(plane.to_3d(centre)[0])
            axes1.append(plane.u)
            axes2.append(plane.v)
            if references is not None:
                held = references[index]
            else:
                held = np.r_[plane.normal, plane.offset] if polygon.segment >= 0 else None
            reference.append(np.full(4, np.nan) if held is None else np.asarray(held, dtype=np.float64))
            for ring, is_hole in [(polygon.exterior, False)] + [(h, True) for h in polygon.holes]:
                ring = np.asarray(ring, dtype=np.float64) - centre
                k = len(ring)
                xy.append(ring)
                owner.append(np.full(k, index))
                ring_of.append(np.full(k, len(hole)))
                succ.append(count + (np.arange(k) + 1) % k)
                hole.append(is_hole)
                ring_polygon.append(index)
                count += k
        succ_all = np.concatenate(succ) if succ else np.zeros(0, np.int64)
        pred_all = np.empty_like(succ_all)
        pred_all[succ_all] = np.arange(len(succ_all))
        empty3 = np.zeros((0, 3))
        return cls(np.array(origins).reshape(-1, 3) if origins else empty3,
                   np.array(axes1).reshape(-1, 3) if axes1 else empty3,
                   np.array(axes2).reshape(-1, 3) if axes2 else empty3,
                   np.array(reference).reshape(-1, 4) if reference else np.zeros((0, 4)),
                   np.array([p.segment for p in polygons], dtype=np.int64),
                   [p.label for p in polygons],
                   np.concatenate(xy) if xy else np.zeros((0, 2)),
                   np.concatenate(owner) if owner else np.zeros(0, np.int64),
                   np.concatenate(ring_of) if ring_of else np.zeros(0, np.int64),
                   succ_all, pred_all, np.array(hole, dtype=bool), np.array(ring_polygon, dtype=np.int64),
                   _information(information, len(polygons)))

    @property
    def polygon_count(self) -> int:
        return len(self.origins)

    @property
    def vertex_count(self) -> int:
        return len(self.xy)

    def normals(self) -> np.ndarray:
        return cross(self.axes1, self.axes2)

    def offsets(self) -> np.ndarray:
        return np.einsum("ij,ij->i", self.normals(), self.origins)

    def positions(self) -> np.ndarray:
        """(V, 3) vertex positions."""
        p = self.polygon
        return self.origins[p] + self.xy[:, :1] * self.axes1[p] + self.xy[:, 1:] * self.axes2[p]

    def to_frame(self, polygon: int, points: np.ndarray) -> np.ndarray:
        """(N, 2) coordinates of (N, 3) points projected into ``polygon``'s frame."""
        local = np.asarray(points, dtype=np.float64).reshape(-1, 3) - self.origins[polygon]
        return np.column_stack([local @ self.axes1[polygon], local @ self.axes2[polygon]])

    def rings_of(self, polygon: int) -> list[np.ndarray]:
        """Vertex indices of each ring of ``polygon`` in ring order, exterior first."""
        if polygon in self._rings:
            return self._rings[polygon]
        rings = []
        for ring in np.flatnonzero(self.ring_polygon == polygon):
            start = int(np.flatnonzero(self.ring == ring)[0])
            order = [start]
            while (nxt := int(self.succ[order[-1]])) != start:
                order.append(nxt)
            rings.append(np.array(order))
        self._rings[polygon] = rings
        return rings

    def shape(self, polygon: int, xy: np.ndarray | None = None) -> shapely.Polygon:
        """The polygon's region in its frame (optionally with other vertex coordinates)."""
        xy = self.xy if xy is None else xy
        rings = self.rings_of(polygon)
        return shapely.Polygon(xy[rings[0]], [xy[r] for r in rings[1:]])

    def shapes(self, polygons: np.ndarray) -> np.ndarray:
        """(n,) the regions of ``polygons`` as :meth:`shape` makes them, built in one call."""
        rings = [self.rings_of(int(p)) for p in polygons]
        flat = [ring for own in rings for ring in own]
        if not flat:
            return np.empty(0, dtype=object)
        linear = shapely.linearrings(self.xy[np.concatenate(flat)],
                                     indices=np.repeat(np.arange(len(flat)), [len(r) for r in flat]))
        return shapely.polygons(linear, indices=np.repeat(np.arange(len(rings)), [len(own) for own in rings]))

    def exterior_areas(self, xy: np.ndarray | None = None) -> np.ndarray:
        """(P,) signed area of every polygon's exterior ring (counter-clockwise positive), optionally
        with other vertex coordinates."""
        xy = self.xy if xy is None else xy
        after = xy[self.succ]
        ring_areas = 0.5 * np.bincount(self.ring, xy[:, 0] * after[:, 1] - after[:, 0] * xy[:, 1],
                                       minlength=len(self.ring_is_hole))
        areas = np.zeros(self.polygon_count)
        exterior = ~self.ring_is_hole
        areas[self.ring_polygon[exterior]] = ring_areas[exterior]
        return areas

    def to_polygons(self) -> list[PlanarPolygon]:
        """The soup as planar polygons again (each with its own, moved plane)."""
        result = []
        normals, offsets = self.normals(), self.offsets()
        for index in range(self.polygon_count):
            plane = Plane(normals[index], float(offsets[index]))
            rings = [plane.to_2d(self.positions_of(r)) for r in self.rings_of(index)]
            result.append(PlanarPolygon(plane, rings[0], rings[1:], int(self.segments[index]), self.labels[index]))
        return result

    def part(self, polygons: np.ndarray) -> "SoupPart":
        """The soup of just ``polygons``, numbered in the whole soup's order (so sorting by index
        sorts both alike), with the whole soup's index of each of its polygons and vertices."""
        polygons = np.unique(np.asarray(polygons, dtype=np.int64))
        inside = np.zeros(self.polygon_count, dtype=bool)
        inside[polygons] = True
        vertices = np.flatnonzero(inside[self.polygon])
        rings = np.flatnonzero(inside[self.ring_polygon])
        vertex_number = _numbering(self.vertex_count, vertices)
        polygon_number = _numbering(self.polygon_count, polygons)
        ring_number = _numbering(len(self.ring_is_hole), rings)
        soup = Soup(self.origins[polygons], self.axes1[polygons], self.axes2[polygons], self.reference[polygons],
                    self.segments[polygons], [self.labels[i] for i in polygons], self.xy[vertices],
                    polygon_number[self.polygon[vertices]], ring_number[self.ring[vertices]],
                    vertex_number[self.succ[vertices]], vertex_number[self.pred[vertices]],
                    self.ring_is_hole[rings], polygon_number[self.ring_polygon[rings]],
                    None if self.information is None else self.information[polygons])
        # the rings in order, walked once on the whole soup, serve every part taken from it
        soup._rings = {k: [vertex_number[r] for r in self.rings_of(int(p))] for k, p in enumerate(polygons)}
        return SoupPart(soup, polygons, vertices, polygon_number, vertex_number)

    def positions_of(self, vertices: np.ndarray) -> np.ndarray:
        p = self.polygon[vertices]
        xy = self.xy[vertices]
        return self.origins[p] + xy[:, :1] * self.axes1[p] + xy[:, 1:] * self.axes2[p]


def _information(given: list[np.ndarray | None] | None, count: int) -> np.ndarray | None:
    """(count, 3, 3) of the given matrices (zero where None), or None when none is given."""
    if given is None or all(g is None for g in given):
        return None
    return np.array([np.zeros((3, 3)) if g is None else np.asarray(g, dtype=np.float64).reshape(3, 3)
                     for g in given]).reshape(count, 3, 3)


def _numbering(count: int, kept: np.ndarray) -> np.ndarray:
    """(count,) the new number of each kept index (ascending), -1 for the others."""
    number = np.full(count, -1, dtype=np.int64)
    number[kept] = np.arange(len(kept))
    return number


@dataclass
class SoupPart:
    """Some polygons of a soup as a soup of their own: work on a neighbourhood costs what the
    neighbourhood costs, not what the whole model does."""

    soup: Soup
    polygons: np.ndarray        # (p,) index in the whole soup of each polygon of the part
    vertices: np.ndarray        # (v,) index in the whole soup of each vertex of the part
    polygon_number: np.ndarray  # (P,) index in the part of each polygon of the whole, -1 outside
    vertex_number: np.ndarray   # (V,) index in the part of each vertex of the whole, -1 outside

    def write_back(self, whole: Soup) -> None:
        """Put the part's frames and vertex coordinates into the soup it was taken from."""
        whole.origins[self.polygons] = self.soup.origins
        whole.axes1[self.polygons] = self.soup.axes1
        whole.axes2[self.polygons] = self.soup.axes2
        whole.xy[self.vertices] = self.soup.xy
