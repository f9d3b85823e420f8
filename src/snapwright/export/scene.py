"""What every exporter writes: the model's parts with their labels and hierarchy, on shared vertices.

:class:`Building` is made from a project (its matches weld the polygons into one vertex set, so a
closed model stays closed in every format) or from a model file (coincident corners welded).
Each :class:`Part` is one polygon: its 3D rings, the welded vertex ids of each ring, and its
triangles (ear clipping in its plane, holes respected) for formats that need them. A project's
textures come along (:class:`PartTexture`), packed into atlases on demand for the formats that
carry them (OBJ + MTL, glTF).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.geometry import conforming_triangles, newell_normal
from snapwright.model.plane import Plane
from snapwright.texture.atlas import Atlases, pack
from snapwright.texture.grid import TexelGrid


@dataclass
class Part:
    id: int
    label: str                       # ground wall roof window door balcony
    parent: int | None               # the part it is set into (a window's wall); None at the top
    side_of: int | None              # a reveal: the child part whose edge it was extruded from
    plane: Plane
    rings: list[list[int]]           # welded vertex ids: exterior (counter-clockwise outside), holes
    triangles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.int64))   # (T, 3) ids


@dataclass
class PartTexture:
    image: np.ndarray                # (H, W, 3) uint8 RGB
    grid: TexelGrid                  # where its texels lie in the world


@dataclass
class Building:
    name: str
    vertices: np.ndarray             # (V, 3) welded
    parts: list[Part]
    closed: bool                     # every edge shared by exactly two parts
    textures: dict[int, PartTexture] = field(default_factory=dict)   # by part id; untextured parts have none

    def part(self, part_id: int) -> Part:
        return self._by_id[part_id]

    def __post_init__(self) -> None:
        self._by_id = {p.id: p for p in self.parts}
        self._atlases: Atlases | None = None
        for part in self.parts:
            if not len(part.triangles):
                part.triangles = triangulate_part(self.vertices, part)

    def atlases(self) -> Atlases | None:
        """The textures packed into atlas images (made once), or None without textures."""
        if not self.textures:
            return None
        if self._atlases is None:
            self._atlases = pack({k: t.image for k, t in self.textures.items()})
        return self._atlases

    def uv(self, part: Part, vertex_ids: np.ndarray) -> np.ndarray:
        """(N, 2) glTF texture coordinates (0..1, v down) of welded vertices on a textured part."""
        texture = self.textures[part.id]
        return self.atlases().uv(part.id, texture.grid.to_texels(self.vertices[np.asarray(vertex_ids)]))

    def children(self, part_id: int | None) -> list[Part]:
        return [p for p in self.parts if p.parent == part_id]

    def area(self, part: Part) -> float:
        corners = self.vertices[part.triangles]
        return float(0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]),
                                          axis=1).sum())

    def area_by_label(self) -> dict[str, float]:
        totals: dict[str, float] = {}
        for part in self.parts:
            totals[part.label] = totals.get(part.label, 0.0) + self.area(part)
        return totals


def triangulate_part(vertices: np.ndarray, part: Part) -> np.ndarray:
    """(T, 3) welded vertex ids covering the part, holes left open, counter-clockwise outside."""
    ids = np.concatenate([np.asarray(r, dtype=np.int64) for r in part.rings])
    flat = part.plane.to_2d(vertices[ids])
    local = conforming_triangles(flat, np.cumsum([len(r) for r in part.rings]).tolist())
    triangles = ids[local]
    corners = flat[local]
    turn = ((corners[:, 1, 0] - corners[:, 0, 0]) * (corners[:, 2, 1] - corners[:, 0, 1])
            - (corners[:, 1, 1] - corners[:, 0, 1]) * (corners[:, 2, 0] - corners[:, 0, 0]))
    triangles[turn < 0] = triangles[turn < 0][:, ::-1]
    return triangles[np.abs(turn) > 0]


def building_of_project(project, name: str | None = None) -> Building:
    """The project's model as a building: welded by its matches, labels completed automatically."""
    from snapwright.export.semantics import complete_labels
    from snapwright.model.adjacency import ModelSoup
    from snapwright.snap.close import weld_soup

    model = project.model
    if not model.polygons:
        raise SnapwrightError("the model has no polygons to export", project.store.path)
    view = ModelSoup.of(model)
    welded, rings = weld_soup(view.soup, view.decode(model.state["adjacency"], set()))
    parts = []
    for index, pid in enumerate(view.ids):
        record = model.polygons[pid]
        kept = [list(r) for r in rings[index] if len(r) >= 3]
        if kept:
            parts.append(Part(pid, record["label"], record["parent"], record["side_of"],
                              model.plane(record["plane"]), kept))
    textures = {}
    for part in parts:
        record = model.textures.get(part.id)
        if record is not None:
            textures[part.id] = PartTexture(project.textures.get(record["version"])[1], TexelGrid.of_record(record))
    building = Building(name or Path(project.store.path).stem, welded, parts, project.closed, textures)
    complete_labels(building)
    return building


def building_of_mesh(mesh, name: str) -> Building:
    """A model file as a building: faces of one object and plane united, equal corners welded."""
    from snapwright.export.semantics import complete_labels
    from snapwright.geometry import edge_use_counts
    from snapwright.io.mesh import PolygonMesh
    from snapwright.model import polygons_from_mesh

    polygons = polygons_from_mesh(mesh)
    if not polygons:
        raise SnapwrightError("the model has no faces to export", name)
    corners = [np.concatenate([p.plane.to_3d(r) for r in (p.exterior, *p.holes)]) for p in polygons]
    everything = np.concatenate(corners)
    extent = float(np.ptp(everything, axis=0).max())
    key = np.round(everything / max(extent * 1e-9, 1e-300)).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    parts, start = [], 0
    for index, polygon in enumerate(polygons):
        rings = []
        for ring in (polygon.exterior, *polygon.holes):
            rings.append(inverse[start:start + len(ring)].tolist())
            start += len(ring)
        parts.append(Part(index, polygon.label, None, None, polygon.plane, rings))
    vertices = everything[first]
    faces = [np.array(r) for p in parts for r in p.rings]
    closed = set(edge_use_counts(PolygonMesh(vertices, faces)).values()) == {2}
    building = Building(name, vertices, parts, closed)
    complete_labels(building)
    return building


def load_building(path: str | os.PathLike) -> Building:
    """A project (.snapwright) or a model file (.obj, .ply) as a building."""
    path = Path(path)
    if path.suffix == ".snapwright":
        from snapwright.model.project import Project

        project = Project.open(path)
        try:
            return building_of_project(project)
        finally:
            project.close()
    from snapwright.io import read_mesh

    return building_of_mesh(read_mesh(path), path.stem)


def outward_normal(building: Building, part: Part) -> np.ndarray:
    return newell_normal(building.vertices[part.rings[0]])
