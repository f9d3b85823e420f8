"""The polygon-mesh type: n-gon faces with names, as read from and written to OBJ and PLY."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.io.pointcloud import bounding_box


@dataclass
class PolygonMesh:
    """Vertices and n-gon faces, each face with a group and an object name.

    vertices: (V, 3) float64.
    faces:    list of (k,) int arrays, k >= 3, indices into ``vertices``; counter-clockwise
              seen from outside (the right-hand rule gives the outward normal).
    groups:   one name per face: OBJ ``g``; the semantic label (wall, roof, ground, window,
              door, balcony) in models Snapwright writes.
    objects:  one name per face: OBJ ``o`` (one entity of the model, e.g. a polygon id).
    """

    vertices: np.ndarray
    faces: list[np.ndarray]
    groups: list[str] = field(default_factory=list)
    objects: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.vertices = np.ascontiguousarray(self.vertices, dtype=np.float64).reshape(-1, 3)
        self.faces = [np.asarray(f, dtype=np.int64) for f in self.faces]
        if not self.groups:
            self.groups = [""] * len(self.faces)
        if not self.objects:
            self.objects = [""] * len(self.faces)
        if not (len(self.groups) == len(self.objects) == len(self.faces)):
            raise SnapwrightError("a mesh needs exactly one group and one object name per face")
        for i, face in enumerate(self.faces):
            if len(face) < 3:
                raise SnapwrightError(f"face {i} has {len(face)} vertices; a face needs at least 3")
            if face.min() < 0 or face.max() >= len(self.vertices):
                raise SnapwrightError(f"face {i} refers to a vertex that does not exist")

    def __len__(self) -> int:
        return len(self.faces)

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) minimum and maximum corner of the vertices' bounding box."""
        return bounding_box(self.vertices, "mesh")

    @property
    def diagonal(self) -> float:
        """Length of the bounding-box diagonal."""
        lo, hi = self.bounds
        return float(np.linalg.norm(hi - lo))

    def face_points(self, i: int) -> np.ndarray:
        """(k, 3) corner positions of face ``i`` in order."""
        return self.vertices[self.faces[i]]

    def translated(self, offset: np.ndarray) -> "PolygonMesh":
        """A copy moved by ``offset`` (3,)."""
        return PolygonMesh(self.vertices + np.asarray(offset, float), list(self.faces),
                           list(self.groups), list(self.objects))


def validate_mesh(mesh: PolygonMesh, source: str) -> PolygonMesh:
    """Reject meshes nothing can use: no faces or non-finite vertices."""
    if len(mesh.faces) == 0:
        raise SnapwrightError("the file holds no faces", source)
    if not np.isfinite(mesh.vertices).all():
        raise SnapwrightError("the mesh has NaN or infinite vertex coordinates", source)
    return mesh
