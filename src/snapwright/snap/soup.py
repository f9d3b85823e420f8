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
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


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
    _rings: dict = field(default_factory=dict, init=False, repr=False)   # topology never changes

    @classmethod
    def from_polygons(cls, polygons: list[PlanarPolygon],
                      references: list[np.ndarray | None] | None = None) -> "Soup":
        """The soup of ``polygons``; each is held near ``references[i]`` ((4,) n, d; None: free)
        or, without references, near its own plane when it came from a segment."""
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
                   succ_all, pred_all, np.array(hole, dtype=bool), np.array(ring_polygon, dtype=np.int64))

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

    def to_polygons(self) -> list[PlanarPolygon]:
        """The soup as planar polygons again (each with its own, moved plane)."""
        result = []
        normals, offsets = self.normals(), self.offsets()
        for index in range(self.polygon_count):
            plane = Plane(normals[index], float(offsets[index]))
            rings = [plane.to_2d(self.positions_of(r)) for r in self.rings_of(index)]
            result.append(PlanarPolygon(plane, rings[0], rings[1:], int(self.segments[index]), self.labels[index]))
        return result

    def positions_of(self, vertices: np.ndarray) -> np.ndarray:
        p = self.polygon[vertices]
        xy = self.xy[vertices]
        return self.origins[p] + xy[:, :1] * self.axes1[p] + xy[:, 1:] * self.axes2[p]
