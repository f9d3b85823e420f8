"""A planar polygon: 2D rings in its plane's frame, so it is planar by construction."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry.polygon import orient

from snapwright.geometry import hole_free, newell_normal
from snapwright.labels import LABELS
from snapwright.io.mesh import PolygonMesh
from snapwright.model.plane import Plane


@dataclass
class PlanarPolygon:
    """Exterior (k, 2) counter-clockwise and holes (clockwise) in ``plane``'s frame.

    ``segment`` is the index of the point-cloud segment it was made from (-1: none);
    ``label`` the semantic label ("" until one is given).
    """

    plane: Plane
    exterior: np.ndarray
    holes: list[np.ndarray] = field(default_factory=list)
    segment: int = -1
    label: str = ""

    @property
    def shape(self) -> shapely.Polygon:
        return shapely.Polygon(self.exterior, self.holes)

    @property
    def area(self) -> float:
        return float(self.shape.area)

    def exterior_3d(self) -> np.ndarray:
        return self.plane.to_3d(self.exterior)


def soup_to_mesh(polygons: list[PlanarPolygon]) -> PolygonMesh:
    """The polygons as one mesh: faces with holes split into hole-free pieces, grouped by label or segment."""
    vertices, faces, groups, objects = [], [], [], []
    count = 0
    for index, polygon in enumerate(polygons):
        group = polygon.label or f"segment_{polygon.segment}"
        for piece in hole_free(orient(polygon.shape, 1.0)):
            ring = polygon.plane.to_3d(np.asarray(orient(piece, 1.0).exterior.coords)[:-1])
            vertices.append(ring)
            faces.append(np.arange(count, count + len(ring)))
            count += len(ring)
            groups.append(group)
            objects.append(f"polygon_{index}")
    return PolygonMesh(np.concatenate(vertices) if vertices else np.zeros((0, 3)), faces, groups, objects)


def polygons_from_mesh(mesh: PolygonMesh) -> list[PlanarPolygon]:
    """One polygon per face of ``mesh`` (its plane by Newell's method), the face's group as label."""
    polygons = []
    for face, group in zip(mesh.faces, mesh.groups):
        ring = mesh.vertices[face]
        normal = newell_normal(ring)
        plane = Plane(normal, float(normal @ ring.mean(axis=0)))
        polygons.append(PlanarPolygon(plane, plane.to_2d(ring), [], -1, group if group in LABELS else ""))
    return polygons
