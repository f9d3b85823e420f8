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
    """The polygons of ``mesh``: faces that share an object name and a plane are united into one
    polygon (holes included, as Snapwright writes polygons with holes in pieces); the face's group
    is the label."""
    by_object: dict[str, list[int]] = {}
    for index, name in enumerate(mesh.objects):
        by_object.setdefault(name or f"face {index}", []).append(index)
    tolerance = 1e-6 * max(float(np.ptp(mesh.vertices, axis=0).max()), 1e-300) if len(mesh.vertices) else 0.0
    polygons = []
    for faces in by_object.values():
        first = mesh.vertices[mesh.faces[faces[0]]]
        normal = newell_normal(first)
        plane = Plane(normal, float(normal @ first.mean(axis=0)))
        label = mesh.groups[faces[0]] if mesh.groups[faces[0]] in LABELS else ""
        corners = np.concatenate([mesh.vertices[mesh.faces[f]] for f in faces])
        united = None
        if len(faces) > 1 and np.abs(plane.distance(corners)).max() <= tolerance:
            united = shapely.union_all([shapely.Polygon(plane.to_2d(mesh.vertices[mesh.faces[f]])) for f in faces])
        if isinstance(united, shapely.Polygon) and united.is_valid and not united.is_empty:
            united = orient(united, 1.0)
            polygons.append(PlanarPolygon(plane, np.asarray(united.exterior.coords)[:-1],
                                          [np.asarray(h.coords)[:-1] for h in united.interiors], -1, label))
            continue
        for f in faces:
            ring = mesh.vertices[mesh.faces[f]]
            normal = newell_normal(ring)
            own = Plane(normal, float(normal @ ring.mean(axis=0)))
            polygons.append(PlanarPolygon(own, own.to_2d(ring), [], -1, label))
    return polygons
